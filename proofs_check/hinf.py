"""The checker's own H-infinity norm of the design closed loops (Theorem 1, LMI (12)).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
Theorem 1 claims that the closed loop of Eq. (6) satisfies :math:`\\|T_{wz}\\|_\\infty < \\gamma =
\\sqrt{\\mu}` at every vertex.  This module computes that norm independently of the LMI:

* :func:`hinf_norm` -- Hamiltonian level-set method (Boyd--Balakrishnan 1990, Bruinsma--Steinbuch
  1990): at a level :math:`\\gamma`, :math:`\\gamma` is a singular value of :math:`G(j\\omega)` iff
  :math:`j\\omega` is an eigenvalue of the Hamiltonian :math:`\\mathcal{H}(\\gamma)`.
* :func:`hinf_norm_grid` -- frequency grid plus golden-section refinement; a guaranteed lower bound.
* :func:`check_hinf` -- one :class:`~proofs_check._check.Check` per vertex.

Transfer functions :math:`G(s) = D + C (sI - A)^{-1} B` are evaluated for many frequencies at once
after a Hessenberg reduction of ``A`` (:func:`frequency_response`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._check import Check

EPS = float(np.finfo(float).eps)
_IMAG_AXIS_RTOL = 1e-6   # loose on purpose: a false candidate only costs one more evaluation
_MAX_ITERATIONS = 60
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_GRID_SLACK = 100.0      # hinf-grid compares against the level (1 + 100 rtol) * value


@dataclass(frozen=True)
class HinfNorm:
    """H-infinity norm of a stable LTI system.

    ``value`` is always :math:`\\sigma_{\\max}(G(j\\omega))` at an actual frequency (or
    :math:`\\sigma_{\\max}(D)` for the peak at infinity), hence a LOWER bound of the true norm.
    For :func:`hinf_norm` the true norm lies in ``[value, (1 + rtol) value]``.
    """

    value: float
    frequency: float
    stable: bool
    rtol: float
    iterations: int
    method: str


def _as_system(A, B, C, D):
    A, B, C, D = (np.atleast_2d(np.asarray(X, dtype=float)) for X in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    p = B.shape[1] if B.ndim == 2 else 0
    ny = C.shape[0]
    return (A.reshape(n, n), B.reshape(n, p) if n else np.zeros((0, p)),
            C.reshape(ny, n) if n else np.zeros((ny, 0)), D.reshape(ny, p))


def is_hurwitz(A: np.ndarray) -> bool:
    """``True`` if every eigenvalue has :math:`\\mathrm{Re}\\,\\lambda < -10 n\\,\\epsilon \\|A\\|`.

    Eigenvalues closer to the axis than the floating-point error of their computation are treated as
    not stable (the norm is then reported infinite, a failing check, never a false pass).
    """
    if A.shape[0] == 0:
        return True
    margin = 10 * A.shape[0] * EPS * max(np.linalg.norm(A, 2), 1e-300)
    return bool(np.max(np.linalg.eigvals(A).real) < -margin)


def _hessenberg_solve(Hs: np.ndarray, omegas: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Solve :math:`(j\\omega I - H_s) X = R` for every ``omega`` (``Hs`` upper Hessenberg).

    Gaussian elimination with partial pivoting between the two candidate rows of each column,
    vectorized over the frequencies: :math:`O(k n^2)` work for ``k`` frequencies.
    """
    n = Hs.shape[0]
    k = omegas.size
    M = np.broadcast_to(-Hs.astype(complex), (k, n, n)).copy()
    M[:, np.arange(n), np.arange(n)] += 1j * omegas[:, None]
    X = np.broadcast_to(R.astype(complex), (k,) + R.shape).copy()
    for j in range(n - 1):
        swap = np.abs(M[:, j + 1, j]) > np.abs(M[:, j, j])
        if swap.any():
            idx = np.flatnonzero(swap)
            M[idx, j:j + 2] = M[idx][:, [j + 1, j]]
            X[idx, j:j + 2] = X[idx][:, [j + 1, j]]
        f = M[:, j + 1, j] / M[:, j, j]
        M[:, j + 1, j:] -= f[:, None] * M[:, j, j:]
        X[:, j + 1, :] -= f[:, None] * X[:, j, :]
    for j in range(n - 1, -1, -1):  # back substitution on the upper triangle
        X[:, j, :] -= np.einsum("ki,kip->kp", M[:, j, j + 1:], X[:, j + 1:, :])
        X[:, j, :] /= M[:, j, j][:, None]
    return X


