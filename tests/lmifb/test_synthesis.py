"""Tests of lmifb.synthesis: Theorems 1-2 on the augmented systems, preconditions and refusals.

Equation numbers refer to the paper in ``../shared/paper/``. Whatever ``synthesize`` returns is checked
here independently: eigenvalues of ``A_aug,i - B_aug,i K`` (numpy) must lie in S(alpha, r, theta) of
Eq. (13) at every vertex, and for the H-inf objective the exact H-inf norm of every vertex closed loop
(slycot ``ab13dd``) must not exceed the guaranteed cost ``gamma = sqrt(mu)`` of Theorem 1.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import slycot
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from strategies import mechanical_plants, polytopic_plants, regions

import lmifb
from lmifb import (
    AssumptionError,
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

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SYNTHESIS_EXAMPLES = sorted(p for p in EXAMPLES.glob("*.json") if "gain" not in json.loads(p.read_text()))
PROPERTY = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                          HealthCheck.filter_too_much])


def _doc(name: str) -> dict[str, Any]:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


def _in_region(lam: np.ndarray, region: Region) -> bool:
    x, y = lam.real, lam.imag
    ok = x < -(region.alpha or 0.0)
    if region.radius is not None:
        ok &= np.abs(lam) < region.radius
    if region.theta_deg is not None:
        ok &= np.abs(y) < -x * np.tan(np.deg2rad(region.theta_deg))
    return bool(np.all(ok))


def _hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> float:
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    gpeak, _ = slycot.ab13dd("C", "I", "N", "D", n, m, p, A, np.eye(n), B, C, D)
    return float(gpeak)


def _check_design(d: lmifb.Design) -> None:
    """The independent checks of every returned design (numpy eigenvalues, slycot H-inf norm)."""
    spec = d.spec
    assert d.K.shape == (spec.plant.m, spec.n_aug)
    assert np.all(np.linalg.eigvalsh(d.X) > 0)
    scale = np.linalg.norm(d.K, 2) * np.linalg.norm(d.X, 2)
    np.testing.assert_allclose(d.K @ d.X, d.M, rtol=0, atol=1e-10 * scale)   # K = M X^-1
    for a in d.augmented:
        lam = np.linalg.eigvals(a.A - a.B @ d.K)
        assert _in_region(lam, spec.region), (spec.region, lam)
        if spec.objective is Objective.HINF:
            norm = _hinf_norm(a.A - a.B @ d.K, a.H, a.C - a.D @ d.K, a.G)
            assert norm <= d.gamma * (1 + 1e-6), (norm, d.gamma)


# ---------------------------------------------------------------- shipped examples

@pytest.fixture(scope="module", params=SYNTHESIS_EXAMPLES, ids=[p.stem for p in SYNTHESIS_EXAMPLES])
def example_design(request: pytest.FixtureRequest) -> lmifb.Design:
    return lmifb.synthesize(load_design(request.param))


def test_example_poles_in_region_and_hinf_bound(example_design: lmifb.Design) -> None:
    _check_design(example_design)
    assert example_design.solver is not None and example_design.solver.status == "optimal"
    assert example_design.solver.self_check_max_eig < 0
    fam = example_design.families
    assert ("hinf" in fam) is (example_design.spec.objective is Objective.HINF)
    assert [f for f in fam if f != "hinf"] == example_design.spec.region.families()


def test_suspension_examples_have_a_finite_guaranteed_cost() -> None:
    for name in ("quanser_suspension_position", "quanser_suspension_velocity"):
        d = lmifb.synthesize(load_design(_doc(name)))
        assert d.gamma is not None and 0 < d.gamma < np.inf
        assert d.mu == pytest.approx(d.gamma**2, rel=1e-12)


def test_pendulum_position_matches_the_paper_region() -> None:
    d = lmifb.synthesize(load_design(_doc("pendulum_position")))
    assert d.gamma is None and d.mu is None
    for a in d.augmented:                                         # alpha = 2, r = 40 (Section V-A-1)
        lam = np.linalg.eigvals(a.A - a.B @ d.K)
        assert lam.real.max() < -2 and np.abs(lam).max() < 40


# ---------------------------------------------------------------- refusals

def test_uncontrollable_plant_is_refused() -> None:
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-1, 0, -0.1, 0], [0, -4, 0, -0.1]])
    B = np.array([[0], [0], [1], [0]])                            # second mass is never actuated
    plant = plant_from_vertices([{"A": A, "B": B}])
    spec = DesignSpec(name="x", plant=plant, feedback=Feedback.POSITION, region=Region(alpha=0.1))
    with pytest.raises(AssumptionError, match=r"plant vertex 1 is not controllable: the PBH margin .* "
                                              r"Theorems 3 and 4 assume \(A, B\) controllable"):
        lmifb.synthesize(spec)


@given(mechanical_plants(q_max=3, m_max=2, rigid=True))
@settings(deadline=None)
def test_rigid_body_mode_is_refused_for_velocity_feedback(pl: dict) -> None:
    plant = plant_from_vertices([{"A": pl["A"], "B": pl["B"]}], positions=pl["q"])
    assert abs(np.linalg.det(pl["A"])) < 1e-6 * max(1.0, np.linalg.norm(pl["A"])) ** plant.n
    spec = DesignSpec(name="x", plant=plant, feedback=Feedback.VELOCITY, region=Region(alpha=0.1))
    with pytest.raises(AssumptionError, match=r"velocity feedback needs det\(A\) != 0 at every vertex "
                                              r"\(Theorem 4, Remark 3\); vertex 1 has det\(A\) = 0|"
                                              r"not controllable"):
        lmifb.synthesize(spec)


def test_rigid_body_pendulum_velocity_names_theorem_4() -> None:
    doc = _doc("pendulum_velocity")
    doc["plant"]["A"] = [[0, 1], [0, 0]]                          # g = 0: a free rotor, det(A) = 0
    with pytest.raises(AssumptionError, match=r"Theorem 4, Remark 3\); vertex 1 has det\(A\) = 0"):
        lmifb.synthesize(load_design(doc))


def test_nothing_to_design() -> None:
    doc = _doc("pendulum_position")
    doc["region"] = {}
    with pytest.raises(lmifb.DesignFileError, match=r"\$.region: nothing to design: .*give region.alpha") \
            as info:
        lmifb.synthesize(load_design(doc))
    assert info.value.problems[0][0] == "$.region"


@pytest.mark.parametrize(("region", "culprit"), [
    ({"alpha": 10, "radius": 10.5}, "radius"),
    ({"alpha": 2, "radius": 40, "theta_deg": 1}, "theta"),
    ({"alpha": 30, "radius": 31, "theta_deg": 1}, None),
])
def test_infeasible_region_names_its_culprit(region: dict, culprit: str | None) -> None:
    doc = _doc("pendulum_position")
    doc["region"] = region
    spec = load_design(doc)                     # alpha < radius: the region is not empty
    hint = f"; removing '{culprit}' makes it feasible" if culprit else ""
    with pytest.raises(InfeasibleError, match=r"the LMIs of Theorems 1-2 are infeasible \(CLARABEL: "
                                              rf"infeasible; dual certificate over .*\) for region .*{hint}") as info:
        lmifb.synthesize(spec)
    assert info.value.culprit == culprit
    assert info.value.status == "infeasible"


class _StubProblem:
    """Stands in for LmiProblem to reach the refusal paths that follow a solver answer."""

    build_time_s = 0.0
    t = np.ones(3)

    def __init__(self, raw: RawSolution) -> None:
        self.raw = raw

    def solve(self, region: Region, solver: str, timeout: float | None) -> RawSolution:
        return self.raw


def _raw(status: str, X: np.ndarray | None, M: np.ndarray | None) -> RawSolution:
    return RawSolution(status, X, M, None, 1.0, 0.0, 0.0, "CLARABEL")


@pytest.mark.parametrize(("raw", "message"), [
    (_raw("optimal_inaccurate", np.eye(3), np.zeros((1, 3))),
     r"did not return a usable optimum \(status: optimal_inaccurate\); the design is inconclusive"),
    (_raw("user_limit", None, None), r"status: user_limit"),
    (_raw("optimal", -np.eye(3), np.zeros((1, 3))), r"X is not positive definite"),
    (_raw("optimal", np.eye(3), np.zeros((1, 3))),
     r"LMI 'alpha' at vertex 1 is violated \(relative max eigenvalue .*\); not certified"),
])
def test_untrustworthy_solver_answers_are_solver_errors(raw: RawSolution, message: str) -> None:
    spec = load_design(_doc("pendulum_position"))
    with pytest.raises(SolverError, match=message) as info:
        lmifb.synthesize(spec, problem=_StubProblem(raw))
    assert info.value.status == raw.status


# ---------------------------------------------------------------- properties on random plants

def _two_vertex(pl: dict, factor: float, with_output: bool) -> list[dict]:
    """Vertex 2 scales the force rows (a mass change): S and E stay the same, as Eq. (17) requires."""
    q, n = pl["q"], 2 * pl["q"]
    A2, B2, H2 = pl["A"].copy(), pl["B"] * factor, pl["H"].copy()
    A2[q:] *= factor
    H2[q:] *= factor
    out = {}
    if with_output:
        out = {"C": np.hstack([np.eye(1, q), np.zeros((1, q))]), "D": np.zeros((1, pl["m"])),
               "G": np.zeros((1, pl["p"]))}
    assert out.get("C", np.zeros((0, n))).shape[1] == n
    return [{"A": pl["A"], "B": pl["B"], "H": pl["H"], **out}, {"A": A2, "B": B2, "H": H2, **out}]


def _synthesize_or_none(spec: DesignSpec) -> lmifb.Design | None:
    try:
        d = lmifb.synthesize(spec, solver="CLARABEL")   # explicit: no slow SCS fallback
    except (InfeasibleError, SolverError) as exc:
        event(f"refused: {type(exc).__name__}")
        return None
    event("designed")
    return d


@PROPERTY
@given(mechanical_plants(q_max=3, m_max=2), st.floats(0.7, 1.3), regions(),
       st.sampled_from([Feedback.POSITION, Feedback.VELOCITY, Feedback.STATE]),
       st.sampled_from([Objective.HINF, Objective.MIN_GAIN, Objective.FEASIBLE]))
def test_whatever_synthesize_returns_is_in_the_region(pl: dict, factor: float, region: dict,
                                                      feedback: Feedback, objective: Objective) -> None:
    if pl["p"] == 0 and objective is Objective.HINF:
        objective = Objective.MIN_GAIN
    plant = plant_from_vertices(_two_vertex(pl, factor, objective is Objective.HINF), positions=pl["q"])
    spec = DesignSpec(name="prop", plant=plant, feedback=feedback, region=Region(**region),
                      objective=objective)
    d = _synthesize_or_none(spec)
    if d is not None:
        _check_design(d)


@PROPERTY
@given(polytopic_plants(q_max=3, m_max=2, n_params=(1, 1)),
       st.sampled_from([Feedback.POSITION, Feedback.VELOCITY]), st.floats(0.0, 2.0))
def test_hinf_bound_holds_on_polytopic_plants(pp: dict, feedback: Feedback, alpha: float) -> None:
    q = pp["q"]
    verts = [{"A": v["A"], "B": v["B"], "H": np.hstack([v["H"], np.vstack([np.zeros((q, 1)),
                                                                            np.ones((q, 1))])]),
              "C": np.hstack([np.ones((1, q)), np.zeros((1, q))])} for v in pp["vertices"]]
    plant = plant_from_vertices(verts, positions=q)
    spec = DesignSpec(name="prop", plant=plant, feedback=feedback, region=Region(alpha=alpha),
                      objective=Objective.HINF)
    d = _synthesize_or_none(spec)
    if d is not None:
        assert d.gamma is not None
        _check_design(d)


@pytest.mark.slow
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mechanical_plants(q_max=5, m_max=3), st.floats(0.6, 1.4), regions(),
       st.sampled_from([Feedback.POSITION, Feedback.VELOCITY]))
def test_bigger_plants_hinf_and_region(pl: dict, factor: float, region: dict, feedback: Feedback) -> None:
    objective = Objective.HINF if pl["p"] else Objective.MIN_GAIN
    plant = plant_from_vertices(_two_vertex(pl, factor, objective is Objective.HINF), positions=pl["q"])
    spec = DesignSpec(name="slow", plant=plant, feedback=feedback, region=Region(**region),
                      objective=objective)
    d = _synthesize_or_none(spec)
    if d is not None:
        _check_design(d)


_BENIGN_A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-2, 1, -0.2, 0.1], [1, -2, 0.1, -0.2]])
_BENIGN_B, _BENIGN_H = np.array([[0], [0], [1], [0.5]]), np.array([[0], [0], [0.3], [1]])


def _benign_spec(region: Region, objective: Objective) -> DesignSpec:
    verts = [{"A": _BENIGN_A, "B": _BENIGN_B * f, "H": _BENIGN_H, "C": [[1, 0, 0, 0]]} for f in (0.8, 1.2)]
    return DesignSpec(name="benign", plant=plant_from_vertices(verts), feedback=Feedback.POSITION,
                      region=region, objective=objective)


def test_synthesis_of_a_benign_plant_succeeds() -> None:
    """Guards the properties above against vacuity: a mild region on a benign plant is designed."""
    _check_design(lmifb.synthesize(_benign_spec(Region(alpha=0.2), Objective.MIN_GAIN), solver="CLARABEL"))


def test_synthesis_of_a_benign_plant_with_a_disk() -> None:
    spec = _benign_spec(Region(alpha=0.2, radius=20), Objective.MIN_GAIN)
    _check_design(lmifb.synthesize(spec, solver="CLARABEL"))
