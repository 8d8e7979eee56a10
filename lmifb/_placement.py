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
The candidate poles are first the open-loop poles, kept where they are inside and moved just inside
otherwise (:func:`projected_poles`), then spreads of real poles (:func:`region_poles`); each point is
decided in exact rational arithmetic (:func:`exact_self_check`) and stored with its factor ``V``
(results.json ``lmi.X_factor``, docs/proofs.md "The pole-placement point and factored certificates").
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np

from .model import PlantVertex
from .spec import Region

#: largest LMI block the exact self-check of a factored point forms (rational Gaussian elimination)
EXACT_MAX_SIZE = 48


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


def _inside(lam: np.ndarray, region: Region, outer: float | None) -> bool:
    """Whether the (computed) poles lie in the open region and inside ``outer``."""
    ok = lam.real < -float(region.alpha or 0.0)
    for cap in (region.radius, outer):
        if cap is not None:
            ok &= np.abs(lam) < cap
    if region.theta_deg is not None:
        ok &= np.abs(lam.imag) < -lam.real * math.tan(math.radians(region.theta_deg))
    return bool(np.all(ok))


def projected_poles(A: np.ndarray, region: Region, outer: float | None) -> np.ndarray | None:
    """The open-loop poles moved into the region, each no further than it has to go: the real part to
    at most ``-(alpha + d)``, the imaginary part shrunk into the sector and the disk (``0.95`` of their
    bounds); the moved poles get real parts ``-(alpha + d (1 + k/2))``, ``k = 0, 1, ...``, and repeated
    targets are spread by ``d / 10``. Few
    poles move and none far, so the gain and the eigenvector conditioning stay as small as a pole
    placement allows; ``None`` when the disk leaves no room beyond ``alpha``."""
    lam = np.linalg.eigvals(A)
    alpha = float(region.alpha or 0.0)
    speed = max(1.0, float(np.max(np.abs(lam))))
    d = 0.1 * max(alpha, 0.05 * speed)
    caps = [c for c in (region.radius, outer) if c is not None]
    cap = 0.95 * min(caps) if caps else math.inf
    if not cap > alpha + 2 * d:
        return None
    tan_t = math.tan(math.radians(region.theta_deg)) if region.theta_deg is not None else math.inf
    out: list[complex] = []
    moved = 0
    for x in sorted(lam[lam.imag >= -1e-12 * speed], key=lambda z: (-z.real, z.imag)):
        re = float(x.real)
        if re >= -(alpha + d):      # moved poles get distinct real parts (clustered ones: a near-defective loop)
            re = -(alpha + d * (1.0 + 0.5 * moved))
            moved += 1
        im = abs(float(x.imag)) if abs(x.imag) > 1e-12 * speed else 0.0
        im = min(im, 0.95 * tan_t * -re)
        if abs(complex(re, im)) >= cap:
            im = math.sqrt(max(cap * cap - re * re, 0.0)) * 0.95 if -re < cap else 0.0
            re = max(re, -cap * 0.95)
        while any(abs(complex(re, im) - z) < 1e-9 * speed for z in out):
            re -= d / 10
        out.append(complex(re, im))
        if im:
            out.append(complex(re, -im))
    poles = np.array(out)
    if len(poles) != A.shape[0] or not np.all(poles.real < -alpha) or not np.all(np.abs(poles) < min([math.inf, *caps])):
        return None
    return poles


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