def frequency_response(A, B, C, D, omegas) -> np.ndarray:
    """:math:`G(j\\omega) = D + C (j\\omega I - A)^{-1} B` for an array of frequencies, shape (k, ny, p)."""
    A, B, C, D = _as_system(A, B, C, D)
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    if A.shape[0] == 0:
        return np.broadcast_to(D.astype(complex), (omegas.size,) + D.shape).copy()
    Hs, Q = scipy.linalg.hessenberg(A, calc_q=True)
    X = _hessenberg_solve(Hs, omegas, Q.T @ B)
    return D[None] + np.einsum("ij,kjp->kip", C @ Q, X)


def sigma_max(A, B, C, D, omegas) -> np.ndarray:
    """Largest singular value of :math:`G(j\\omega)` for each frequency (``omega = inf`` gives D)."""
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    out = np.empty(omegas.size)
    finite = np.isfinite(omegas)
    D2 = np.atleast_2d(np.asarray(D, dtype=float))
    out[~finite] = np.linalg.norm(D2, 2) if D2.size else 0.0
    if finite.any():
        G = frequency_response(A, B, C, D, omegas[finite])
        out[finite] = np.linalg.svd(G, compute_uv=False).max(axis=1)
    return out


def _modal_frequencies(A: np.ndarray) -> np.ndarray:
    lam = np.linalg.eigvals(A) if A.shape[0] else np.zeros(0)
    w = np.concatenate([np.abs(lam.imag), np.abs(lam)])
    return np.unique(w[w > 0])


def _hamiltonian(A, B, C, D, gamma):
    """:math:`\\mathcal{H}(\\gamma)` whose imaginary eigenvalues :math:`j\\omega` are the frequencies
    where :math:`\\gamma` is a singular value of :math:`G(j\\omega)` (requires
    :math:`\\gamma > \\sigma_{\\max}(D)`); zeros of :math:`\\gamma^2 I - G^\\sim G`."""
    R = gamma**2 * np.eye(B.shape[1]) - D.T @ D
    RB = np.linalg.solve(R, B.T)          # R^{-1} B^T
    RDC = np.linalg.solve(R, D.T @ C)      # R^{-1} D^T C
    top = np.hstack([A + B @ RDC, B @ RB])
    bottom = np.hstack([-C.T @ (C + D @ RDC), -(A + B @ RDC).T])
    return np.vstack([top, bottom])


def _crossing_frequencies(Hm: np.ndarray) -> np.ndarray:
    """Candidate :math:`\\omega \\ge 0` with :math:`j\\omega` (nearly) an eigenvalue of ``Hm``."""
    lam = np.linalg.eigvals(Hm)
    scale = max(np.linalg.norm(Hm, 1), 1e-300)
    near = np.abs(lam.real) <= _IMAG_AXIS_RTOL * scale
    return np.unique(np.abs(lam[near].imag))


def hinf_norm(A, B, C, D, rtol: float = 1e-9) -> HinfNorm:
    """H-infinity norm by the Boyd--Balakrishnan / Bruinsma--Steinbuch two-step iteration.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices of :math:`G(s) = D + C (sI - A)^{-1} B`.
    rtol : float
        Relative accuracy: the true norm lies in ``[value, (1 + rtol) value]``.

    Returns
    -------
    HinfNorm
        ``value`` is a lower bound (an attained :math:`\\sigma_{\\max}`) within ``rtol`` of the norm;
        ``value = inf, stable = False`` if ``A`` is not Hurwitz.

    Notes
    -----
    At each level :math:`\\gamma = (1 + r)\\,\\gamma_{lb}` the eigenvalues of the Hamiltonian
    that are within a loose relative distance of the imaginary axis give candidate crossing
    frequencies (0 is always added). Every interval where :math:`\\sigma_{\\max} > \\gamma`
    has its ends among the true crossings, so it contains the midpoint of two consecutive
    candidates; spurious candidates only add midpoints. If no midpoint exceeds
    :math:`\\gamma`, then :math:`\\|G\\|_\\infty \\le \\gamma` and the iteration stops.
    """
    A, B, C, D = _as_system(A, B, C, D)
    if not is_hurwitz(A):
        return HinfNorm(math.inf, math.nan, False, rtol, 0, "unstable")
    if B.shape[1] == 0 or C.shape[0] == 0:
        return HinfNorm(0.0, 0.0, True, rtol, 0, "empty")
    w0 = np.concatenate([[0.0, math.inf], _modal_frequencies(A)])
    s0 = sigma_max(A, B, C, D, w0)
    best = int(np.argmax(s0))
    lb, w_peak = float(s0[best]), float(w0[best])
    if lb == 0.0 or A.shape[0] == 0:
        return HinfNorm(lb, w_peak, True, rtol, 0, "trivial")
    for it in range(1, _MAX_ITERATIONS + 1):
        gamma = (1.0 + rtol) * lb
        s, w = level_test(A, B, C, D, gamma)
        if s <= gamma:
            return HinfNorm(lb, w_peak, True, rtol, it, "hamiltonian")
        lb, w_peak = s, w
    return HinfNorm(lb, w_peak, True, rtol, _MAX_ITERATIONS, "hamiltonian-capped")


