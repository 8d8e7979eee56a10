"""Tests of the automatic solver order (lmifb/_solver_choice.py) and of SDPA as a solver (lmifb/_sdpa.py).

Equation numbers refer to the paper in ``../shared/paper/``. The SDPA design is checked independently
of the solver's word: numpy eigenvalues of ``A_aug,i - B_aug,i K`` must lie left of ``-alpha`` at every
vertex, and ``proofs_check`` must certify the design from its plain JSON.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import lmifb
import lmifb._sdpa as sdpa_module
import lmifb._solver_choice as choice
import proofs_check
from lmifb._sdpa import DUAL_ERROR_TOLERANCE, GAP_TOLERANCE, SdpaRun

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
needs_sdpa = pytest.mark.skipif(not sdpa_module.sdpa_installed(), reason="sdpa-python is not installed")


@pytest.mark.parametrize("installed", [True, False])
def test_a_named_solver_is_used_alone(monkeypatch, installed) -> None:
    monkeypatch.setattr(choice, "sdpa_installed", lambda: installed)
    assert choice.solver_order("CLARABEL", "CLARABEL", 50) == ["CLARABEL"]
    assert choice.solver_order(None, "SCS", 50) == ["SCS"]


def test_without_sdpa_the_order_is_clarabel_then_scs(monkeypatch) -> None:
    monkeypatch.setattr(choice, "sdpa_installed", lambda: False)
    for n in (2, choice.SDPA_FIRST_SIZE, 200):
        assert choice.solver_order(None, "CLARABEL", n) == ["CLARABEL", "SCS"]


def test_with_sdpa_it_goes_first_from_the_size_threshold(monkeypatch) -> None:
    monkeypatch.setattr(choice, "sdpa_installed", lambda: True)
    small, large = choice.SDPA_FIRST_SIZE - 1, choice.SDPA_FIRST_SIZE
    assert choice.solver_order(None, "CLARABEL", small) == ["CLARABEL", "SDPA", "SCS"]
    assert choice.solver_order(None, "CLARABEL", large) == ["SDPA", "CLARABEL", "SCS"]


def test_the_note_says_which_solver_and_why() -> None:
    order = ["SDPA", "CLARABEL", "SCS"]
    note = choice.order_note(order, "CLARABEL", ["SDPA returned 'optimal_inaccurate'"], 41)
    assert note == (f"SDPA first: n_aug = 41 >= {choice.SDPA_FIRST_SIZE} and sdpa-python is installed; "
                    "fallback after SDPA returned 'optimal_inaccurate'")
    assert choice.order_note(["CLARABEL", "SDPA", "SCS"], "CLARABEL", [], 10) is None


@pytest.mark.parametrize(("phase", "gap", "error", "accepted"), [
    ("pdOPT", None, None, True),
    ("pdFEAS", GAP_TOLERANCE, DUAL_ERROR_TOLERANCE, True),
    ("dFEAS", 0.5 * GAP_TOLERANCE, 1e-8, True),
    ("pdFEAS", 2 * GAP_TOLERANCE, 1e-8, False),          # the gap is not closed: not optimal
    ("pdFEAS", 1e-6, 2 * DUAL_ERROR_TOLERANCE, False),   # the dual bound is not a bound
    ("pdFEAS", None, 1e-8, False),
    ("noINFO", 1e-9, 1e-9, False),
    ("pdINF", 1e-9, 1e-9, False),
])
def test_a_stop_short_of_pdopt_is_optimal_only_within_the_gap(phase, gap, error, accepted) -> None:
    assert SdpaRun(phase, gap, error, 20, 0.1).near_optimal() is accepted


@needs_sdpa
def test_an_sdpa_failure_is_a_solver_error(monkeypatch) -> None:
    import cvxpy as cp
    import sdpap

    def broken(*args, **kwargs):
        raise RuntimeError("cholesky miss condition")

    monkeypatch.setattr(sdpap, "solve", broken)
    x = cp.Variable((2, 2), symmetric=True)
    problem = cp.Problem(cp.Minimize(cp.trace(x)), [x >> np.eye(2)])
    with pytest.raises(cp.error.SolverError, match="SDPA failed: RuntimeError: cholesky miss"):
        sdpa_module.solve_sdpa(problem, {"print": "no"})


@needs_sdpa
def test_an_sdpa_design_is_certified() -> None:
    spec = lmifb.load_design(EXAMPLES / "pendulum_position.json")
    design = lmifb.synthesize(spec, solver="SDPA")
    assert design.solver.name == "SDPA"
    alpha = spec.region.alpha or 0.0
    for v in design.augmented:
        assert np.max(np.linalg.eigvals(v.A - v.B @ design.K).real) < -alpha
    cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict.value == "certified", [c.id for c in cert.checks if not c.passed]


def _chain_plant(q: int) -> lmifb.PolytopicPlant:
    """``q`` unit masses and springs, light damping, force at the last mass, mass ``q`` in [0.8, 1.2]."""
    K = 2 * np.eye(q) - np.eye(q, k=1) - np.eye(q, k=-1)
    K[-1, -1] = 1.0
    verts = []
    for m_last in (0.8, 1.2):
        Minv = np.diag([1.0] * (q - 1) + [1.0 / m_last])
        A = np.block([[np.zeros((q, q)), np.eye(q)], [-Minv @ K, -0.05 * Minv @ K]])
        B = np.vstack([np.zeros((q, 1)), Minv[:, [q - 1]]])
        H = np.vstack([np.zeros((q, 1)), Minv[:, [0]]])
        C = np.vstack([np.eye(1, 2 * q, q - 1), np.zeros((1, 2 * q))])
        verts.append({"A": A, "B": B, "H": H, "C": C, "D": np.array([[0.0], [0.1]])})
    return lmifb.plant_from_vertices(verts, positions=q)


@needs_sdpa
def test_from_the_size_threshold_sdpa_designs_in_one_solve() -> None:
    spec = lmifb.DesignSpec(name="chain", plant=_chain_plant(5), feedback=lmifb.Feedback.POSITION,
                            region=lmifb.Region(alpha=0.02), objective=lmifb.Objective.HINF)
    design = lmifb.synthesize(spec)
    assert design.K.shape[1] >= choice.SDPA_FIRST_SIZE
    assert design.solver.name == "SDPA"
    assert design.solver.note.startswith("SDPA first: n_aug = 11 >= ")
    for v in design.augmented:
        assert np.max(np.linalg.eigvals(v.A - v.B @ design.K).real) < -0.02
