"""proofs_check.pdlf: parameter-dependent and common Lyapunov certificates of a fixed gain.

The certificates are solved here with cvxpy directly (the extended conditions of docs/proofs.md,
section "Parameter-dependent certificates"), independently of lmifb; the checker must prove the good
ones and refuse every corrupted one. Equation numbers refer to the paper in ``../shared/paper/``.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings

import cvxpy as cp
import numpy as np
import pytest

from proofs_check import parse_result
from proofs_check.pdlf import check_certificates, verify_certificates

from ._fixtures import make_result, quarter_car, quarter_car_parametric

C_DAMP, K_LO, K_HI = 0.4, 1.0, 4.0


def oscillator(k: float) -> dict:
    """Unit mass, spring k, damper 0.4: ``A = [[0, 1], [-k, -0.4]]`` (no disturbance, no output)."""
    return {"A": np.array([[0.0, 1.0], [-k, -C_DAMP]]), "B": np.array([[0.0], [1.0]]),
            "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 1)), "G": np.zeros((0, 0)),
            "S": np.eye(1), "E": np.zeros((1, 0))}


@pytest.fixture(scope="module")
def oscillator_doc() -> dict:
    """Stiffness k in [1, 4], open loop (state feedback, K = 0, audit)."""
    return make_result([oscillator(K_LO), oscillator(K_HI)], "state", K=np.zeros((1, 2)))


def _solve(problem: cp.Problem) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem.solve(solver="CLARABEL")


def extended_alpha(As: list[np.ndarray], alpha: float) -> dict | None:
    """Maximize t: ``[[2 alpha P_i + He(F A_i), P_i - F + A_i^T G^T], [*, -G - G^T]] <= -t I``."""
    n = As[0].shape[0]
    Ps = [cp.Variable((n, n), symmetric=True) for _ in As]
    F, G, t = cp.Variable((n, n)), cp.Variable((n, n)), cp.Variable()
    cons = [P >> t * np.eye(n) for P in Ps] + [sum(cp.trace(P) for P in Ps) == len(Ps) * n]
    for A, P in zip(As, Ps, strict=True):
        top = 2 * alpha * P + F @ A + A.T @ F.T
        off = P - F + A.T @ G.T
        E = cp.bmat([[top, off], [off.T, -G - G.T]])
        cons.append((E + E.T) / 2 << -t * np.eye(2 * n))
    problem = cp.Problem(cp.Maximize(t), cons)
    _solve(problem)
    if t.value is None or t.value <= 0:
        return None
    return {"family": "alpha", "kind": "parameter-dependent", "param": alpha, "system": "closed-loop",
            "P": [P.value.tolist() for P in Ps], "F": F.value.tolist(), "G": G.value.tolist()}


def common_alpha(As: list[np.ndarray], alpha: float) -> float:
    """Largest t with ``A_i^T P + P A_i + 2 alpha P <= -t I``, ``P >= t I``, ``trace P = n``."""
    n = As[0].shape[0]
    P, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [P >> t * np.eye(n), cp.trace(P) == n]
    cons += [A.T @ P + P @ A + 2 * alpha * P << -t * np.eye(n) for A in As]
    problem = cp.Problem(cp.Maximize(t), cons)
    _solve(problem)
    return float(t.value)


def test_the_oscillator_polytope_is_hurwitz_but_has_no_common_lyapunov_matrix() -> None:
    """The example itself, proved independently: with ``P(k) = [[k + eps c, eps], [eps, 1]]``,
    ``A(k)^T P(k) + P(k) A(k) = diag(-2 eps k, 2 (eps - c))`` (every k of the hull is Hurwitz), while
    ``A_1 A_2`` has a negative real eigenvalue ``lambda`` (exact: trace < 0, det > 0, discriminant
    > 0), so ``A_1 + tau A_2^-1`` with ``tau = -lambda`` is singular. A common P would also be a
    Lyapunov matrix of ``A_2^-1`` (congruence by ``A_2^-1``) and so of ``A_1 + tau A_2^-1``: none exists
    (the necessity half of Shorten and Narendra's condition for pairs of 2x2 Hurwitz matrices)."""
    eps = C_DAMP / 2
    for k in np.linspace(K_LO, K_HI, 31):
        A, P = oscillator(k)["A"], np.array([[k + eps * C_DAMP, eps], [eps, 1.0]])
        assert np.allclose(A.T @ P + P @ A, np.diag([-2 * eps * k, 2 * (eps - C_DAMP)]))
        assert np.all(np.linalg.eigvalsh(P) > 0)
    from fractions import Fraction as Q
    c = Q(2, 5)
    A1, A2 = [[0, 1], [-1, -c]], [[0, 1], [-4, -c]]
    P12 = [[sum(A1[i][k] * A2[k][j] for k in range(2)) for j in range(2)] for i in range(2)]
    trace, det = P12[0][0] + P12[1][1], P12[0][0] * P12[1][1] - P12[0][1] * P12[1][0]
    assert trace < 0 and det > 0 and trace * trace - 4 * det > 0     # two negative real eigenvalues
    assert common_alpha([oscillator(K_LO)["A"], oscillator(K_HI)["A"]], 0.0) < 0


def test_parameter_dependent_certificate_proves_what_no_common_x_can(oscillator_doc) -> None:
    cert = extended_alpha([oscillator(K_LO)["A"], oscillator(K_HI)["A"]], 0.0)
    assert cert is not None
    checks = verify_certificates(oscillator_doc, [cert])
    assert checks and all(c.passed for c in checks), [(c.id, c.status) for c in checks if not c.passed]
    assert any(c.family == "pdlf-exact" for c in checks)


def _corrupt(cert: dict, key: str, index: int | None, delta: np.ndarray) -> dict:
    out = copy.deepcopy(cert)
    if index is None:
        out[key] = (np.array(out[key]) + delta).tolist()
    else:
        out[key][index] = (np.array(out[key][index]) + delta).tolist()
    return out


@pytest.mark.parametrize(("key", "index", "delta"), [
    ("P", 0, np.array([[-5.0, 0.0], [0.0, 0.0]])),          # P_1 indefinite
    ("P", 1, np.array([[0.0, 3.0], [3.0, 0.0]])),           # P_2 changed: the vertex-2 LMI breaks
    ("F", None, np.array([[0.0, 0.0], [0.0, 5.0]])),        # the slack
    ("G", None, np.array([[-3.0, 0.0], [0.0, -3.0]])),      # the other slack
])
def test_a_corrupted_certificate_is_refused(oscillator_doc, key, index, delta) -> None:
    cert = extended_alpha([oscillator(K_LO)["A"], oscillator(K_HI)["A"]], 0.0)
    bad = _corrupt(cert, key, index, delta)
    checks = verify_certificates(oscillator_doc, [bad])
    assert any(c.status.value == "fail" for c in checks)
    assert not all(c.passed for c in checks)


def test_a_level_the_certificate_does_not_reach_is_refused(oscillator_doc) -> None:
    """The decay rate of the oscillator is c/2 = 0.2 at every k >= c^2/4: alpha = 0.25 is false."""
    cert = extended_alpha([oscillator(K_LO)["A"], oscillator(K_HI)["A"]], 0.1)
    assert cert is not None and all(c.passed for c in verify_certificates(oscillator_doc, [cert]))
    checks = verify_certificates(oscillator_doc, [{**cert, "param": 0.25}])
    assert not all(c.passed for c in checks)


def test_the_common_x_claim_is_refused_for_the_oscillator(oscillator_doc) -> None:
    """A 'quadratic' entry with any P (here the mean of the vertex Lyapunov solutions) cannot pass."""
    from scipy.linalg import solve_continuous_lyapunov
    Ps = [solve_continuous_lyapunov(oscillator(k)["A"].T, -np.eye(2)) for k in (K_LO, K_HI)]
    cert = {"family": "alpha", "kind": "quadratic", "param": 0.0, "P": [((Ps[0] + Ps[1]) / 2).tolist()]}
    assert any(c.status.value == "fail" for c in verify_certificates(oscillator_doc, [cert]))


def test_malformed_certificates_fail_with_the_reason(oscillator_doc) -> None:
    checks = verify_certificates(oscillator_doc, [{"family": "alpha", "kind": "parameter-dependent",
                                                   "param": 0.0, "P": [np.eye(2).tolist()] * 2}])
    assert [c.id for c in checks if not c.passed] == ["pdlf.alpha.1.format"]
    assert "multipliers" in checks[-1].evidence["reason"]


def extended_hinf(loops, mu_scale: float = 1.0) -> dict:
    """Minimize mu over the extended bounded-real conditions (primal, common F, G, J)."""
    n, p, ny = loops[0][0].shape[0], loops[0][1].shape[1], loops[0][2].shape[0]
    Ps = [cp.Variable((n, n), symmetric=True) for _ in loops]
    F, G, J, mu = cp.Variable((n, n)), cp.Variable((n, n)), cp.Variable((p, n)), cp.Variable()
    cons = [P >> 1e-8 * np.eye(n) for P in Ps]
    for (A, B, C, D), P in zip(loops, Ps, strict=True):
        r12, r13 = P - F + A.T @ G.T, F @ B + A.T @ J.T
        r23, r33 = G @ B - J.T, -mu * np.eye(p) + J @ B + B.T @ J.T
        E = cp.bmat([[F @ A + A.T @ F.T, r12, r13, C.T], [r12.T, -G - G.T, r23, np.zeros((n, ny))],
                     [r13.T, r23.T, r33, D.T], [C, np.zeros((ny, n)), D, -np.eye(ny)]])
        cons.append((E + E.T) / 2 << -1e-8 * np.eye(E.shape[0]))
    problem = cp.Problem(cp.Minimize(mu), cons)
    _solve(problem)
    return {"family": "hinf", "kind": "parameter-dependent", "param": float(mu.value) * 1.0001 * mu_scale,
            "system": "closed-loop", "P": [P.value.tolist() for P in Ps], "F": F.value.tolist(),
            "G": G.value.tolist(), "J": J.value.tolist()}


def _position_loops(doc: dict, data) -> list:
    from proofs_check import closed_loop
    return [(c.A, c.H, c.C, c.G) for c in (closed_loop("position", v, data.K) for v in data.vertices)]


@pytest.fixture(scope="module")
def suspension_doc() -> dict:
    """The quarter car with Ms in [1.5, 2.5] given by expressions (box scope: lifted 1/Ms, radii)."""
    return make_result([quarter_car(1.5), quarter_car(2.5)], "position", alpha=0.5, hinf=True,
                       parametric=quarter_car_parametric())


def test_hinf_certificate_on_the_box_with_the_scope_radii(suspension_doc) -> None:
    from proofs_check import hinf_norm
    data = parse_result(suspension_doc)
    loops = _position_loops(suspension_doc, data)
    cert = extended_hinf(loops)
    checks = verify_certificates(suspension_doc, [cert])
    assert all(c.passed for c in checks), [(c.id, c.status, c.margin) for c in checks if not c.passed]
    worst = max(hinf_norm(*loop).value for loop in loops)
    assert worst ** 2 <= cert["param"]
    low = {**cert, "param": 0.98 * worst ** 2}        # below the true norm at a vertex: must fail
    assert any(c.status.value == "fail" for c in verify_certificates(suspension_doc, [low]))


def test_the_radii_are_covered(suspension_doc) -> None:
    """The same certificate with the vertex plants known only to within huge radii is not proved."""
    from proofs_check.scope import derive_scope
    stored = parse_result(suspension_doc)
    scope = derive_scope(stored)
    assert scope.radii is not None
    cert = extended_hinf(_position_loops(suspension_doc, stored))
    wide = tuple(dataclasses.replace(r, A=np.abs(r.A) + 0.05 * np.abs(v.A), B=np.abs(r.B) + 0.05 * np.abs(v.B))
                 for r, v in zip(scope.radii, scope.vertices, strict=True))
    narrow = dataclasses.replace(stored, vertices=scope.vertices, radii=scope.radii)
    assert all(c.passed for c in check_certificates(narrow, [cert], stored.vertices))
    checks = check_certificates(dataclasses.replace(narrow, radii=wide), [cert], stored.vertices)
    assert not all(c.passed for c in checks)
