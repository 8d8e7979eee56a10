"""Refusals of lmifb.synthesis: "infeasible" only with a dual certificate; no false refusals.

Equation numbers refer to the paper in ``../shared/paper/``. Velocity feedback needs ``det(A) != 0``
(Theorem 4, Remark 3); as ``det(A) -> 0`` the augmented pair of Eq. (38) approaches an uncontrollable
one and the design LMIs (14) become badly conditioned, but they stay feasible. Feasibility is shown
here independently: a pole-placement gain (scipy) puts the closed loop in the region.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

import lmifb
from lmifb import (
    DesignSpec,
    Feedback,
    InfeasibleError,
    Objective,
    Region,
    SolverError,
    load_design,
    plant_from_vertices,
)
from lmifb._problem import RawSolution
from proofs_check import Status, check_infeasibility

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _soft_two_mass(k_wall: float, k_coupling: float = 1.0, c: float = 0.2) -> dict:
    """Two masses, the first tied to the wall by a soft spring: ``det(A) = k_wall k_coupling``."""
    K = np.array([[k_wall + k_coupling, -k_coupling], [-k_coupling, k_coupling]])
    C = c * np.array([[2.0, -1.0], [-1.0, 1.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -C]])
    return {"A": A, "B": np.array([[0.0], [0.0], [1.0], [0.0]]), "H": np.array([[0.0], [0.0], [0.0], [1.0]]),
            "C": np.array([[0.0, 1.0, 0.0, 0.0]]), "D": np.array([[0.1]]), "G": np.zeros((1, 1))}


def _spec(v: dict, alpha: float, objective: Objective) -> DesignSpec:
    plant = plant_from_vertices([v], positions=2)
    return DesignSpec(name="soft", plant=plant, feedback=Feedback.VELOCITY, region=Region(alpha=alpha),
                      objective=objective)


def _pole_placement_is_feasible(v: dict, alpha: float) -> bool:
    """Independent: (A_tv, B_tv) of Eq. (38) with poles placed at -2 alpha ... -4 alpha."""
    n = v["A"].shape[0]
    A = np.block([[v["A"], np.zeros((n, 1))], [np.zeros((1, n + 1))]])
    B = np.vstack([v["B"], -np.eye(1)])
    K = scipy.signal.place_poles(A, B, -alpha * np.linspace(2.0, 4.0, n + 1)).gain_matrix
    return bool(np.max(np.linalg.eigvals(A - B @ K).real) < -alpha)


@pytest.mark.parametrize(("det", "alpha"), [(1e-3, 0.05), (1e-6, 0.05), (1e-9, 0.005)])
@pytest.mark.parametrize("objective", [Objective.FEASIBLE, Objective.MIN_GAIN, Objective.HINF])
def test_small_det_velocity_feedback_is_never_refused_as_infeasible(det, alpha, objective):
    """Issue 10.4: these feasible designs were reported infeasible (exit 1) from an
    'infeasible_inaccurate' status or an unproved 'infeasible'."""
    v = _soft_two_mass(det)
    assert abs(np.linalg.det(v["A"])) == pytest.approx(det, rel=1e-3)
    assert _pole_placement_is_feasible(v, alpha)
    try:
        design = lmifb.synthesize(_spec(v, alpha, objective), solver="CLARABEL")
    except SolverError:           # inconclusive is allowed (an honest "could not solve it")
        assert det < 1e-3, "det(A) = 1e-3 is well within reach and must be designed"
        return
    a = design.augmented[0]
    assert np.max(np.linalg.eigvals(a.A - a.B @ design.K).real) < -alpha


@pytest.mark.parametrize("objective", [Objective.FEASIBLE, Objective.HINF])
def test_det_1e_6_is_designed(objective):
    """det(A) = 1e-6 needs a Lyapunov matrix with condition 1e11 (solved in the Riccati coordinates
    of the alpha-shifted system), and gamma >= the static compliance 1e6 (performance scaling)."""
    v = _soft_two_mass(1e-6)
    design = lmifb.synthesize(_spec(v, 0.05, objective), solver="CLARABEL")
    a = design.augmented[0]
    assert np.max(np.linalg.eigvals(a.A - a.B @ design.K).real) < -0.05
    if objective is Objective.HINF:
        static = abs(float((v["C"] @ np.linalg.solve(v["A"], v["H"]))[0, 0]))
        assert design.gamma >= static * (1 - 1e-6)          # velocity feedback cannot change it


def _pendulum(region: dict) -> DesignSpec:
    doc = json.loads((EXAMPLES / "pendulum_position.json").read_text())
    doc["region"] = region
    return load_design(doc)


@pytest.mark.parametrize("region", [{"alpha": 10, "radius": 10.5},
                                    {"alpha": 2, "radius": 40, "theta_deg": 1}])
def test_proved_infeasibility_carries_a_certificate_that_proofs_check_proves(region):
    with pytest.raises(InfeasibleError, match=r"infeasible \(CLARABEL: infeasible; dual certificate over") \
            as info:
        lmifb.synthesize(_pendulum(region))
    cert = info.value.certificate
    assert cert["schema"] == "lmifb/infeasibility/v1"
    assert set(cert["certificate"]["families"]) <= {"alpha", "radius", "theta"}
    assert cert["certificate"]["vertices"] == [1, 2]
    assert json.loads(json.dumps(cert)) == cert                  # plain JSON
    checks = check_infeasibility(cert)
    assert all(c.status is Status.PASS for c in checks), [c.to_json() for c in checks]


class _Stub:
    build_time_s = 0.0
    t = np.ones(3)

    def __init__(self, status: str) -> None:
        self.status = status

    def solve(self, region: Region, solver: str, timeout: float | None) -> RawSolution:
        return RawSolution(self.status, None, None, None, None, 0.0, 0.0, "CLARABEL")


@pytest.mark.parametrize("status", ["infeasible", "infeasible_inaccurate"])
def test_solver_infeasibility_of_a_feasible_problem_is_a_solver_error(status):
    """The pendulum with its own region is feasible: no certificate exists, so a solver that says
    'infeasible' is not believed."""
    spec = load_design(json.loads((EXAMPLES / "pendulum_position.json").read_text()))
    with pytest.raises(SolverError, match=r"the solver reported infeasibility \(CLARABEL: "
                                          rf"{status}\) but no dual certificate was found") as info:
        lmifb.synthesize(spec, problem=_Stub(status))
    assert info.value.status == status


def test_numerical_failure_with_a_culprit_is_a_solver_error_not_infeasible():
    spec = _pendulum({"alpha": 2, "radius": 40})        # feasible: no certificate to find
    with pytest.raises(SolverError, match=r"status: solver_error: boom.*a hint, not an infeasibility "
                                          r"certificate|status: solver_error: boom\); the design"):
        lmifb.synthesize(spec, problem=_Stub("solver_error: boom"))


@pytest.mark.parametrize("objective", [Objective.FEASIBLE, Objective.MIN_GAIN, Objective.HINF])
def test_det_1e_3_designs_are_certified(objective):
    """Before: min-gain 'optimal_inaccurate', H-inf a solver error (gamma >= 1001); now certified."""
    from proofs_check import Verdict, verify

    design = lmifb.synthesize(_spec(_soft_two_mass(1e-3), 0.05, objective), solver="CLARABEL")
    cert = verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)


def test_det_1e_6_design_is_designed_and_nothing_false_is_claimed():
    """Before: 'infeasible' (exit 1). Now designed in the Riccati coordinates. A feasibility design's
    gain is the solver's choice among the feasible ones, and it depends on the machine's BLAS kernels:
    ||K|| ~ 1.5e4 on the Intel machines of earlier runs (certified), 7e4 on AMD EPYC (2026-12-25), where
    the realized loop's comparison with the design loop has an a-priori error bound above its 1e-3
    limit (cond(sI - A) ~ 6e13) and is *inconclusive*. So: designed, no check fails, every check that
    is not those comparisons passes, and they are undecided only for that stated reason."""
    from proofs_check import Verdict, verify
    from proofs_check._check import Status

    design = lmifb.synthesize(_spec(_soft_two_mass(1e-6), 0.005, Objective.FEASIBLE), solver="CLARABEL")
    cert = verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict in (Verdict.CERTIFIED, Verdict.INCONCLUSIVE), (cert.failed, cert.inconclusive)
    assert not cert.failed
    for check in cert.checks:
        if check.status is Status.PASS:
            continue
        assert check.status is Status.INCONCLUSIVE, check
        assert check.id in ("equivalence.tf.v1", "equivalence.trajectory.v1"), check
        assert "too ill-conditioned for this comparison to decide" in check.evidence["reason"], check


def test_det_1e_6_min_gain_design_is_certified():
    """The same plant with the smallest gain (||K|| ~ 17): certified, comparisons included."""
    from proofs_check import Verdict, verify

    design = lmifb.synthesize(_spec(_soft_two_mass(1e-6), 0.005, Objective.MIN_GAIN), solver="CLARABEL")
    cert = verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)


def test_a_gain_that_misses_the_region_is_a_solver_error():
    """The last self-check: K = M X^-1 from an ill-conditioned X can hold the LMIs to working precision
    and still not place the poles; then the design is refused, never returned."""
    from lmifb.augment import augment
    from lmifb.synthesis import _check_poles

    spec = _spec(_soft_two_mass(1e-3), 0.05, Objective.FEASIBLE)
    vertices = augment(spec.plant, spec.feedback)
    with pytest.raises(SolverError, match=r"the gain K = M X\^-1 puts a closed-loop pole at .* outside "
                                          r"the region"):
        _check_poles(vertices, spec.region, np.zeros((1, 5)), "optimal")
    design = lmifb.synthesize(spec, solver="CLARABEL")
    _check_poles(vertices, spec.region, design.K, "optimal")          # a good gain passes
