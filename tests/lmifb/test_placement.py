"""Tests of the pole-placement start (lmifb/_placement.py) and of its use in :func:`lmifb.synthesize`.

Equation numbers refer to the paper in ``../shared/paper/``. Expectations are computed independently of
the code under test: poles and eigen-decompositions with numpy, the LMI blocks (14)-(16) from
``lmifb.lmis`` and checked with ``numpy.linalg.eigvalsh``, every design certified by ``proofs_check`` from
its plain JSON.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import controllable_pairs

import lmifb
import lmifb._problem as problem_module
import proofs_check
from lmifb import DesignSpec, Feedback, Objective, Region, plant_from_vertices
from lmifb._placement import (
    exact_self_check,
    factored_margin,
    placed_points,
    projected_poles,
    real_eigenbasis,
    region_poles,
)
from lmifb.errors import SolverError
from lmifb.lmis import alpha_blocks, radius_blocks, theta_blocks
from lmifb.model import PlantVertex

REGIONS = st.builds(lambda a, r, t: Region(alpha=a, radius=r, theta_deg=t),
                    st.sampled_from([None, 0.0, 0.5, 3.0, 40.0]), st.sampled_from([None, 200.0, 1000.0]),
                    st.sampled_from([None, 30.0, 60.0]))


def _in_region(lam: np.ndarray, region: Region) -> bool:
    ok = lam.real < -(region.alpha or 0.0)
    if region.radius is not None:
        ok &= np.abs(lam) < region.radius
    if region.theta_deg is not None:
        ok &= np.abs(lam.imag) < -lam.real * math.tan(math.radians(region.theta_deg))
    return bool(np.all(ok))


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), region=REGIONS, outer=st.sampled_from([None, 50.0, 5000.0]),
       speed=st.sampled_from([1.0, 7.0, 300.0]))
def test_candidate_poles_are_real_distinct_and_strictly_inside(n, region, outer, speed) -> None:
    for poles in region_poles(n, region, outer, speed):
        assert poles.shape == (n,) and np.all(np.isreal(poles))
        assert len(set(poles.tolist())) == n
        assert _in_region(poles.astype(complex), region)
        if outer is not None:
            assert np.all(np.abs(poles) < outer)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9), region=REGIONS,
       outer=st.sampled_from([None, 50.0, 5000.0]))
def test_projected_poles_are_conjugate_distinct_inside_and_keep_what_is_inside(seed, n, region, outer) -> None:
    A = np.random.default_rng(seed).normal(size=(n, n)) * 3
    poles = projected_poles(A, region, outer)
    if poles is None:
        return
    assert poles.shape == (n,) and _in_region(poles, region)
    if outer is not None:
        assert np.all(np.abs(poles) < outer)
    assert np.allclose(np.sort_complex(poles), np.sort_complex(np.conj(poles)))      # conjugate pairs
    assert min(abs(a - b) for i, a in enumerate(poles) for b in poles[i + 1:]) > 0 if n > 1 else True
    lam = np.linalg.eigvals(A)
    caps = [c for c in (region.radius, outer) if c is not None]
    # an open-loop pole well inside the region (and away from the disk) is kept where it is
    d = 0.1 * max(region.alpha or 0.0, 0.05 * max(1.0, float(np.max(np.abs(lam)))))
    tan_t = math.tan(math.radians(region.theta_deg)) if region.theta_deg else math.inf
    for x in lam:
        deep = x.real < -((region.alpha or 0.0) + d) and abs(x.imag) < 0.95 * tan_t * -x.real
        if deep and (not caps or abs(x) < 0.9 * min(caps)):
            assert np.min(np.abs(poles - x)) < 1e-9 * max(1.0, abs(x))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9))
def test_real_eigenbasis_block_diagonalizes_into_normal_blocks(seed, n) -> None:
    A = np.random.default_rng(seed).normal(size=(n, n))
    V = real_eigenbasis(A)
    assert V is not None
    L = np.linalg.solve(V, A @ V)
    lam = np.linalg.eigvals(A)
    # L is block diagonal with 1x1 and [[a, b], [-b, a]] blocks: each block is normal, L L' = L' L
    scale = max(1.0, float(np.abs(A).max())) * np.linalg.cond(V)
    assert np.allclose(L @ L.T, L.T @ L, atol=1e-8 * scale ** 2)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(L)), np.sort_complex(lam), atol=1e-8 * scale)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 7), region=REGIONS)
def test_eigenvector_lyapunov_matrix_satisfies_every_region_lmi(seed, n, region) -> None:
    """Chilali-Gahinet: X = V V' proves D-stability for a diagonalizable matrix with its spectrum in
    the region (the matrix is built from a spectrum drawn inside it; B = 0, M = 0)."""
    rng = np.random.default_rng(seed)
    alpha, r = region.alpha or 0.0, region.radius or 1e3
    tan_t = math.tan(math.radians(region.theta_deg)) if region.theta_deg else 10.0
    lam = []
    while len(lam) < n:
        re = -rng.uniform(alpha + 0.05 * (1 + alpha), alpha + 0.5 * (1 + alpha))
        if len(lam) <= n - 2 and rng.random() < 0.5:
            im = rng.uniform(0.05, 0.9) * min(-re * tan_t, math.sqrt(max(r * r - re * re, 0.0)))
            lam += [complex(re, im), complex(re, -im)]
        else:
            lam.append(complex(re, 0.0))
    lam = np.array(lam)
    assert _in_region(lam, Region(alpha, region.radius, region.theta_deg))
    Lr = np.zeros((n, n))
    k = 0
    while k < n:
        if lam[k].imag:
            Lr[k:k + 2, k:k + 2] = [[lam[k].real, lam[k].imag], [-lam[k].imag, lam[k].real]]
            k += 2
        else:
            Lr[k, k] = lam[k].real
            k += 1
    T = rng.normal(size=(n, n)) + 3 * np.eye(n)
    A = T @ Lr @ np.linalg.inv(T)
    V = real_eigenbasis(A)
    assert V is not None
    X, B, M = V @ V.T, np.zeros((n, 1)), np.zeros((1, n))
    blocks = []
    if region.alpha is not None:
        blocks.append(np.block(alpha_blocks(A, B, X, M, region.alpha)))
    if region.radius is not None:
        blocks.append(np.block(radius_blocks(A, B, X, M, region.radius)))
    if region.theta_deg is not None:
        t = math.radians(region.theta_deg)
        blocks.append(np.block(theta_blocks(A, B, X, M, math.sin(t), math.cos(t))))
    for L in blocks:
        S = 0.5 * (L + L.T)
        assert np.linalg.eigvalsh(S)[-1] < 0, np.linalg.eigvalsh(S)[-1]


@settings(max_examples=25, deadline=None)
@given(pair=controllable_pairs(n_max=6, m_max=2), alpha=st.sampled_from([0.0, 1.0, 5.0]))
def test_placed_points_put_every_pole_in_the_region(pair, alpha) -> None:
    A, B = pair
    n, m = B.shape
    v = PlantVertex(A=A, B=B, H=np.zeros((n, 1)), C=np.zeros((1, n)), D=np.zeros((1, m)), G=np.zeros((1, 1)))
    region = Region(alpha=alpha)
    points = placed_points(v, region, None, hinf=False)
    if n <= 3:
        assert points, "place_poles found no gain for a small controllable pair"
    for V, X, M, K, mu in points:
        assert mu is None and np.allclose(X, V @ V.T) and np.allclose(M, K @ X)
        # numpy's poles of the placed loop: left of -alpha (place_poles' failures are filtered out)
        assert np.all(np.linalg.eigvals(A - B @ K).real < -alpha)


def _two_mass(k: float = 1.0) -> lmifb.PolytopicPlant:
    """Two unit masses, springs k (ground-1, 1-2), force on mass 2, disturbance on mass 1."""
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-2 * k, k, -0.02, 0], [k, -k, 0, -0.02]], dtype=float)
    B = np.array([[0], [0], [0], [1.0]])
    vertex = {"A": A, "B": B, "H": np.array([[0], [0], [1.0], [0]]), "C": np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]),
              "D": np.array([[0], [0.1]]), "G": np.zeros((2, 1))}
    return plant_from_vertices([vertex], positions=2)


def _fail_every_sdp(monkeypatch) -> None:
    def failed(self, region, solver="CLARABEL", timeout_s=None, backoff=None):
        return problem_module.RawSolution("solver_error: injected", None, None, None, None, 0.0, 0.0, solver)

    monkeypatch.setattr(problem_module.LmiProblem, "solve", failed)


@pytest.mark.parametrize("objective", [Objective.FEASIBLE, Objective.MIN_GAIN, Objective.HINF])
@pytest.mark.parametrize("feedback", [Feedback.POSITION, Feedback.STATE])
def test_when_every_sdp_fails_a_placed_point_is_certified(monkeypatch, objective, feedback) -> None:
    _fail_every_sdp(monkeypatch)
    spec = DesignSpec(name="placed", plant=_two_mass(), feedback=feedback,
                      region=Region(alpha=2.0, radius=60.0, theta_deg=60.0), objective=objective)
    design = lmifb.synthesize(spec, solver="CLARABEL")
    assert design.solver is not None and design.solver.name == "place_poles"
    assert "pole placement" in (design.solver.note or "") and design.solver.status == "placed (no SDP)"
    import scipy
    assert design.solver.version == scipy.__version__
    for v in design.augmented:
        lam = np.linalg.eigvals(v.A - v.B @ design.K)
        assert _in_region(lam, spec.region)
    if objective is Objective.HINF:
        assert design.mu is not None and design.mu > 0
    cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
    assert cert.verdict.value == "certified", [(c.id, c.status.value) for c in cert.checks if not c.passed]


def test_no_placed_point_for_a_polytope_or_with_input_limits(monkeypatch) -> None:
    """A placed point proves the LMIs at one vertex only (X is that loop's eigenvector matrix): a
    polytope needs a common X, so the failure stays a SolverError (inconclusive)."""
    _fail_every_sdp(monkeypatch)
    p1, p2 = _two_mass(1.0), _two_mass(1.5)
    plant = plant_from_vertices([{k: getattr(v, k) for k in "ABHCDG"} for v in (*p1.vertices, *p2.vertices)],
                                positions=2)
    spec = DesignSpec(name="poly", plant=plant, feedback=Feedback.STATE, region=Region(alpha=1.0),
                      objective=Objective.FEASIBLE)
    with pytest.raises(SolverError):
        lmifb.synthesize(spec, solver="CLARABEL")


@settings(max_examples=30, deadline=None)
@given(pair=controllable_pairs(n_max=5, m_max=2), seed=st.integers(0, 2**32 - 1),
       alpha=st.sampled_from([0.0, 0.5, 2.0]))
def test_exact_self_check_agrees_with_numpy_where_numpy_is_clear(pair, seed, alpha) -> None:
    """On well-conditioned random points (V, K) the rational check and numpy's eigenvalues of LMI (14)
    agree wherever the relative largest eigenvalue is at least 1e-8 away from 0."""
    A, B = pair
    n, m = B.shape
    rng = np.random.default_rng(seed)
    V, K = rng.normal(size=(n, n)) + 2 * np.eye(n), rng.normal(size=(m, n)) * 3
    v = PlantVertex(A=A, B=B, H=np.zeros((n, 0)), C=np.zeros((0, n)), D=np.zeros((0, m)), G=np.zeros((0, 0)))
    X = V @ V.T
    L = np.block(alpha_blocks(A, B, X, K @ X, alpha))
    top = np.linalg.eigvalsh(0.5 * (L + L.T))[-1] / np.linalg.norm(L, 2)
    region = Region(alpha=alpha)
    if abs(top) > 1e-8 and np.linalg.cond(V) < 1e4:
        assert exact_self_check(v, ["alpha"], region, V, K, None) == (top < 0)
        assert (factored_margin(v, ["alpha"], region, V, K, None) < 0) == (top < 0)
