"""Audit mode: search a common Lyapunov matrix for a given gain and verify it (family ``lyapunov``).

Equation numbers refer to the paper in ``../shared/paper/``. Without a stored X (``lmi`` null) the
region claims of Theorem 2 can still be proved for the given K if some ``X > 0`` satisfies the analysis
LMIs (14)-(16) with ``M = K X`` at every vertex (they are affine in beta, so the vertices cover the
polytope). Candidates, in order:

1. Lyapunov equations ``(A_cl + alpha I) X + X (A_cl + alpha I)^T = -I`` at the centroid and at each
   vertex, the sum of the vertex solutions, and the Stein equation of the disk ``X - A X A^T / r^2 = I``;
2. optionally, an SDP search with cvxpy (imported lazily; only a search tool).

Whatever a candidate is, it is verified by :func:`proofs_check.lmi.lmi_checks` with rigorous
floating-point bounds. Not finding one is reported as inconclusive ("only sampled"), never as a pass.
The H-infinity audit does the same with the bounded real lemma, LMI (12) with ``M = K X``, for an X and
mu found by the SDP; the certified bound is ``sqrt(mu)``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.linalg import solve_continuous_lyapunov, solve_discrete_lyapunov

from ._check import Check
from ._data import ResultData
from .augment import augment, closed_loop
from .lmi import Tracked, lmi_checks, matmul, region_families, symmetric_part

_SOLVER = {"solver": "CLARABEL"}


def _closed_loops(data: ResultData) -> list[np.ndarray]:
    return [closed_loop(data.feedback, v, data.K).A for v in data.vertices]


def _normalized(X: np.ndarray) -> np.ndarray | None:
    X = (X + X.T) / 2
    if not np.all(np.isfinite(X)) or np.trace(X) <= 0:
        return None
    return X * (X.shape[0] / np.trace(X))


def equation_candidates(data: ResultData) -> list[tuple[str, np.ndarray]]:
    """Lyapunov / Stein equation solutions at the centroid and the vertices."""
    loops = _closed_loops(data)
    n = loops[0].shape[0]
    alpha = data.region.alpha or 0.0
    shifted = [A + alpha * np.eye(n) for A in loops]
    out = [("lyapunov-centroid", solve_continuous_lyapunov(sum(shifted) / len(shifted), -np.eye(n)))]
    vertex = [solve_continuous_lyapunov(A, -np.eye(n)) for A in shifted]
    out += [(f"lyapunov-vertex{i + 1}", X) for i, X in enumerate(vertex)]
    out.append(("lyapunov-vertex-sum", sum(_normalized(X) if _normalized(X) is not None else 0 * X
                                           for X in vertex)))
    if data.region.radius is not None:
        centre = sum(loops) / len(loops) / data.region.radius
        out.append(("stein-centroid", solve_discrete_lyapunov(centre, np.eye(n))))
    return [(name, Xn) for name, X in out if (Xn := _normalized(X)) is not None]


def _sdp_region(data: ResultData, families) -> np.ndarray | None:
    """Maximize t with every analysis LMI <= -t I, X_hat >= t I, trace X_hat = n (cvxpy, optional).

    The search runs in balanced coordinates ``X = D X_hat D`` (then once more with ``D`` refined so
    that ``X_hat`` has a unit diagonal), so that the units of the states do not decide whether a
    Lyapunov matrix is found; the candidate is verified unscaled."""
    try:
        import cvxpy as cp
    except ImportError:
        return None
    d = _balance(data)
    X = None
    for _ in range(2):
        found = _sdp_region_scaled(cp, data, families, d)
        if found is None:
            break
        X, Xh = found
        d = d * np.sqrt(np.clip(np.diag(Xh), 1e-300, None))
    return None if X is None else _normalized(X)


def _sdp_region_scaled(cp, data: ResultData, families, d: np.ndarray):
    loops = [(A * d[None, :]) / d[:, None] for A in _closed_loops(data)]   # D^-1 A D
    n = loops[0].shape[0]
    Xh, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [cp.trace(Xh) == n, Xh >> t * np.eye(n)]
    for A in loops:
        W = A @ Xh
        for name, p in families:
            cons.append(_sdp_block(cp, name, p, W, Xh) << -t * np.eye(_sdp_size(name, n)))
    try:
        with warnings.catch_warnings():  # the result is verified below, inaccuracy is harmless
            warnings.simplefilter("ignore")
            cp.Problem(cp.Maximize(t), cons).solve(**_SOLVER)
    except cp.error.SolverError:
        return None
    if Xh.value is None:
        return None
    Xv = (Xh.value + Xh.value.T) / 2
    return Xv * d[:, None] * d[None, :], Xv


def _sdp_size(name: str, n: int) -> int:
    return n if name == "alpha" else 2 * n


def _sdp_block(cp, name: str, p: float, W, X):
    He = W + W.T
    if name == "alpha":
        return He + 2 * p * X
    if name == "radius":
        return cp.bmat([[-p * X, W], [W.T, -p * X]])
    s, c = math.sin(math.radians(p)), math.cos(math.radians(p))
    return cp.bmat([[s * He, c * (W - W.T)], [c * (W.T - W), s * He]])


def _verify(data: ResultData, X: np.ndarray, families, prefix: str = "lyapunov") -> list[Check]:
    Xt = symmetric_part(X)
    return lmi_checks(data, Xt, matmul(Tracked.exact(data.K), Xt), prefix, "lyapunov", families)


_CONCLUSIONS = {
    "lyapunov.region": ("the region S(alpha, r, theta) is certified for the given K on the whole scope "
                        "(quadratic D-stability, common Lyapunov matrix)",
                        "only sampled (vertex/grid eigenvalues) - no common Lyapunov matrix found"),
    "lyapunov.hinf": ("||T||_inf < gamma is certified for the given K on the whole scope (bounded real "
                      "lemma, LMI (12) with a common X)",
                      "only sampled (vertex/grid H-infinity norms) - no bounded-real certificate found"),
}


def _summary(cid: str, title: str, found: str | None, checks: list[Check], extra: dict) -> Check:
    proved, sampled = _CONCLUSIONS[cid]
    if found is None:
        return Check.from_margin(cid, "lyapunov", title, math.nan, 0.0, {**extra, "conclusion": sampled})
    worst = min(checks, key=lambda c: c.margin - c.tolerance)
    return Check.from_margin(cid, "lyapunov", title, worst.margin, worst.tolerance, {
        **extra, "candidate": found, "worst_lmi": worst.id, "conclusion": proved})


def check_region_audit(data: ResultData) -> list[Check]:
    """A verified common Lyapunov matrix for the region LMIs (14)-(16) with ``M = K X``."""
    families = [(f, p) for f, p in region_families(data) if f != "hinf"]
    if not any(f in ("alpha", "theta") for f, _ in families):
        families.insert(0, ("alpha", 0.0))
    candidates = equation_candidates(data)
    tried = []
    for source in ("equations", "sdp"):
        if source == "sdp":
            X = _sdp_region(data, families)
            candidates = [] if X is None else [("sdp", X)]
        for name, X in candidates:
            tried.append(name)
            checks = _verify(data, X, families)
            if all(c.passed for c in checks):
                return checks + [_summary("lyapunov.region", "common Lyapunov matrix certifies the "
                                          "region for the given K", name, checks, {"tried": tried})]
    return [_summary("lyapunov.region", "common Lyapunov matrix certifies the region for the given K",
                     None, [], {"tried": tried})]


def check_hinf_audit(data: ResultData) -> list[Check]:
    """Bounded real lemma, LMI (12) with ``M = K X``, for X and mu found by an SDP and verified here."""
    if data.p == 0 or data.ny == 0 or data.objective != "hinf":
        return []
    found = _sdp_hinf(data)
    title = "bounded real lemma certifies ||T||_inf < sqrt(mu) for the given K"
    if found is None:
        return [_summary("lyapunov.hinf", title, None, [], {})]
    X, mu = found
    checks = _verify(data, X, [("hinf", mu)], prefix="lyapunov.brl")
    if not all(c.passed for c in checks):
        return [_summary("lyapunov.hinf", title, None, [], {"mu_tried": mu})]
    return checks + [_summary("lyapunov.hinf", title, "sdp", checks,
                              {"mu": mu, "gamma_certified": math.sqrt(mu)})]


def _balance(data: ResultData) -> np.ndarray:
    """Diagonal state scaling ``d`` (powers of two) balancing the closed loops and H, C: the search
    works on ``X = D X_hat D`` so that states in different units (metres, newtons) do not make the SDP
    ill-conditioned. Only the search is scaled; the verification uses the unscaled X."""
    import scipy.linalg

    aug = [augment(data.feedback, v) for v in data.vertices]
    acc = sum(np.abs(a.A - a.B @ data.K) + np.abs(a.H) @ np.abs(a.H).T
              + np.abs(a.C - a.D @ data.K).T @ np.abs(a.C - a.D @ data.K) for a in aug)
    acc = acc + 1e-12 * max(float(np.max(acc)), 1.0)
    _, (d, _) = scipy.linalg.matrix_balance(acc, permute=False, separate=True)
    return np.clip(d, 2.0 ** -40, 2.0 ** 40)


def _brl_problem(cp, data: ResultData, mu, d: np.ndarray):
    """Bounded real lemma (12) with M = K X, X = D X_hat D: returns (X, t, constraints) with every
    block <= -t I (t measured in the scaled coordinates)."""
    aug = [augment(data.feedback, v) for v in data.vertices]
    n = aug[0].A.shape[0]
    Xh, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    D = np.diag(d)
    X = D @ Xh @ D
    cons = [Xh >> t * np.eye(n), t >= 0]
    Di = np.diag(1.0 / d)
    for a in aug:
        W = Di @ (a.A - a.B @ data.K) @ D @ Xh
        Z = (a.C - a.D @ data.K) @ D @ Xh
        blk = cp.bmat([[W + W.T, Di @ a.H, Z.T], [(Di @ a.H).T, -mu * np.eye(data.p), a.G.T],
                       [Z, a.G, -np.eye(data.ny)]])
        cons.append(blk << -t * np.eye(n + data.p + data.ny))
    return X, Xh, t, cons


def _sdp_hinf(data: ResultData) -> tuple[np.ndarray, float] | None:
    """Search with Clarabel, then SCS (a candidate from either is verified the same way)."""
    try:
        import cvxpy as cp
    except ImportError:
        return None
    for solver in ("CLARABEL", "SCS"):
        for backoff in (1.02, 1.2, 2.0):
            try:
                with warnings.catch_warnings():  # the result is verified afterwards
                    warnings.simplefilter("ignore")
                    found = _sdp_hinf_with(cp, data, {"solver": solver}, backoff)
            except cp.error.SolverError:
                break
            if found is None:
                break
            if all(c.passed for c in _verify(data, found[0], [("hinf", found[1])], prefix="probe")):
                return found
    return None


def _sdp_hinf_with(cp, data: ResultData, opts: dict, backoff: float = 1.02
                   ) -> tuple[np.ndarray, float] | None:
    """Minimize mu (twice: balanced, then rescaled so that X_hat has a unit diagonal), then back off
    to ``backoff * mu`` and maximize the margin t (a well-centred X). The certified bound is
    ``sqrt(backoff * mu)``; a larger backoff is tried when an inaccurate solver's X does not verify."""
    d = _balance(data)
    for _ in range(2):
        mu = cp.Variable()
        X, Xh, t, cons = _brl_problem(cp, data, mu, d)
        cp.Problem(cp.Minimize(mu), cons + [t >= 1e-9]).solve(**opts)
        if mu.value is None or Xh.value is None:
            return None
        d = d * np.sqrt(np.clip(np.diag(Xh.value), 1e-300, None))
    mu_v = backoff * float(mu.value) + 1e-12
    X, Xh, t, cons = _brl_problem(cp, data, mu_v, d)
    cp.Problem(cp.Maximize(t), cons + [t <= 1.0]).solve(**opts)
    if Xh.value is None:
        return None
    Xv = np.diag(d) @ Xh.value @ np.diag(d)
    return (Xv + Xv.T) / 2, mu_v


def check_lyapunov(data: ResultData) -> list[Check]:
    """Family ``lyapunov`` (audit mode): region and H-infinity certificates for the given K."""
    return check_region_audit(data) + check_hinf_audit(data)