def hinf_mu(v: PlantVertex, V: np.ndarray, K: np.ndarray) -> tuple[float, float] | None:
    """``(c, mu)``: the scale ``c`` (a power of 4) of ``X = c V V^T`` and the smallest ``mu`` (with a 1e-3
    relative margin) for which LMI (12) holds at ``(c V V^T, K c V V^T, mu)``, over a grid of ``c``;
    ``None`` if none is found. Computed after the congruence by ``V^-1`` (``X_hat = c I``, the closed
    loop ``A_hat = V^-1 (A - B K) V``, ``H_hat = V^-1 H``, ``C_hat = (C - D K) V``): the Schur complement
    on the ``-I`` block is ``c He(A_hat) + c^2 C_hat^T C_hat``, and ``mu`` follows from the one on it."""
    A_hat = np.linalg.solve(V, (v.A - v.B @ K) @ V)
    He, N, H = A_hat + A_hat.T, (v.C - v.D @ K) @ V, np.linalg.solve(V, v.H)
    R = v.G.T @ v.G
    best = None
    for c in 4.0 ** np.arange(-30, 16):
        P = c * He + c * c * (N.T @ N)
        Q = H + c * (N.T @ v.G)
        try:
            L = np.linalg.cholesky(-P)
        except np.linalg.LinAlgError:
            continue
        Y = np.linalg.solve(L, Q)
        mu = float(np.linalg.eigvalsh(R + Y.T @ Y)[-1]) * (1.0 + 1e-3) + 1e-12
        if best is None or mu < best[1]:
            best = (float(c), mu)
    return best


def placed_points(v: PlantVertex, region: Region, outer: float | None, hinf: bool
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]]:
    """Candidate ``(V, X, M, K, mu)`` from pole placement at ``v`` (each still to be self-checked):
    the certificate is ``X = V V^T`` exactly (``X`` here is its rounding) and ``M = K X``."""
    from scipy.signal import place_poles

    n, m = v.B.shape
    speed = max(1.0, float(np.max(np.abs(np.linalg.eigvals(v.A)))))
    out = []
    projected = projected_poles(v.A, region, outer)
    for poles in ([projected] if projected is not None else []) + region_poles(n, region, outer, speed):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                K = place_poles(v.A, v.B, poles, method="YT", maxiter=60).gain_matrix
        except (ValueError, np.linalg.LinAlgError):
            continue
        if not np.all(np.isfinite(K)) or not _inside(np.linalg.eigvals(v.A - v.B @ K), region, outer):
            continue                     # place_poles returns its last iterate when it cannot place
        V = real_eigenbasis(v.A - v.B @ K)
        if V is None:
            continue
        X = V @ V.T
        X = 0.5 * (X + X.T)
        mu = None
        if hinf:
            found = hinf_mu(v, V, K)
            if found is None:
                continue
            c, mu = found
            V = V * math.sqrt(c)                  # c is a power of 4: exact
            X = 0.5 * ((V @ V.T) + (V @ V.T).T)
        out.append((V, X, K @ X, np.asarray(K, dtype=float), mu))
    return out


def factored_margin(v: PlantVertex, families: list[str], region: Region, V: np.ndarray, K: np.ndarray,
                    mu: float | None) -> float:
    """The synthesis self-check of a point ``(V V^T, K V V^T, mu)``: the largest relative eigenvalue
    of each LMI after the congruence by ``V^-1`` (which does not change definiteness), i.e. of the
    closed-loop LMIs for ``A_hat = V^-1 (A - B K) V`` and ``X_hat = I``. In the original coordinates
    ``X`` may have a condition number of 1e17, where no float test resolves the margins; this one is a
    floating-point estimate, not a proof (proofs_check decides, exactly)."""
    A_hat = np.linalg.solve(V, (v.A - v.B @ K) @ V)
    S = A_hat + A_hat.T
    worst = -math.inf
    blocks = []
    if "hinf" in families:
        H_hat, C_hat = np.linalg.solve(V, v.H), (v.C - v.D @ K) @ V
        p, ny = v.H.shape[1], v.C.shape[0]
        blocks.append(np.block([[S, H_hat, C_hat.T], [H_hat.T, -float(mu or 0.0) * np.eye(p), v.G.T],
                                [C_hat, v.G, -np.eye(ny)]]))
    if "alpha" in families:
        blocks.append(S + 2.0 * float(region.alpha or 0.0) * np.eye(len(S)))
    if "radius" in families:
        r = float(region.radius or 0.0)
        blocks.append(np.block([[-r * np.eye(len(S)), A_hat], [A_hat.T, -r * np.eye(len(S))]]))
    if "theta" in families:
        t = math.radians(float(region.theta_deg or 0.0))
        Z = A_hat - A_hat.T
        blocks.append(np.block([[math.sin(t) * S, math.cos(t) * Z], [-math.cos(t) * Z, math.sin(t) * S]]))
    for L in blocks:
        d = np.sqrt(np.abs(np.diag(L)))
        d = 1.0 / np.where(d > 0, d, 1.0)
        L = 0.5 * (L + L.T) * d[:, None] * d[None, :]          # Jacobi scaling: a congruence
        worst = max(worst, float(np.linalg.eigvalsh(L)[-1]) / max(float(np.linalg.norm(L, 2)), 1e-300))
    return worst


