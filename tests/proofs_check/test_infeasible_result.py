"""proofs_check.infeasible_result: a dual certificate proves an infeasible design only when bound to it.

Equation numbers refer to the paper in ``../shared/paper/``. Pure data: no solver runs here; the
certificates themselves are proved in tests/proofs_check/test_infeasibility.py and end to end in
tests/lmifb/cli/test_infeasible_outputs.py.
"""

from __future__ import annotations

import pytest

from proofs_check import ResultFormatError, Verdict
from proofs_check.infeasible_result import binding_problems, verify_infeasible

VERTICES = [{"A": [[0, 1], [-19.6, 0]], "B": [[0], [40]]}, {"A": [[0, 1], [-19.6, 0]], "B": [[0], [44]]}]
REGION = {"alpha": 10.0, "radius": 10.5, "theta_deg": None}


def _cert(**changes) -> dict:
    cert = {"schema": "lmifb/infeasibility/v1", "feedback": "position", "objective": "min-gain",
            "region": dict(REGION), "plant": {"vertices": [dict(v) for v in VERTICES]}, "certificate": {}}
    cert.update(changes)
    return cert


def test_a_bound_certificate_has_no_problems() -> None:
    assert binding_problems(_cert(), "position", "min-gain", REGION, VERTICES) == []


@pytest.mark.parametrize(("change", "word"), [
    ({"region": {"alpha": 10.0, "radius": 10.25, "theta_deg": None}}, "region"),
    ({"region": {"alpha": 10.0, "radius": None, "theta_deg": None}}, "region"),
    ({"feedback": "state"}, "feedback"),
    ({"objective": "hinf"}, "objective"),
    ({"plant": {"vertices": VERTICES[:1]}}, "plant vertices"),
    ({"plant": {"vertices": [VERTICES[0], {"A": VERTICES[1]["A"], "B": [[0], [44.000001]]}]}}, "plant vertices"),
    ({"plant": {"vertices": [{"A": "x"}]}}, "plant vertices"),
])
def test_any_difference_unbinds_it(change: dict, word: str) -> None:
    problems = binding_problems(_cert(**change), "position", "min-gain", REGION, VERTICES)
    assert len(problems) == 1 and problems[0].startswith(word)


def _doc(dual) -> dict:
    return {"schema": "lmifb/infeasible/v1", "name": "x", "design": {"feedback": "position",
            "objective": "min-gain", "region": REGION}, "plant": {"vertices": VERTICES},
            "infeasibility": {"dual_certificate": dual}, "diagnosis": None}


def test_without_a_certificate_it_is_inconclusive_never_certified() -> None:
    cert = verify_infeasible(_doc(None))
    assert cert.verdict is Verdict.INCONCLUSIVE and cert.inconclusive == ["infeasibility.proof"]


def test_an_unbound_certificate_fails_before_any_proof() -> None:
    cert = verify_infeasible(_doc(_cert(region={"alpha": 10.0, "radius": 10.25, "theta_deg": None})))
    assert cert.verdict is Verdict.INCONCLUSIVE and cert.failed == ["infeasibility.proof"]
    assert "not bound" in cert.checks[0].evidence["reason"]


@pytest.mark.parametrize("doc", [{"schema": "lmifb/result/v1"}, [], {"schema": "lmifb/infeasible/v1"}])
def test_another_document_is_a_format_error(doc) -> None:
    with pytest.raises(ResultFormatError, match=r"\$\.(schema|design)"):
        verify_infeasible(doc)
