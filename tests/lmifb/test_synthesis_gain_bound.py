"""Tests of the default gain bound and of the retries that keep a certified point (issue 11).

Equation numbers refer to the paper in ``../shared/paper/``. The gain bound is LMI (15) (the disk of
Theorem 2) at ``r_b = 10 max(rho(A_i), alpha, 1)``; expectations are computed here with numpy (closed-loop
eigenvalues, norms) and the verdict comes from ``proofs_check.verify`` on the plain JSON.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import mechanical_plants

import lmifb
import proofs_check
from lmifb import (
    DesignFileError,
    DesignSpec,
    Feedback,
    InfeasibleError,
    Objective,
    Region,
    SolverError,
    load_design,
    plant_from_vertices,
)
from lmifb._problem import LmiProblem

FREE_FREE = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "free_free_two_mass_position.json"


def _doc(**changes: object) -> dict:
    return {**json.loads(FREE_FREE.read_text()), **changes}


def _closed_loop_poles(design: lmifb.Design) -> np.ndarray:
    return np.concatenate([np.linalg.eigvals(v.A - v.B @ design.K) for v in design.augmented])


def test_free_free_plant_certifies_with_bounded_gains() -> None:
    design = lmifb.synthesize(load_design(_doc()), solver="CLARABEL")
    cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict.value == "certified"
    lam = _closed_loop_poles(design)
    r_b = 10 * max(np.sqrt(2.0), 0.1, 1.0)          # rho(A) of the free-free pair is sqrt(2)
    assert np.max(np.abs(lam)) < r_b
    assert np.max(lam.real) < -0.1
    c = design.conditioning
    assert c is not None and c["gain_bound"] == pytest.approx(r_b)
    assert c["gain_norm"] == pytest.approx(np.linalg.norm(design.K, 2))
    assert c["max_abs_pole"] == pytest.approx(np.max(np.abs(lam)))
    assert c["cond_X"] == pytest.approx(np.linalg.cond(design.X))
    assert design.to_json()["conditioning"] == c


def test_without_the_bound_the_gain_runs_away() -> None:
    """Guards the test above against vacuity: the paper's LMIs alone give a far faster loop."""
    design = lmifb.synthesize(load_design(_doc(gain_bound=None)), solver="CLARABEL")
    assert design.conditioning is not None and design.conditioning["gain_bound"] is None
    assert np.max(np.abs(_closed_loop_poles(design))) > 1e3
    bounded = lmifb.synthesize(load_design(_doc()), solver="CLARABEL")
    assert bounded.gamma is not None and design.gamma is not None and bounded.gamma >= design.gamma


def test_a_given_bound_is_used_and_recorded() -> None:
    design = lmifb.synthesize(load_design(_doc(gain_bound=5.0)), solver="CLARABEL")
    assert np.max(np.abs(_closed_loop_poles(design))) < 5.0
    assert design.conditioning is not None and design.conditioning["gain_bound"] == 5.0
    assert lmifb.Design.from_json(design.to_json()).spec.gain_bound == 5.0


@pytest.mark.parametrize(("value", "match"), [
    ("fast", r"\$\.gain_bound"), (-1.0, r"\$\.gain_bound"), (0.05, "need gain_bound > region.alpha")])
def test_bad_gain_bounds_are_refused(value: object, match: str) -> None:
    with pytest.raises(DesignFileError, match=match):
        load_design(_doc(gain_bound=value))


def test_gain_bound_is_validated_on_the_spec() -> None:
    spec = load_design(_doc())
    with pytest.raises(DesignFileError, match="must be 'auto', a number > 0 or null"):
        replace(spec, gain_bound=float("inf"))


def test_an_inaccurate_centring_solve_keeps_the_certified_optimum(monkeypatch: pytest.MonkeyPatch) -> None:
    """The second (centring) solve returns a point that violates the LMIs: the first one is kept."""
    solve = LmiProblem.solve
    calls = []

    def corrupt_second(self: LmiProblem, *args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        raw = solve(self, *args, **kwargs)  # type: ignore[arg-type]
        calls.append(raw)
        if len(calls) == 2 and raw.X is not None:
            return replace(raw, X=raw.X - 2 * np.linalg.eigvalsh(raw.X)[-1] * np.eye(raw.X.shape[0]))
        return raw

    monkeypatch.setattr(LmiProblem, "solve", corrupt_second)
    design = lmifb.synthesize(load_design(_doc()), solver="CLARABEL")
    assert len(calls) >= 2
    assert np.allclose(design.X, calls[0].X)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mechanical_plants(q_max=3, m_max=2, canonical=True),
       st.sampled_from([Feedback.POSITION, Feedback.STATE]),
       st.sampled_from([Objective.FEASIBLE, Objective.MIN_GAIN]))
def test_a_large_decay_rate_is_never_called_infeasible(pl: dict, feedback: Feedback,
                                                       objective: Objective) -> None:
    """alpha = 10 rho (rho = max(1, max |lambda(A)|)): a controllable pair can place its poles anywhere,
    so the LMIs are feasible; an answer is a design in the region or inconclusive, never infeasible."""
    rho = max(1.0, float(np.max(np.abs(np.linalg.eigvals(pl["A"])))))
    plant = plant_from_vertices([{"A": pl["A"], "B": pl["B"]}], positions=pl["q"])
    spec = DesignSpec(name="alpha10", plant=plant, feedback=feedback, region=Region(alpha=10 * rho),
                      objective=objective)
    try:
        design = lmifb.synthesize(spec, solver="CLARABEL")
    except InfeasibleError as exc:   # pragma: no cover - the failure this test exists for
        pytest.fail(f"a feasible problem was called infeasible: {exc}")
    except SolverError:
        return
    lam = _closed_loop_poles(design)
    assert np.max(lam.real) < -10 * rho


def test_min_gain_falls_back_to_feasible_when_it_fails_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    """The min-gain objective fails numerically in every start (simulated): the same LMIs are solved
    as 'feasible', the design is returned, and the solver note says the gain was not minimized."""
    solve = LmiProblem.solve

    def fail_min_gain(self: LmiProblem, *args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        raw = solve(self, *args, **kwargs)  # type: ignore[arg-type]
        return replace(raw, status="solver_error: simulated") if self.objective is Objective.MIN_GAIN else raw

    monkeypatch.setattr(LmiProblem, "solve", fail_min_gain)
    spec = replace(load_design(_doc(objective="min-gain")), region=Region(alpha=0.5))
    design = lmifb.synthesize(spec, solver="CLARABEL")
    assert design.solver is not None and "this point solves 'feasible'" in (design.solver.note or "")
    assert np.max(_closed_loop_poles(design).real) < -0.5


def test_the_report_summary_states_the_conditioning_and_the_bound() -> None:
    from reports._summary import summary

    doc = json.loads(json.dumps(lmifb.synthesize(load_design(_doc()), solver="CLARABEL").to_json()))
    words = summary(doc)["gain"]
    assert "cond(X)" in words and "eigenvector condition" in words and "gain bound |λ| < 14.14 imposed" in words
    doc["conditioning"]["gain_bound"] = None
    assert "no gain bound" in summary(doc)["gain"]
