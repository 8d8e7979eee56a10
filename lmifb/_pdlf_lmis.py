"""Analysis LMIs of a fixed gain: common (quadratic) and parameter-dependent Lyapunov certificates.

Equation numbers refer to the paper cited in README.md; the conditions are those of
``docs/proofs.md``, section "Parameter-dependent certificates", and of :mod:`proofs_check.pdlf`, which
re-checks every certificate made here. For the closed loop ``(A_i, B_i, C_i, D_i) = (A_cl, H_cl, C_cl,
G)`` at vertex ``i`` (Eq. (6)) and an LMI region ``(L, M)`` of size ``k``:

* quadratic (common ``P``; ``P = X^{-1}`` of the paper's Theorems 1-2 with ``M = K X``):
  ``L (x) P + He(M (x) P A_i) < 0`` and the bounded real lemma;
* parameter-dependent (``P_i`` per vertex, common multipliers ``F, G`` and ``J``), the extended
  conditions obtained with Finsler's lemma on ``[I (x) A, -I]``.

The problems are solved in power-of-two balanced coordinates ``x = T x_hat`` (exact congruences) and
the certificates are returned unscaled, as plain JSON entries.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, cast

import numpy as np
from scipy.linalg import matrix_balance, solve_continuous_lyapunov

Loop = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
_SOLVER = "CLARABEL"
_EPS = 1e-7


def region_matrices(family: str, param: float) -> tuple[np.ndarray, np.ndarray]:
    """``(L, M)`` of the LMI region (theta: the sector LMI (16) divided by ``sin(theta)``)."""
    if family == "alpha":
        return np.array([[2.0 * param]]), np.array([[1.0]])
    if family == "radius":
        return -param * np.eye(2), np.array([[0.0, 1.0], [0.0, 0.0]])
    if family == "theta":
        cot = 1.0 / math.tan(math.radians(param))
        return np.zeros((2, 2)), np.array([[1.0, cot], [-cot, 1.0]])
    raise ValueError(f"unknown region family {family!r}; expected alpha, radius or theta")


def balancing(loops: list[Loop], output: bool = False) -> np.ndarray:
    """A congruence ``T`` (``x = T x_hat``) with ``T^T P_0 T = I`` for the Lyapunov solution ``P_0`` of
    the mean closed loop, ``A^T P_0 + P_0 A = -Q`` (``Q = C^T C`` regularized when ``output``, else I).

    It only conditions the solver's problem (the certificate is stored unscaled and checked as stored);
    when ``P_0`` is not positive definite the power-of-two diagonal balancing of ``|A|`` is used."""
    A = cast(np.ndarray, sum(L[0] for L in loops) / len(loops))
    n = A.shape[0]
    Q = np.eye(n)
    if output and loops[0][2].size:
        CC = sum(L[2].T @ L[2] for L in loops) / len(loops)
        Q = CC + (np.trace(CC) / n + 1e-300) * 1e-3 * np.eye(n)
    try:
        P0 = solve_continuous_lyapunov(A.T, -Q)
        w, V = np.linalg.eigh((P0 + P0.T) / 2)
        if np.all(np.isfinite(w)) and w[0] > 1e-14 * w[-1]:
            return V / np.sqrt(w)[None, :]
    except (np.linalg.LinAlgError, ValueError):
        pass
    _, D = matrix_balance(sum(abs(L[0]) for L in loops) + 1e-300 * np.eye(n), permute=False)
    return np.diag(np.exp2(np.round(np.log2(np.diag(D)))))


def _scaled(loops: list[Loop], T: np.ndarray) -> list[Loop]:
    Ti = np.linalg.inv(T)
    return [(Ti @ A @ T, Ti @ B, C @ T, D) for A, B, C, D in loops]


def _sym(E: Any) -> Any:
    return (E + E.T) / 2


def _region_problem(cp, loops: list[Loop], family: str, param: float, kind: str):
    """Maximize ``t``: every block ``<= -t I``, ``P_i >= t I``, ``sum trace P_i = N n``."""
    L, M = region_matrices(family, param)
    n, k, N = loops[0][0].shape[0], L.shape[0], len(loops)
    Ps = [cp.Variable((n, n), symmetric=True) for _ in range(1 if kind == "quadratic" else N)]
    t = cp.Variable()
    F = G = None
    if kind != "quadratic":
        F, G = cp.Variable((k * n, k * n)), cp.Variable((k * n, k * n))
    cons = [P >> t * np.eye(n) for P in Ps] + [sum(cp.trace(P) for P in Ps) == len(Ps) * n]
    for i, (A, *_) in enumerate(loops):
        P = Ps[0] if len(Ps) == 1 else Ps[i]
        IA = np.kron(np.eye(k), A)
        if F is None:
            MPA = cp.kron(M, P) @ IA
            E = cp.kron(L, P) + MPA + MPA.T
        else:
            assert G is not None                  # F and G are created together
            top = cp.kron(L, P) + F @ IA + (F @ IA).T
            off = cp.kron(M, P) - F + IA.T @ G.T
            E = cp.bmat([[top, off], [off.T, -G - G.T]])
        cons.append(_sym(E) << -t * np.eye(E.shape[0]))
    return cp.Problem(cp.Maximize(t), cons), t, Ps, F, G


def _hinf_problem(cp, loops: list[Loop], kind: str):
    """Minimize ``mu``: every bounded-real block ``<= -eps I``, ``P_i >= eps I``."""
    n, p, ny = loops[0][0].shape[0], loops[0][1].shape[1], loops[0][2].shape[0]
    Ps = [cp.Variable((n, n), symmetric=True) for _ in range(1 if kind == "quadratic" else len(loops))]
    mu = cp.Variable(nonneg=True)
    F = G = J = None
    if kind != "quadratic":
        F, G, J = cp.Variable((n, n)), cp.Variable((n, n)), cp.Variable((p, n))
    cons = [P >> _EPS * np.eye(n) for P in Ps]
    for i, (A, B, C, D) in enumerate(loops):
        P = Ps[0] if len(Ps) == 1 else Ps[i]
        if F is None:
            E = cp.bmat([[P @ A + A.T @ P, P @ B, C.T], [B.T @ P, -mu * np.eye(p), D.T],
                         [C, D, -np.eye(ny)]])
        else:
            assert G is not None and J is not None    # F, G and J are created together
            r12, r13 = P - F + A.T @ G.T, F @ B + A.T @ J.T
            r23, r33 = G @ B - J.T, -mu * np.eye(p) + J @ B + B.T @ J.T
            E = cp.bmat([[F @ A + A.T @ F.T, r12, r13, C.T], [r12.T, -G - G.T, r23, np.zeros((n, ny))],
                         [r13.T, r23.T, r33, D.T], [C, np.zeros((ny, n)), D, -np.eye(ny)]])
        cons.append(_sym(E) << -_EPS * np.eye(E.shape[0]))
    return cp.Problem(cp.Minimize(mu), cons), mu, Ps, F, G, J


def _solve(problem) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")      # the status is read below; inaccurate is checked
            problem.solve(solver=_SOLVER)
    except Exception:  # noqa: BLE001 - a solver failure means "no certificate", never a crash
        return False
    return problem.status in ("optimal", "optimal_inaccurate")


def _unscale(T: np.ndarray, k: int, P, F, G, J=None) -> dict[str, Any]:
    """Back to the original coordinates: ``P = T^-T P_hat T^-1``, ``F = (I (x) T^-T) F_hat (I (x) T^-1)``,
    ``G`` alike, ``J = J_hat T^-1``."""
    Ti = np.linalg.inv(T)
    Tk = np.kron(np.eye(k), Ti)
    out: dict[str, Any] = {"P": [_symmetric(Ti.T @ _v(Pi) @ Ti).tolist() for Pi in P]}
    for key, X in (("F", F), ("G", G)):
        out[key] = None if X is None else (Tk.T @ _v(X) @ Tk).tolist()
    out["J"] = None if J is None else (_v(J) @ Ti).tolist()
    return out


def _symmetric(X: np.ndarray) -> np.ndarray:
    return (X + X.T) / 2


def _v(X) -> np.ndarray:
    return np.asarray(X.value, dtype=float)


def region_certificate(loops: list[Loop], family: str, param: float, kind: str, system: str,
                       T: np.ndarray) -> tuple[float, dict[str, Any]] | None:
    """``(t, certificate)`` with ``t > 0`` the margin of the scaled problem, or None."""
    import cvxpy as cp

    problem, t, Ps, F, G = _region_problem(cp, _scaled(loops, T), family, param, kind)
    if not _solve(problem) or t.value is None or not t.value > 1e-9:
        return None
    k = 1 if family == "alpha" else 2
    cert = {"family": family, "kind": kind, "param": float(param), "system": system}
    cert.update(_unscale(T, k, Ps, F, G))
    return float(t.value), cert


def hinf_certificate(loops: list[Loop], kind: str, system: str, T: np.ndarray
                     ) -> tuple[float, dict[str, Any]] | None:
    """``(mu, certificate)``: the certified level is stored slightly above the optimum."""
    import cvxpy as cp

    problem, mu, Ps, F, G, J = _hinf_problem(cp, _scaled(loops, T), kind)
    if not _solve(problem) or mu.value is None:
        return None
    level = float(mu.value) * (1 + 1e-6) + 1e-12
    cert = {"family": "hinf", "kind": kind, "param": level, "system": system}
    cert.update(_unscale(T, 1, Ps, F, G, J))
    return level, cert
