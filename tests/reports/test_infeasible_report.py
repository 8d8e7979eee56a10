"""The report of an infeasible design (reports.infeasible) on hand-written documents.

Equation numbers refer to the paper in ``../shared/paper/``. No solver runs here: the documents are
written out literally, so the words are checked against what the document says, and every string
from the document is escaped.
"""

from __future__ import annotations

import copy

import pytest

from reports.infeasible import advice, headline, render_infeasible_html, render_infeasible_reports

REGION = {"alpha": 10.0, "radius": 10.5, "theta_deg": None}


def _probe(pid: str, kind: str, families: list[str], vertices: list[int], finding: str, **region) -> dict:
    return {"id": pid, "kind": kind, "families": families, "vertices": vertices,
            "region": {**{"alpha": None, "radius": None, "theta_deg": None}, **region},
            "finding": finding, "status": "infeasible" if finding != "feasible" else "optimal",
            "certificate": {"schema": "lmifb/infeasibility/v1"} if finding == "infeasible-certificate" else None}


def _doc(verdict: str = "not-certified") -> dict:
    probes = [_probe("all", "full", ["alpha", "radius"], [1, 2], "infeasible-certificate", **{"alpha": 10.0, "radius": 10.5}),
              _probe("alone:alpha", "alone", ["alpha"], [1, 2], "feasible", alpha=10.0),
              _probe("alone:radius", "alone", ["radius"], [1, 2], "feasible", radius=10.5),
              _probe("alone:alpha@vertex:2", "alone", ["alpha"], [2], "infeasible-certificate", alpha=10.0)]
    feasible = _probe("bisection:alpha:5", "bisection", ["alpha", "radius"], [1, 2], "feasible", alpha=4.49, radius=10.5)
    infeasible = _probe("bisection:alpha:6", "bisection", ["alpha", "radius"], [1, 2], "infeasible-unproved",
                        alpha=4.5, radius=10.5)
    bracket = {"parameter": "alpha", "given": 10.0, "steps": 6, "feasible_value": 4.49, "infeasible_value": 4.5,
               "undecided_value": None, "feasible": feasible, "infeasible": infeasible, "undecided": None}
    checks = [{"id": "infeasibility.proof", "family": "infeasibility", "title": "t", "status":
               "pass" if verdict == "not-certified" else "fail", "evidence": {}},
              {"id": "diagnosis.alone:alpha@vertex:2", "family": "diagnosis", "title": "t", "status": "pass",
               "evidence": {}},
              {"id": "diagnosis.bracket:alpha", "family": "diagnosis", "title": "t", "status": "pass",
               "evidence": {}}]
    return {"schema": "lmifb/infeasible/v1", "kind": "infeasible", "name": "<b>pendulum</b>",
            "status": "proved" if verdict == "not-certified" else "not-proved",
            "design": {"feedback": "position", "objective": "min-gain", "region": REGION},
            "plant": {"vertices": [{}, {}]},
            "infeasibility": {"message": "<script>alert(1)</script>", "solver_status": "infeasible"},
            "diagnosis": {"schema": "lmifb/diagnosis/v1", "families": ["alpha", "radius"], "n_vertices": 2,
                          "probes": probes, "brackets": [bracket], "solver": "CLARABEL", "time_s": 1.0,
                          "complete": True},
            "certificate": {"verdict": verdict, "checks": checks, "failed": [], "inconclusive": [], "scope": "s"}}


def test_the_header_says_proved_only_with_a_verified_certificate() -> None:
    assert headline(_doc())[0] == "INFEASIBLE — proved by dual certificate"
    assert headline(_doc("inconclusive"))[0] == "NOT CERTIFIED — solver reported infeasibility without proof"


def test_the_advice_is_plain_language() -> None:
    lines = advice(_doc())
    assert ("alpha = 10 [LMI (14)] alone at vertex 2 is infeasible (INFEASIBLE — proved by dual certificate)"
            in lines)
    # the infeasible end is a probe whose certificate is not among the checks: per solver only
    assert ("largest feasible alpha in [4.49, 4.5]; relax alpha to ≤ 4.49 (infeasible at 4.5, per solver, "
            "not proved)") in lines


def test_the_advice_names_no_value_the_checker_did_not_bind() -> None:
    doc = _doc()
    doc["certificate"]["checks"] = [c for c in doc["certificate"]["checks"] if c["id"] != "diagnosis.bracket:alpha"]
    lines = advice(doc)
    assert not any("relax alpha" in ln for ln in lines)
    assert "no advice on alpha: the bisection's values are not bound to its probes (diagnosis.bracket:alpha missing)" in lines
    assert "each constraint alone is feasible at all vertices: it is their combination that is infeasible" in lines


def test_a_certificate_refused_by_proofs_check_is_not_called_proved() -> None:
    doc = _doc()
    doc["certificate"]["checks"][1]["status"] = "fail"
    assert any("refused by proofs_check" in line for line in advice(doc))
    assert not any("proved" in line for line in advice(doc) if "vertex 2" in line)


@pytest.mark.parametrize("verdict", ["not-certified", "inconclusive"])
def test_html_escapes_the_document_and_pdf_renders(verdict: str) -> None:
    html = render_infeasible_html(_doc(verdict))
    assert "<script>alert" not in html and "&lt;script&gt;" in html and "<b>pendulum</b>" not in html
    files = render_infeasible_reports(copy.deepcopy(_doc(verdict)), html=False, pdf=True)
    assert set(files) == {"report.pdf"} and files["report.pdf"].startswith(b"%PDF")
