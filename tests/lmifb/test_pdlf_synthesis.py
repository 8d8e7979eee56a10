"""``"certificate": "parameter-dependent"``: synthesis with X(beta) = sum beta_i X_i, certified by
proofs_check (family ``pdlf``). Equation numbers refer to the paper cited in README.md."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

import lmifb
import proofs_check

ROOT = Path(__file__).resolve().parents[2]


def _doc(name: str, **changes) -> dict:
    doc = json.loads((ROOT / "examples" / f"{name}.json").read_text())
    doc.update(changes)
    return doc


@pytest.fixture(scope="module")
def suspension() -> tuple[dict, lmifb.Design, lmifb.Design]:
    doc = _doc("quanser_suspension_position", certificate="parameter-dependent")
    common = lmifb.synthesize(lmifb.load_design(_doc("quanser_suspension_position")))
    return doc, common, lmifb.synthesize(lmifb.load_design(doc))


def test_parameter_dependent_design_is_certified_and_not_worse(suspension) -> None:
    doc, common, pd = suspension
    assert pd.X is None and pd.certificate["certificate"] == "parameter-dependent"
    assert pd.gamma <= common.gamma
    result = pd.to_json()
    assert result["lmi"]["X"] is None and result["lmi"]["gamma"] == pd.gamma
    cert = proofs_check.verify(result, design=doc)
    assert cert.verdict is proofs_check.Verdict.CERTIFIED, [c.id for c in cert.checks if not c.passed]
    families = {c.family for c in cert.checks}
    assert {"pdlf", "pdlf-exact", "hinf", "equivalence"} <= families and "lyapunov" not in families


def test_the_results_document_round_trips(suspension) -> None:
    _, _, pd = suspension
    again = lmifb.Design.from_json(json.loads(json.dumps(pd.to_json())))
    assert again.certificate == pd.certificate and again.gamma == pd.gamma


def test_a_corrupted_or_missing_entry_is_not_certified(suspension) -> None:
    doc, _, pd = suspension
    result = pd.to_json()
    bad = copy.deepcopy(result)
    entry = bad["lmi"]["parameter_dependent"]["entries"][0]
    entry["P"][0] = [[-x for x in row] for row in entry["P"][0]]
    assert proofs_check.verify(bad, design=doc, exact=False).verdict is not proofs_check.Verdict.CERTIFIED
    missing = copy.deepcopy(result)
    missing["lmi"]["parameter_dependent"]["entries"] = [
        e for e in missing["lmi"]["parameter_dependent"]["entries"] if e["family"] != "hinf"]
    cert = proofs_check.verify(missing, design=doc, exact=False)
    assert "pdlf.coverage" in cert.to_json()["failed"]


def test_a_given_gain_cannot_ask_for_a_synthesis_certificate() -> None:
    doc = _doc("quanser_suspension_position_paper_gain", certificate="parameter-dependent")
    with pytest.raises(lmifb.DesignFileError, match=r"\$\.certificate: 'parameter-dependent' is a synthesis"):
        lmifb.load_design(doc)


def test_region_only_design_has_no_larger_gain_and_is_certified() -> None:
    import numpy as np
    doc = _doc("pendulum_position", certificate="parameter-dependent")
    common = lmifb.synthesize(lmifb.load_design(_doc("pendulum_position")))
    pd = lmifb.synthesize(lmifb.load_design(doc))
    assert pd.gamma is None and np.linalg.norm(pd.K, 2) <= np.linalg.norm(common.K, 2)
    cert = proofs_check.verify(pd.to_json(), design=doc)
    assert cert.verdict is proofs_check.Verdict.CERTIFIED, [c.id for c in cert.checks if not c.passed]
