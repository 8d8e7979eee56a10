"""Behaviour comparisons of the design and realized loops: transfer functions and trajectories.

Equation numbers refer to the paper in ``../shared/paper/``. The shared error-bound primitives of
:mod:`proofs_check.equivalence` live here too; the thresholds and their formulas are documented in
that module's docstring ("Thresholds").
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.linalg import expm, matrix_balance

from ._check import Check, Status
from ._data import ResultData

EPS = float(np.finfo(float).eps)
UNIT_ROUNDOFF = EPS / 2
SAFETY = 32.0
#: No equivalence check passes with a relative threshold above this.
MAX_RELATIVE_THRESHOLD = 1e-3


def _rel(a: np.ndarray, b: np.ndarray, scale: float) -> float:
    gap = float(np.linalg.norm(a - b)) if a.size else 0.0
    return gap / scale if scale > 0 else gap


def _gap_check(cid: str, title: str, rel: float, threshold: float, evidence: dict) -> Check:
    """Fail above the threshold; pass below it only if the threshold itself is meaningful
    (``<= MAX_RELATIVE_THRESHOLD``), else inconclusive."""
    evidence = {**evidence, "relative_difference": rel, "threshold": threshold,
                "max_threshold": MAX_RELATIVE_THRESHOLD}
    if not math.isfinite(rel) or rel > threshold:
        margin = threshold - rel if math.isfinite(rel) else -math.inf
        return Check(id=cid, family="equivalence", title=title, status=Status.FAIL, margin=margin,
                     tolerance=0.0, evidence=evidence)
    if threshold > MAX_RELATIVE_THRESHOLD:
        evidence["reason"] = (f"the error bound {threshold:.3g} exceeds {MAX_RELATIVE_THRESHOLD:g}: "
                              "too ill-conditioned for this comparison to decide")
        return Check(id=cid, family="equivalence", title=title, status=Status.INCONCLUSIVE,
                     margin=threshold - rel, tolerance=threshold, evidence=evidence)
    return Check(id=cid, family="equivalence", title=title, status=Status.PASS, margin=threshold - rel,
                 tolerance=0.0, evidence=evidence)


def _norm(a: np.ndarray) -> float:
    return float(np.linalg.norm(a, 2)) if a.size else 0.0


def _frequencies(A: np.ndarray, count: int = 20) -> np.ndarray:
    mags = np.abs(np.linalg.eigvals(A))
    mags = mags[mags > 1e-9]
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(np.log10(lo) - 1.5, np.log10(hi) + 1.5, count) * (1 + 1e-3 * np.pi)


def balanced_system(sys: tuple) -> tuple[tuple, np.ndarray]:
    """``(D^-1 A D, D^-1 H, C D, G)`` with ``D = diag(s)`` powers of two from LAPACK balancing of
    ``A``: an exact state similarity (transfer function and trajectories up to ``D`` unchanged), so
    the comparisons below do not depend on the units of the states."""
    A, H, C, G = sys
    if A.size == 0:
        return sys, np.ones(0)
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    s = np.exp2(np.round(np.log2(scale)))
    return (A * s[None, :] / s[:, None], H / s[:, None], C * s[None, :], G), s


def _response(sys: tuple, s: complex) -> tuple[np.ndarray, float, float, float]:
    """``G(s)``, ``cond(sI - A)``, and the first-order relative error bound of the evaluation as
    ``(own, per_data)``: ``own = (gamma_3n g ||R|| + N u ||C|| ||x|| / ||R^-1 H||...)`` -- see below.

    With ``R = sI - A = P L U`` (partial pivoting), the solve is exact for ``R + dR``,
    ``|dR| <= gamma_3n P |L||U|``, so to first order ``|dG| <= gamma_3n |C R^-1| P |L||U| |R^-1 H|``
    (componentwise; the factors are computed, not assumed). A relative perturbation ``d`` of ``A``
    gives ``||dG|| <= d ||A|| ||C R^-1|| ||R^-1 H||``. Both are returned relative to ``||G(s)||``."""
    A, H, C, G = sys
    k = A.shape[0]
    R = s * np.eye(k) - A
    P, L, U = scipy.linalg.lu(R, check_finite=False)       # R = P L U, the getrf factors
    X = np.linalg.solve(R, H)              # LAPACK gesv: the same getrf factors
    Y = np.linalg.solve(R.T, C.T).T                    # C R^-1 (for the bound only)
    resp = C @ X + G
    g = max(_norm(resp), 1e-300)
    gamma = 3 * k * UNIT_ROUNDOFF / (1 - 3 * k * UNIT_ROUNDOFF)
    # componentwise first-order bound |dG| <= gamma |C R^-1| P |L||U| |R^-1 H| (Skeel)
    own = gamma * _norm(np.abs(Y) @ (P @ (np.abs(L) @ np.abs(U))) @ np.abs(X)) / g + \
        (k + 1) * UNIT_ROUNDOFF * _norm(np.abs(C) @ np.abs(X) + np.abs(G)) / g
    sensitivity = _norm(Y) * _norm(X) / g
    sv = np.linalg.svd(R, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return resp, cond, own, _norm(A) * sensitivity


def _channels(data: ResultData, sys: tuple) -> list[tuple]:
    """w -> y, and a force on the velocity equations -> plant state (always available)."""
    A, H, C, G = sys
    size = A.shape[0]
    inject = np.zeros((size, data.q))
    inject[data.q:data.n] = np.eye(data.q)
    read = np.eye(data.n, size)
    out = [(A, inject, read, np.zeros((data.n, data.q)))]
    if data.p and data.ny:
        out.append(sys)
    return out


def _tf_check(data: ResultData, i: int, d: tuple, r: tuple, T: np.ndarray, sim_residual: float) -> Check:
    """Per frequency ``tau_tf`` (module docstring) on balanced realizations."""
    (_, sd), (_, sr) = balanced_system(d), balanced_system(r)
    kappa_t = float(np.linalg.cond(T * sd[None, :] / sr[:, None]))
    points = []   # (relative difference, threshold, condition) per channel and frequency
    for cd, cr in zip(_channels(data, d), _channels(data, r), strict=True):
        cd, cr = balanced_system(cd)[0], balanced_system(cr)[0]
        for w in _frequencies(d[0]):
            Gd, cond_d, own_d, data_d = _response(cd, 1j * w)
            Gr, cond_r, own_r, data_r = _response(cr, 1j * w)
            rel = _rel(Gr, Gd, float(np.linalg.norm(Gd)) + 1e-300)
            thr = 2 * (own_d + own_r + kappa_t * sim_residual * max(data_d, data_r))
            points.append((rel, thr, max(cond_d, cond_r)))
    violations = [p for p in points if not p[0] <= p[1]]
    if violations:
        worst, threshold, cond_worst = max(violations, key=lambda p: p[0] / max(p[1], 1e-300))
    else:
        worst, threshold = max(p[0] for p in points), max(p[1] for p in points)
        cond_worst = max(p[2] for p in points)
    return _gap_check(f"equivalence.tf.v{i}", f"vertex {i}: transfer functions agree at 20 frequencies",
                      worst, threshold, {"condition_of_sI_minus_A": cond_worst, "kappa_T": kappa_t})


def _disturbance(steps: int, p: int) -> np.ndarray:
    return np.array([np.sin(0.37 * j + np.arange(p)) * 0.1 for j in range(steps)]).reshape(steps, p)


def _simulate(sys: tuple, x0: np.ndarray, dt: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization (expm) with a piecewise-constant disturbance; returns the
    trajectory and ``[Phi, Gamma]``."""
    A, H = sys[0], sys[1]
    k, p = A.shape[0], H.shape[1]
    Phi = expm(np.block([[A, H], [np.zeros((p, k + p))]]) * dt)
    x, out = x0.copy(), [x0.copy()]
    for w in _disturbance(steps, p):
        x = Phi[:k, :k] @ x + Phi[:k, k:] @ w
        out.append(x)
    return np.array(out), Phi[:k]


