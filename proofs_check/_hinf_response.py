"""Part of :mod:`proofs_check.hinf`: the frequency response and the grid lower bound (a second method).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._hinf_bracket import HinfNorm
from ._hinf_modal import EPS, _as_system, _balance, stability

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_CHUNK_ENTRIES = 1 << 20


def _hessenberg_solve(Hs: np.ndarray, omegas: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Solve :math:`(j\\omega I - H_s) X = R` for every ``omega`` (``Hs`` upper Hessenberg).

    Gaussian elimination with partial pivoting between the two candidate rows of each column,
    vectorized over the frequencies: :math:`O(k n^2)` work for ``k`` frequencies.
    """
    n = Hs.shape[0]
    k = omegas.size
    chunk = max(1, _CHUNK_ENTRIES // max(n * n, 1))
    if k > chunk:       # bounded memory: the frequencies in chunks of about 16 MB of matrices
        return np.concatenate([_hessenberg_solve(Hs, omegas[i:i + chunk], R)
                               for i in range(0, k, chunk)])
    M = np.broadcast_to(-Hs.astype(complex), (k, n, n)).copy()
    M[:, np.arange(n), np.arange(n)] += 1j * omegas[:, None]
    X = np.broadcast_to(R.astype(complex), (k,) + R.shape).copy()
    for j in range(n - 1):
        swap = np.abs(M[:, j + 1, j]) > np.abs(M[:, j, j])
        if swap.any():      # rows j and j + 1 (zero left of column j in both)
            idx = np.flatnonzero(swap)
            M[idx, j:j + 2, j:] = M[idx, j + 1::-1, j:][:, :2] if j == 0 else M[idx, j + 1:j - 1:-1, j:]
            X[idx, j:j + 2] = X[idx, j + 1::-1][:, :2] if j == 0 else X[idx, j + 1:j - 1:-1]
        f = M[:, j + 1, j] / M[:, j, j]
        M[:, j + 1, j:] -= f[:, None] * M[:, j, j:]
        X[:, j + 1, :] -= f[:, None] * X[:, j, :]
    for j in range(n - 1, -1, -1):  # back substitution on the upper triangle
        X[:, j, :] -= (M[:, j:j + 1, j + 1:] @ X[:, j + 1:, :])[:, 0, :]
        X[:, j, :] /= M[:, j, j][:, None]
    return X


_FEW = 24    # up to this many frequencies: one batched LU solve (O(k n^3) in LAPACK) beats the
             # Hessenberg elimination (O(k n^2), but n Python steps)


class _Response:
    """:math:`G(j\\omega)` of one system for many calls: balanced and reduced to Hessenberg form
    once (an orthogonal similarity), then solved per batch of frequencies."""

    def __init__(self, A, B, C, D):
        A, B, C, D = _as_system(A, B, C, D)
        self.D = D
        self.n = A.shape[0]
        if self.n:
            A, B, C = _balance(A, B, C)
            self.Hs, Q = scipy.linalg.hessenberg(A, calc_q=True)
            self.QtB, self.CQ = Q.T @ B, C @ Q
        self.sigma_d = float(np.linalg.norm(D, 2)) if D.size else 0.0

    def response(self, omegas: np.ndarray) -> np.ndarray:
        if self.n == 0:
            return np.broadcast_to(self.D.astype(complex), (omegas.size,) + self.D.shape).copy()
        if omegas.size <= _FEW:
            M = -np.broadcast_to(self.Hs.astype(complex), (omegas.size, self.n, self.n))
            M = M + 1j * omegas[:, None, None] * np.eye(self.n)
            X = np.linalg.solve(M, np.broadcast_to(self.QtB.astype(complex),
                                                   (omegas.size,) + self.QtB.shape))
        else:
            X = _hessenberg_solve(self.Hs, omegas, self.QtB)
        return self.D[None] + self.CQ @ X

    def sigma(self, omegas) -> np.ndarray:
        omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
        out = np.empty(omegas.size)
        finite = np.isfinite(omegas)
        out[~finite] = self.sigma_d
        if finite.any():
            G = self.response(omegas[finite])
            if min(G.shape[1:]) == 1:
                out[finite] = np.sqrt((G.real ** 2 + G.imag ** 2).sum(axis=(1, 2)))
            else:
                out[finite] = np.linalg.svd(G, compute_uv=False)[:, 0]
        return out


def frequency_response(A, B, C, D, omegas) -> np.ndarray:
    """:math:`G(j\\omega) = D + C (j\\omega I - A)^{-1} B` for an array of frequencies, shape (k, ny, p)."""
    return _Response(A, B, C, D).response(np.atleast_1d(np.asarray(omegas, dtype=float)))


def sigma_max(A, B, C, D, omegas) -> np.ndarray:
    """Largest singular value of :math:`G(j\\omega)` for each frequency (``omega = inf`` gives D)."""
    return _Response(A, B, C, D).sigma(omegas)


def _golden_refine(resp: _Response, lo, hi, iterations=60):
    """Maximize :math:`\\sigma_{\\max}` on every bracket ``[lo_i, hi_i]`` at once (golden section)."""
    a, b = lo.copy(), hi.copy()
    c = b - _GOLDEN * (b - a)
    d = a + _GOLDEN * (b - a)
    both = resp.sigma(np.concatenate([c, d]))
    fc, fd = both[:c.size], both[c.size:]
    for _ in range(iterations):
        left = fc > fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_new = b - _GOLDEN * (b - a)
        d_new = a + _GOLDEN * (b - a)
        c, d = np.where(left, c_new, d), np.where(left, c, d_new)
        fresh = np.where(left, c, d)
        f = resp.sigma(fresh)
        fc, fd = np.where(left, f, fd), np.where(left, fc, f)
    pts = np.concatenate([c, d])
    return pts, np.concatenate([fc, fd])


def hinf_norm_grid(A, B, C, D, n_points: int = 400) -> HinfNorm:
    """LOWER bound of the H-infinity norm from a frequency grid (an independent second method).

    A log grid spanning two decades beyond the modal frequencies (plus the modal frequencies
    themselves, 0 and infinity) is refined by golden-section search around its five largest local
    maxima. Every value is :math:`\\sigma_{\\max}` at an actual frequency, so the result does not
    exceed the true norm beyond the evaluation error; ``rtol`` is reported as NaN (no accuracy claim).
    """
    A, B, C, D = _as_system(A, B, C, D)
    verdict = stability(A)
    if verdict == "unstable":
        return HinfNorm(math.inf, math.nan, False, math.nan, 0, "unstable", verdict)
    if B.shape[1] == 0 or C.shape[0] == 0:
        return HinfNorm(0.0, 0.0, True, math.nan, 0, "empty", verdict)
    resp = _Response(A, B, C, D)
    modal = _modal_frequencies(A)
    lo = modal.min() / 100 if modal.size else 1e-3
    hi = modal.max() * 100 if modal.size else 1e3
    w = np.unique(np.concatenate([[0.0], np.logspace(np.log10(lo), np.log10(hi), n_points), modal]))
    s = resp.sigma(w)
    interior = np.flatnonzero((s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])) + 1
    top = interior[np.argsort(s[interior])[::-1][:5]]
    pts, vals = w, s
    if top.size:
        rp, rv = _golden_refine(resp, w[top - 1], w[top + 1])
        pts, vals = np.concatenate([w, rp]), np.concatenate([s, rv])
    pts, vals = np.append(pts, math.inf), np.append(vals, resp.sigma_d)
    j = int(np.argmax(vals))
    return HinfNorm(float(vals[j]), float(pts[j]), verdict == "stable", math.nan, int(pts.size),
                    "grid", verdict)


def _modal_frequencies(A: np.ndarray) -> np.ndarray:
    lam = np.linalg.eigvals(A) if A.shape[0] else np.zeros(0)
    w = np.concatenate([np.abs(lam.imag), np.abs(lam)])
    return np.unique(w[w > 0])


def evaluation_tolerance(A, frequency: float) -> float:
    """Stated relative error bound of one evaluation of :math:`\\sigma_{\\max}(G(j\\omega))`.

    First-order: the backward-stable solve of :math:`(j\\omega I - A) X = B` has relative error
    at most :math:`c\\,n\\,\\epsilon\\,\\kappa(j\\omega I - A)`; we use :math:`c = 10` on the balanced
    matrix (an exact similarity, which the evaluation also uses).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if n == 0 or not math.isfinite(frequency):
        return 10 * EPS
    As = _balance(A, np.zeros((n, 0)), np.zeros((0, n)))[0]
    kappa = np.linalg.cond(1j * frequency * np.eye(n) - As)
    return float(min(10 * n * EPS * kappa, 1.0))
