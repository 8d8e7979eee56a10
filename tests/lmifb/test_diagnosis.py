"""The diagnosis of an infeasible design: each family and vertex alone, and the bisection brackets.

Equation numbers refer to the paper in ``../shared/paper/``. The pendulum of Section V-A (position
feedback, two masses) has no common Lyapunov matrix for alpha = 10 < |s| < r = 10.5 (LMIs (14)-(15)),
while each of the two constraints alone is feasible. The expectations are computed independently:
the brackets are re-designed with :func:`lmifb.synthesize` and their closed-loop poles taken with
numpy; the infeasible ends' certificates are proved by ``proofs_check.check_infeasibility``.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

import lmifb
import proofs_check
from lmifb import InfeasibleError, Region, SolverError, load_design
from lmifb.diagnosis import Finding, InfeasibilityDiagnosis, diagnose_infeasibility

ROOT = Path(__file__).resolve().parents[2]
REGION = {"alpha": 10, "radius": 10.5}


def _spec(region: dict) -> lmifb.DesignSpec:
    doc = json.loads((ROOT / "examples" / "pendulum_position.json").read_text())
    doc["region"] = region
    return load_design(doc)


@pytest.fixture(scope="module")
def diagnosis() -> InfeasibilityDiagnosis:
    return diagnose_infeasibility(_spec(REGION))


def _bracket(d: InfeasibilityDiagnosis, parameter: str):
    return next(b for b in d.brackets if b.parameter == parameter)


def test_the_design_itself_is_infeasible_with_a_certificate(diagnosis: InfeasibilityDiagnosis) -> None:
    full = diagnosis.probes[0]
    assert full.id == "all" and full.finding is Finding.INFEASIBLE_CERTIFIED
    checks = proofs_check.check_infeasibility(json.loads(json.dumps(full.certificate)))
    assert checks and all(c.status is proofs_check.Status.PASS for c in checks)
    assert diagnosis.complete and diagnosis.families == ("alpha", "radius") and diagnosis.n_vertices == 2


def test_each_family_alone_is_feasible(diagnosis: InfeasibilityDiagnosis) -> None:
    alone = {p.id: p for p in diagnosis.probes if p.kind == "alone" and len(p.vertices) == 2}
    assert set(alone) == {"alone:alpha", "alone:radius"}
    assert all(p.finding is Finding.FEASIBLE for p in alone.values())
    for p in diagnosis.probes:
        if p.id.startswith("alone:") and "@vertex:" in p.id:
            assert p.vertices in ((1,), (2,)) and len(p.families) == 1


def _poles_in(design: lmifb.Design, region: Region) -> bool:
    for v in design.augmented:
        lam = np.linalg.eigvals(v.A - v.B @ design.K)
        if np.any(lam.real >= -(region.alpha or 0.0)):
            return False
        if region.radius is not None and np.any(np.abs(lam) >= region.radius):
            return False
    return True


def test_alpha_bracket_is_consistent(diagnosis: InfeasibilityDiagnosis) -> None:
    b = _bracket(diagnosis, "alpha")
    ok, bad = b.value(b.feasible), b.value(b.infeasible)
    assert ok is not None and bad is not None and 0 < ok < bad < 10
    assert b.feasible.finding is Finding.FEASIBLE and b.infeasible.infeasible
    assert b.feasible.region.radius == b.infeasible.region.radius == 10.5      # the rest kept
    region = Region(alpha=ok, radius=10.5)
    assert _poles_in(lmifb.synthesize(_spec(region.to_json())), region)
    with pytest.raises((InfeasibleError, SolverError)):
        lmifb.synthesize(_spec({"alpha": bad, "radius": 10.5}))
    if b.infeasible.certificate is not None:
        checks = proofs_check.check_infeasibility(json.loads(json.dumps(b.infeasible.certificate)))
        assert all(c.status is proofs_check.Status.PASS for c in checks)


def test_radius_bracket_is_consistent(diagnosis: InfeasibilityDiagnosis) -> None:
    b = _bracket(diagnosis, "radius")
    ok, bad = b.value(b.feasible), b.value(b.infeasible)
    assert ok is not None and bad is not None and 10.5 <= bad < ok
    assert b.feasible.finding is Finding.FEASIBLE and b.infeasible.infeasible
    region = Region(alpha=10, radius=ok)
    assert _poles_in(lmifb.synthesize(_spec(region.to_json())), region)
    with pytest.raises((InfeasibleError, SolverError)):
        lmifb.synthesize(_spec({"alpha": 10, "radius": bad}))


def test_round_trip(diagnosis: InfeasibilityDiagnosis) -> None:
    doc = json.loads(json.dumps(diagnosis.to_json(), allow_nan=False))
    assert InfeasibilityDiagnosis.from_json(doc) == diagnosis
    with pytest.raises(ValueError, match=r"expected schema 'lmifb/diagnosis/v1'"):
        InfeasibilityDiagnosis.from_json(dict(doc, schema="x"))


def test_a_spent_budget_stops_the_diagnosis_and_says_so() -> None:
    d = diagnose_infeasibility(_spec(REGION), budget_s=0.0)
    assert not d.complete and d.brackets == () and [p.id for p in d.probes] == ["all"]


def test_the_design_core_never_runs_the_diagnosis() -> None:
    """Off the feasible path: nothing in synthesis or the pipeline imports it."""
    for name in ("synthesis.py", "pipeline.py", "_problem.py"):
        tree = ast.parse((ROOT / "lmifb" / name).read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom | ast.Import) for a in n.names}
        mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert "diagnosis" not in names and not any("diagnosis" in m for m in mods), name


def test_a_family_infeasible_alone_at_all_vertices_but_not_at_each() -> None:
    """State feedback on a pendulum whose input gain changes sign between the two vertices: each
    vertex alone is stabilizable, but no common Lyapunov matrix exists (a Farkas certificate with
    equal blocks, Y_1 = Y_2, cancels the opposite B's), so alpha alone is infeasible over the
    polytope and no alpha >= 0 helps; the disk alone (|s| < r, which admits unstable poles) is
    feasible, and with alpha kept no r helps."""
    A = [[0, 1], [-19.6, 0]]
    plant = lmifb.plant_from_vertices([{"A": A, "B": [[0], [200]]}, {"A": A, "B": [[0], [-200]]}],
                                      positions=1)
    spec = lmifb.DesignSpec(name="sign-flip", plant=plant, feedback=lmifb.Feedback.STATE,
                            region=Region(alpha=2, radius=40))
    d = diagnose_infeasibility(spec)
    found = {p.id: p.finding for p in d.probes}
    assert found["alone:alpha"] is Finding.INFEASIBLE_CERTIFIED and found["alone:radius"] is Finding.FEASIBLE
    assert found["vertex:1"] is found["vertex:2"] is Finding.FEASIBLE
    cert = next(p for p in d.probes if p.id == "alone:alpha").certificate
    checks = proofs_check.check_infeasibility(json.loads(json.dumps(cert)))
    assert all(c.status is proofs_check.Status.PASS for c in checks)
    alpha, radius = _bracket(d, "alpha"), _bracket(d, "radius")
    assert alpha.feasible is None and alpha.value(alpha.infeasible) == 0.0 and "even alpha = 0" in (alpha.note or "")
    assert radius.feasible is None and radius.steps == 0 and "without the disk" in (radius.note or "")
    # independently, in closed form: tr(A - B_1 K) + tr(A - B_2 K) = 2 tr(A) = 0 for every gain K,
    # so no K makes both vertices stable (let alone with decay rate alpha)
    rng = np.random.default_rng(0)
    for K in rng.normal(scale=3.0, size=(20, 1, 2)):
        worst = max(np.linalg.eigvals(np.array(A) - np.array(B) @ K).real.max() for B in ([[0], [200]], [[0], [-200]]))
        assert worst >= -1e-9