def _rational(a: np.ndarray) -> np.ndarray:
    """The exact values of a float array, as an object array of :class:`fractions.Fraction`."""
    a = np.asarray(a, dtype=float)
    out = np.empty(a.shape, dtype=object)
    for idx, x in np.ndenumerate(a):
        out[idx] = Fraction(float(x))
    return out


def _negative_definite(L: np.ndarray) -> bool:
    """Whether the rational symmetric ``L`` is negative definite: Gaussian elimination on ``-L`` (exact),
    every pivot positive."""
    P = -L.copy()
    n = P.shape[0]
    for k in range(n):
        if P[k, k] <= 0:
            return False
        if k + 1 < n:
            row = P[k, k + 1:] / P[k, k]
            P[k + 1:, k + 1:] = P[k + 1:, k + 1:] - np.outer(P[k + 1:, k], row)
    return True


def exact_self_check(v: PlantVertex, families: list[str], region: Region, V: np.ndarray, K: np.ndarray,
                     mu: float | None) -> bool:
    """The synthesis' own check of a factored point ``(X, M) = (V V^T, K V V^T)`` with the stored
    (binary64) ``V``, ``K``, ``mu`` and plant, in exact rational arithmetic: ``X > 0`` and each LMI of
    (12), (14)-(16) negative definite (the sector's ``sin``/``cos`` taken as the floats' exact values,
    which only proofs_check bounds rigorously). Where ``X`` has a condition number of 1e17 and more no
    floating-point test resolves the margins; this one does. proofs_check repeats the proof with its
    own code; this check only decides whether the point is worth returning."""
    n = V.shape[0]
    if 2 * n + v.H.shape[1] + v.C.shape[0] > EXACT_MAX_SIZE:
        return False
    Vq, Kq = _rational(V), _rational(K)
    X = Vq @ Vq.T
    M = Kq @ X
    A, B = _rational(v.A), _rational(v.B)
    W = A @ X - B @ M
    He = W + W.T
    blocks = [-X]
    if "hinf" in families:
        p, ny = v.H.shape[1], v.C.shape[0]
        Z = _rational(v.C) @ X - _rational(v.D) @ M
        H, G = _rational(v.H), _rational(v.G)
        blocks.append(np.block([[He, H, Z.T], [H.T, -Fraction(float(mu or 0.0)) * _rational(np.eye(p)), G.T],
                                [Z, G, -_rational(np.eye(ny))]]))
    if "alpha" in families:
        blocks.append(He + 2 * Fraction(float(region.alpha or 0.0)) * X)
    if "radius" in families:
        rX = -Fraction(float(region.radius or 0.0)) * X
        blocks.append(np.block([[rX, W], [W.T, rX]]))
    if "theta" in families:
        t = math.radians(float(region.theta_deg or 0.0))
        sn, cs = Fraction(math.sin(t)), Fraction(math.cos(t))
        Z = W - W.T
        blocks.append(np.block([[sn * He, cs * Z], [-cs * Z, sn * He]]))
    return all(_negative_definite(L) for L in blocks)