def level_test(A, B, C, D, gamma: float) -> tuple[float, float]:
    r"""One level-set step: largest :math:`\sigma_{\max}` at the candidate crossings of level
    ``gamma`` and the midpoints between consecutive ones, and its frequency.

    For a stable system with :math:`\gamma > \sigma_{\max}(D)`: if the returned value is
    ``<= gamma`` then :math:`\|G\|_\infty \le \gamma` (see :func:`hinf_norm`).
    """
    A, B, C, D = _as_system(A, B, C, D)
    cand = np.unique(np.concatenate([[0.0], _crossing_frequencies(_hamiltonian(A, B, C, D,
                                                                               gamma))]))
    pts = np.concatenate([0.5 * (cand[:-1] + cand[1:]), cand])
    s = sigma_max(A, B, C, D, pts)
    if cand.size > 1:
        # The crossings come from eigenvalues of the Hamiltonian, whose imaginary parts can be off
        # when ||H|| is large (a stiff closed loop): the midpoint may then miss a sharp peak that lies
        # between them. A golden-section search on every bracket finds it; its values are sigma_max
        # at actual frequencies, so they can only raise the lower bound.
        ref_pts, ref_s = _golden_refine(A, B, C, D, cand[:-1], cand[1:], iterations=40)
        pts, s = np.concatenate([pts, ref_pts]), np.concatenate([s, ref_s])
    j = int(np.argmax(s))
    return float(s[j]), float(pts[j])


def _golden_refine(A, B, C, D, lo, hi, iterations=60):
    """Maximize :math:`\\sigma_{\\max}` on every bracket ``[lo_i, hi_i]`` at once (golden section)."""
    a, b = lo.copy(), hi.copy()
    c = b - _GOLDEN * (b - a)
    d = a + _GOLDEN * (b - a)
    fc, fd = sigma_max(A, B, C, D, c), sigma_max(A, B, C, D, d)
    for _ in range(iterations):
        left = fc > fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_new = b - _GOLDEN * (b - a)
        d_new = a + _GOLDEN * (b - a)
        c, d = np.where(left, c_new, d), np.where(left, c, d_new)
        fresh = np.where(left, c, d)
        f = sigma_max(A, B, C, D, fresh)
        fc, fd = np.where(left, f, fd), np.where(left, fc, f)
    pts = np.concatenate([c, d])
    return pts, np.concatenate([fc, fd])


def hinf_norm_grid(A, B, C, D, n_points: int = 400) -> HinfNorm:
    """Guaranteed LOWER bound of the H-infinity norm from a frequency grid.

    A log grid spanning two decades beyond the modal frequencies (plus the modal frequencies
    themselves, 0 and infinity) is refined by golden-section search around its five largest local
    maxima. Every value is :math:`\\sigma_{\\max}` at an actual frequency, so the result never
    exceeds the true norm; ``rtol`` is reported as NaN (no accuracy claim).
    """
    A, B, C, D = _as_system(A, B, C, D)
    if not is_hurwitz(A):
        return HinfNorm(math.inf, math.nan, False, math.nan, 0, "unstable")
    if B.shape[1] == 0 or C.shape[0] == 0:
        return HinfNorm(0.0, 0.0, True, math.nan, 0, "empty")
    modal = _modal_frequencies(A)
    lo = modal.min() / 100 if modal.size else 1e-3
    hi = modal.max() * 100 if modal.size else 1e3
    w = np.unique(np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), n_points), modal]))
    s = sigma_max(A, B, C, D, w)
    interior = np.flatnonzero((s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])) + 1
    top = interior[np.argsort(s[interior])[::-1][:5]]
    pts, vals = w, s
    if top.size:
        rp, rv = _golden_refine(A, B, C, D, w[top - 1], w[top + 1])
        pts, vals = np.concatenate([w, rp]), np.concatenate([s, rv])
    pts, vals = np.append(pts, math.inf), np.append(vals, sigma_max(A, B, C, D, [math.inf]))
    j = int(np.argmax(vals))
    return HinfNorm(float(vals[j]), float(pts[j]), True, math.nan, int(pts.size), "grid")