def _time_step(A: np.ndarray) -> float:
    rho = float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))
    return 0.05 / max(rho, 1e-3)


def _power_norms(Phi: np.ndarray, count: int) -> np.ndarray:
    """``||Phi^k||`` for ``k = 0 .. count - 1`` (2-norm; the transient growth of the loop)."""
    P, out = np.eye(Phi.shape[0]), np.empty(count)
    for k in range(count):
        out[k] = _norm(P)
        P = Phi @ P
    return out


def _propagated(powers: np.ndarray, errors: np.ndarray) -> float:
    """``max_k sum_{j < k} ||Phi^(k-1-j)|| errors_j``: a bound of the accumulated error."""
    acc = np.convolve(powers, errors)[:len(errors)]
    return float(np.max(acc, initial=0.0))


def _trajectory_check(data: ResultData, T: np.ndarray, d: tuple, r: tuple, sim_threshold: float) -> Check:
    """Both loops simulated on their balanced realizations; threshold ``tau_traj`` (module docstring)."""
    (db, sd), (rb, sr) = balanced_system(d), balanced_system(r)
    Tb = T * sd[None, :] / sr[:, None]
    rng = np.random.default_rng(7)
    x0 = rng.standard_normal(db[0].shape[0])
    dt, steps = _time_step(db[0]), 400
    xd, _ = _simulate(db, x0, dt, steps)
    xr, step = _simulate(rb, Tb @ x0, dt, steps)
    yd = xd @ Tb.T
    n, size = data.n, rb[0].shape[0]
    scale = float(np.max(np.abs(yd)))
    rel = float(np.max(np.abs(xr - yd))) / scale if scale > 0 else 0.0
    plant_rel = float(np.max(np.abs(xr[:, :n] - yd[:, :n]))) / max(float(np.max(np.abs(yd[:, :n]))), 1e-300)
    Phi = step[:, :size]
    kappa_t = float(np.linalg.cond(Tb))
    # measured residuals, never more than the similarity claim allows (the check assumes the claim)
    delta = min(_norm(Tb @ db[0] - rb[0] @ Tb), sim_threshold * _norm(Tb) * (_norm(db[0]) + _norm(rb[0])))
    delta *= _norm(np.linalg.inv(Tb))
    r_h = min(_norm(Tb @ db[1] - rb[1]), sim_threshold * (_norm(Tb) * _norm(db[1]) + _norm(rb[1])))
    w_norm = np.linalg.norm(_disturbance(steps + 1, db[1].shape[1]), axis=1)
    y_norm = np.linalg.norm(yd, axis=1)
    peak = max(float(np.max(y_norm)), 1e-300)
    powers = _power_norms(Phi, steps + 1)
    # per step, both simulations: the product and the exponential (backward error ~ u ||A dt||)
    rounding = SAFETY * UNIT_ROUNDOFF * (size + _norm(rb[0]) * dt) * kappa_t
    systematic = _propagated(powers, dt * (delta * y_norm + r_h * w_norm)) / peak
    bound = rounding * float(np.max(powers)) * np.sqrt(steps) + systematic
    return _gap_check("equivalence.trajectory.v1", "vertex 1: simulated trajectories (same initial "
                      "state, same disturbance) agree", max(rel, plant_rel), bound,
                      {"dt": dt, "steps": steps, "plant_state_difference": plant_rel, "kappa_T": kappa_t})
