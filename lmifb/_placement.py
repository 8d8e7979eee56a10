"""A last start for one-vertex designs the SDP solvers cannot resolve: pole placement plus the
eigenvector Lyapunov matrix, a point of the LMIs of Theorems 1-2 built without an SDP.

Equation numbers refer to the paper in ``../shared/paper/``. For a single plant vertex (a nominal design)
and a gain ``K`` that puts every pole of ``A_cl = A - B K`` inside the region ``S(alpha, r, theta)`` of
Eq. (13), the real eigen-decomposition ``A_cl V = V L`` (``L`` block diagonal with ``[[a, b], [-b, a]]``
blocks, each a normal matrix) gives ``X = V V^T`` and ``M = K X``. Every LMI region of Theorem 2,
``[l_kl X + m_kl A_cl X + m_lk X A_cl^T] < 0``, is then congruent (by ``I (x) V``) to the same LMI for ``L``
and ``X = I``, which splits into one small LMI per eigenvalue and holds because each eigenvalue lies in
the region (Chilali and Gahinet, IEEE TAC 41(3), 1996, Theorem 2.2 and its normal-matrix argument). So
(14), (15) and (16) hold for ``(X, M)`` with ``W = A X - B M = A_cl X``. For LMI (12) the pair is scaled,
``(c X, c M)``, and ``mu`` is the smallest value with a margin at the best ``c`` (the Schur complement on
the ``-I`` block; a valid, usually loose, H-inf bound: the SDP's optimum was not reachable).

This is what a pole-placement design is (``scipy.signal.place_poles``, the Kautz--Van Dooren--Tits
robust method), stated as an LMI point so that it goes through the same self-check and proofs_check as
any solver's answer: nothing about it is trusted. It is used only after every SDP start has failed
numerically (a decay rate tens of times the plant's speeds moving weakly controllable modes, where the
Lyapunov matrix needs a condition number of 1e10 and more and interior-point solvers report
'infeasible_inaccurate' on feasible problems, benchmarks/NOTES.md), for one vertex, without input limits.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .model import PlantVertex
from .spec import Region


def region_poles(n: int, region: Region, outer: float | None, speed: float) -> list[np.ndarray]:
    """Candidate pole sets (real, distinct, in the open region and inside ``outer``), most spread first.

    Real poles lie in every sector; they are placed on ``(-hi, -lo)`` with ``lo`` beyond ``alpha`` and
    ``hi`` below the disk radius (or the gain bound), geometrically spaced."""
    alpha = float(region.alpha or 0.0)
    lo = max(alpha, 0.0)
    base = max(alpha, speed, 1e-6)
    caps = [c for c in (region.radius, outer) if c is not None]
    cap = min(caps) if caps else math.inf
    out = []
    for a, b in ((1.2, 3.0), (1.1, 1.8), (1.5, 6.0), (1.05, 1.3)):
        p_lo, p_hi = lo + (a - 1.0) * base + (0.0 if alpha > 0 else 0.2 * base), lo + (b - 1.0) * base + base
        p_hi = min(p_hi, 0.95 * cap)
        if not p_hi > p_lo:
            continue
        out.append(-np.geomspace(p_lo, p_hi, n) if p_lo > 0 else -np.linspace(p_lo, p_hi, n))
    return out


def real_eigenbasis(A: np.ndarray) -> np.ndarray | None:
    """``V`` real with ``A V = V L``, ``L`` real block diagonal (1x1 and ``[[a, b], [-b, a]]``), unit
    columns (a complex pair: two orthogonal columns of one common norm, 1 on average); ``None`` if ``A`` is not (numerically) diagonalizable with a finite basis."""
    lam, W = np.linalg.eig(A)
    cols, used = [], np.zeros(len(lam), dtype=bool)
    for k in np.argsort(-lam.imag):
        if used[k]:
            continue
        used[k] = True
        if abs(lam[k].imag) <= 1e-13 * max(1.0, abs(lam[k])):
            x = np.real(W[:, k])
            cols.append(x / np.linalg.norm(x))
            continue
        j = int(np.argmin(np.where(used, np.inf, np.abs(lam - np.conj(lam[k])))))
        used[j] = True
        # A (x + i y) = (a + i b)(x + i y) gives A [x, y] = [x, y] [[a, b], [-b, a]] for any phase of w;
        # the phase with x'y = 0 is taken, and x, y share one scale (else the block is not normal)
        w = W[:, k] * np.exp(-0.5j * np.angle(W[:, k] @ W[:, k]))
        w = w / np.linalg.norm(w) * math.sqrt(2.0)
        cols += [np.real(w), np.imag(w)]
    V = np.column_stack(cols)
    if not np.all(np.isfinite(V)) or np.linalg.matrix_rank(V) < A.shape[0]:
        return None
    return V


def hinf_mu(v: PlantVertex, X: np.ndarray, M: np.ndarray) -> tuple[float, float] | None:
    """``(c, mu)``: the scale ``c`` of ``(X, M)`` and the smallest ``mu`` (with a 1e-3 relative margin)
    for which LMI (12) holds at ``(c X, c M, mu)``, over a grid of ``c``; ``None`` if none is found."""
    W = v.A @ X - v.B @ M
    He = W + W.T
    N = v.C @ X - v.D @ M                                    # the (3,1) block of (12)
    best = None
    for c in np.geomspace(1e-12, 1e6, 91) / max(float(np.linalg.norm(X, 2)), 1e-300):
        P = c * He + c * c * (N.T @ N)                        # Schur complement on the -I block
        Q = v.H + c * (N.T @ v.G)
        R = v.G.T @ v.G
        try:
            L = np.linalg.cholesky(-P)
        except np.linalg.LinAlgError:
            continue
        Y = np.linalg.solve(L, Q)
        mu = float(np.linalg.eigvalsh(R + Y.T @ Y)[-1])
        mu = mu * (1.0 + 1e-3) + 1e-12
        if best is None or mu < best[1]:
            best = (float(c), mu)
    return best


def placed_points(v: PlantVertex, region: Region, outer: float | None, hinf: bool
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float | None]]:
    """Candidate ``(X, M, K, mu)`` from pole placement at ``v`` (each still to be self-checked)."""
    from scipy.signal import place_poles

    n, m = v.B.shape
    speed = max(1.0, float(np.max(np.abs(np.linalg.eigvals(v.A)))))
    out = []
    for poles in region_poles(n, region, outer, speed):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                K = place_poles(v.A, v.B, poles, method="YT", maxiter=60).gain_matrix
        except (ValueError, np.linalg.LinAlgError):
            continue
        if not np.all(np.isfinite(K)):
            continue
        V = real_eigenbasis(v.A - v.B @ K)
        if V is None:
            continue
        X = V @ V.T
        X = 0.5 * (X + X.T)
        M = K @ X
        mu = None
        if hinf:
            found = hinf_mu(v, X, M)
            if found is None:
                continue
            c, mu = found
            X, M = c * X, c * M
        out.append((X, M, np.asarray(K, dtype=float), mu))
    return out