def evaluation_tolerance(A, frequency: float) -> float:
    """Stated relative error bound of one evaluation of :math:`\\sigma_{\\max}(G(j\\omega))`.

    First-order: the backward-stable solve of :math:`(j\\omega I - A) X = B` has relative error
    at most :math:`c\\,n\\,\\epsilon\\,\\kappa(j\\omega I - A)`; we use :math:`c = 10`.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if n == 0 or not math.isfinite(frequency):
        return 10 * EPS
    kappa = np.linalg.cond(1j * frequency * np.eye(n) - A)
    return float(min(10 * n * EPS * kappa, 1.0))


def _vertex_checks(i, system, gamma, rtol, prefix):
    A = system[0]
    exact = hinf_norm(*system, rtol=rtol)
    grid = hinf_norm_grid(*system)
    if not exact.stable:
        ev = {"norm": "inf", "gamma": gamma, "method": exact.method, "stable": False}
        return (Check.from_margin(f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}: closed loop not "
                                  "Hurwitz, H-infinity norm infinite (Theorem 1)", -math.inf,
                                  rtol, ev),
                Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}: both "
                                  "methods report an unstable closed loop", math.inf, 1e-9, ev))
    tol_eval = evaluation_tolerance(A, exact.frequency)
    tol = rtol * exact.value / gamma + tol_eval
    ev = {"norm": exact.value, "norm_upper": exact.value * (1 + rtol), "frequency": exact.frequency,
          "gamma": gamma, "method": exact.method, "iterations": exact.iterations, "rtol": rtol}
    hinf = Check.from_margin(
        f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}: ||T_wz||_inf < gamma (Theorem 1, LMI (12))",
        (gamma - exact.value) / gamma, tol, ev)
    # Certify an upper bound with room above the rtol bracket, so agreement is decidable.
    # The room must exceed the evaluation error of sigma_max(G(jw)) (tol_eval), or a grid that found
    # the peak exactly -- the good case -- would be undecidable.
    upper = exact.value * (1 + max(_GRID_SLACK * rtol, 10.0 * tol_eval))
    found = level_test(*system, upper)[0] if upper > 0 else 0.0
    if upper > 0:
        margin = (upper - max(grid.value, found)) / upper
    else:
        margin = math.inf if grid.value == 0 else -math.inf
    gev = {"grid": grid.value, "grid_frequency": grid.frequency, "exact": exact.value,
           "certified_upper": upper, "level_test_max": found, "points": grid.iterations}
    grid_check = Check.from_margin(
        f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}: grid lower bound <= Hamiltonian "
        "upper bound (self-consistency)", margin, max(tol_eval, 1e-12), gev)
    return hinf, grid_check


def check_hinf(closed_loops, gamma: float | None, label_prefix: str = "hinf",
               rtol: float = 1e-9) -> list[Check]:
    """H-infinity checks of the design closed loops, one pair per vertex.

    Parameters
    ----------
    closed_loops : list of tuple
        ``(A_cl, H_cl, C_cl, G_cl)`` per plant vertex (Eq. (6)).
    gamma : float or None
        Claimed bound :math:`\\gamma = \\sqrt{\\mu}` (Theorem 1); ``None`` returns ``[]``.
    label_prefix : str
        Ids are ``{label_prefix}.v{i}`` and ``{label_prefix}-grid.v{i}`` (1-based ``i``).
    rtol : float
        Accuracy of :func:`hinf_norm`.

    Returns
    -------
    list of Check
        Family ``hinf``: margin :math:`(\\gamma - \\|T\\|_\\infty)/\\gamma`, tolerance
        ``rtol * norm / gamma`` plus the evaluation error of :func:`evaluation_tolerance`.
        Family ``hinf-grid``: margin ``(upper - grid) / upper`` with
        ``upper = (1 + 100 rtol) value`` certified by one more :func:`level_test`; it fails if the
        grid (or the level test) finds a larger gain than the Hamiltonian method certified.
    """
    if gamma is None:
        return []
    checks: list[Check] = []
    for i, system in enumerate(closed_loops):
        checks.extend(_vertex_checks(i, tuple(np.asarray(X, float) for X in system), gamma, rtol,
                                     label_prefix))
    return checks
