"""The checker's own H-infinity norm of the design closed loops (Theorem 1, LMI (12)).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
Theorem 1 claims that the closed loop of Eq. (6) satisfies :math:`\\|T_{wz}\\|_\\infty < \\gamma =
\\sqrt{\\mu}` at every vertex.  This module computes that norm independently of the LMI:

* :func:`stability` -- ``stable`` / ``unstable`` / ``undecided`` from an a-posteriori enclosure of the
  spectrum (Bauer--Fike in Gershgorin form on the computed eigenvectors), with a Lyapunov certificate
  as the second opinion.
* :func:`hinf_norm` -- a lower bound from the peaks of :math:`\\bar\\sigma(G(j\\omega))` (Newton from
  every modal frequency), certified by the Hamiltonian level-set test (Boyd--Balakrishnan 1990,
  Bruinsma--Steinbuch 1990): :math:`\\gamma` is a singular value of :math:`G(j\\omega)` iff
  :math:`j\\omega` is an eigenvalue of :math:`\\mathcal{H}(\\gamma)`.
* :func:`hinf_norm_grid` -- frequency grid plus golden-section refinement; a guaranteed lower bound.
* :func:`check_hinf` -- one :class:`~proofs_check._check.Check` per vertex.

Every matrix is first balanced by an exact power-of-two diagonal similarity (``A -> T^{-1} A T``,
``B -> T^{-1} B``, ``C -> C T``), which leaves :math:`G` unchanged bit for bit and keeps lightly damped,
stiff loops (entries :math:`\\omega^2` next to 1) from losing digits.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._check import Check

_zgetrf, _zgetrs = scipy.linalg.lapack.zgetrf, scipy.linalg.lapack.zgetrs
_dgebal = scipy.linalg.lapack.dgebal

EPS = float(np.finfo(float).eps)
_EPS_LD = float(np.finfo(np.longdouble).eps)   # 2^-63 on x86 (80-bit), EPS where longdouble is double
_IMAG_AXIS_RTOL = 1e-6   # loose on purpose: a false candidate only costs one more Newton start
_MAX_ITERATIONS = 30
_NEWTON_STEPS = 24
_NEWTON_STARTS = 4       # first level: Newton from the 4 best of 0 and the modal frequencies
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_GRID_SLACK = 100.0      # hinf-grid compares against the level (1 + 100 rtol) * value
_MODAL_KAPPA_MAX = 1e8   # above this eigenvector condition the modal form is not used for Newton


@dataclass(frozen=True)
class HinfNorm:
    """H-infinity norm of an LTI system.

    ``value`` is a guaranteed LOWER bound of the true norm: :math:`\\bar\\sigma(G(j\\omega))` at the
    frequency ``frequency``, less its floating-point evaluation error bound. For :func:`hinf_norm`
    with ``stability == "stable"`` the true norm lies in ``[value, (1 + rtol) value]``, where ``rtol``
    is the requested tolerance unless floating point cannot resolve it (then the larger, achieved
    one). ``stability`` is ``"stable"``, ``"unstable"`` (proved; ``value = inf``) or ``"undecided"``
    (``value`` is still a lower bound of the norm, ``rtol = inf``); ``stable`` is ``stability ==
    "stable"``.
    """

    value: float
    frequency: float
    stable: bool
    rtol: float
    iterations: int
    method: str
    stability: str = "stable"


# -- the system, balanced, and its eigen-decomposition ----------------------------------------------


def _as_system(A, B, C, D):
    A, B, C, D = (np.atleast_2d(np.asarray(X, dtype=float)) for X in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    p = B.shape[1] if B.ndim == 2 else 0
    ny = C.shape[0]
    return (A.reshape(n, n), B.reshape(n, p) if n else np.zeros((0, p)),
            C.reshape(ny, n) if n else np.zeros((ny, 0)), D.reshape(ny, p))


def _balance(A, B, C):
    """Exact power-of-two diagonal similarity that balances ``A`` (LAPACK ``gebal``, no permutation)."""
    if A.shape[0] == 0:
        return A, B, C
    s = _dgebal(A, scale=1, permute=0)[3]
    return A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]


class _Modal:
    """Eigen-decomposition :math:`A = V \\Lambda V^{-1}` with a rigorous enclosure of the spectrum."""

    def __init__(self, A: np.ndarray):
        n = A.shape[0]
        self.lam, self.V = np.linalg.eig(A)
        self.W: np.ndarray | None
        try:
            self.W = np.linalg.inv(self.V)
        except np.linalg.LinAlgError:
            self.W = None
        self.radii = self._radii(A)
        self.kappa = (np.inf if self.W is None else
                      float(np.linalg.norm(self.V, 1) * np.linalg.norm(self.W, 1)))
        del n

    def _radii(self, A: np.ndarray) -> np.ndarray:
        r"""Radii :math:`r_i` such that every eigenvalue of ``A`` lies in :math:`\bigcup_i
        \{|z - \hat\lambda_i| \le r_i\}` (Bauer--Fike in Gershgorin form).

        With the residual :math:`R = A V - V \hat\Lambda`, :math:`V^{-1} A V = \hat\Lambda + V^{-1} R`;
        Gershgorin's theorem on that matrix gives row sums of :math:`|V^{-1} R|` as radii. The computed
        :math:`X \approx V^{-1}` enters through :math:`V^{-1} = (I - E)^{-1} X`, :math:`E = I - XV`,
        :math:`\|E\|_\infty = \alpha < 1`, and the rounding of :math:`R` and :math:`XV` through the
        standard bound :math:`|fl(M N) - M N| \le \gamma_k |M| |N|`.
        """
        n = A.shape[0]
        if self.W is None or not np.all(np.isfinite(self.W)):
            return np.full(n, np.inf)
        g = 4.0 * (n + 2) * EPS
        absV, absW = np.abs(self.V), np.abs(self.W)
        R = A @ self.V - self.V * self.lam
        Rb = np.abs(R) + g * (np.abs(A) @ absV + absV * np.abs(self.lam))
        E = np.eye(n) - self.W @ self.V
        alpha = float(np.abs(E).sum(axis=1).max() + g * (absW @ absV).sum(axis=1).max())
        if not alpha < 0.5:
            return np.full(n, np.inf)
        rows = (absW @ Rb).sum(axis=1) * (1.0 + g)
        return rows + alpha / (1.0 - alpha) * rows.max()

    def stability(self) -> str:
        re, r = self.lam.real, self.radii
        if np.all(re + r < 0):
            return "stable"
        if _proved_unstable(self.lam, r):
            return "unstable"
        return "undecided"


def _proved_unstable(lam: np.ndarray, r: np.ndarray) -> bool:
    """Some connected union of enclosure disks lies in the open right half-plane (it holds as many
    eigenvalues as disks, Gershgorin's second theorem)."""
    if not np.all(np.isfinite(r)):
        return False
    right = np.flatnonzero(lam.real - r > 0)
    if right.size == 0:
        return False
    overlap = np.abs(lam[:, None] - lam[None, :]) <= r[:, None] + r[None, :]
    from scipy.sparse.csgraph import connected_components

    _, label = connected_components(overlap, directed=False)
    return any(np.all(lam.real[label == label[i]] - r[label == label[i]] > 0) for i in right)


def _lyapunov_stable(A: np.ndarray) -> bool:
    r"""Lyapunov certificate: :math:`P \succ 0` and :math:`A^T P + P A \prec 0` for a computed ``P``,
    each decided with the a-priori error bounds of the products and of ``eigvalsh`` (Weyl)."""
    n = A.shape[0]
    try:
        with warnings.catch_warnings():   # a near-singular equation is fine: P is verified below
            warnings.simplefilter("ignore", RuntimeWarning)
            P = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError):
        return False
    if not np.all(np.isfinite(P)):
        return False
    P = 0.5 * (P + P.T)
    Q = A.T @ P
    Q = -(Q + Q.T)
    g = 4.0 * (n + 2) * EPS
    err_q = g * (2 * np.linalg.norm(np.abs(A.T) @ np.abs(P), 2)) + g * np.linalg.norm(Q, 2)
    err_p = g * np.linalg.norm(P, 2)
    return bool(np.linalg.eigvalsh(P)[0] > err_p and np.linalg.eigvalsh(Q)[0] > err_q)


def stability(A) -> str:
    """``"stable"`` (every eigenvalue proved in Re < 0), ``"unstable"`` (one proved in Re > 0) or
    ``"undecided"`` (floating point cannot tell: an eigenvalue within its error bound of the axis).

    The proof is the enclosure of :class:`_Modal` (Bauer--Fike in Gershgorin form on the balanced
    matrix); when it cannot prove stability, a Lyapunov certificate (:func:`_lyapunov_stable`) is
    tried. Both are rigorous up to the first-order rounding of the bounds themselves.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return "stable"
    As = _balance(A, np.zeros((A.shape[0], 0)), np.zeros((0, A.shape[0])))[0]
    return _stability_of(As, _Modal(As))


def _stability_of(As: np.ndarray, modal: _Modal) -> str:
    verdict = modal.stability()
    if verdict == "undecided" and np.all(np.isfinite(As)) and _lyapunov_stable(As):
        return "stable"
    return verdict


def is_hurwitz(A: np.ndarray) -> bool:
    """``True`` only if stability is proved (:func:`stability` is ``"stable"``); kept for callers
    that need a yes/no answer (an undecided matrix is treated as not stable)."""
    return stability(A) == "stable"


# -- frequency response ----------------------------------------------------------------------------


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
    A, B, C = _balance(A, B, C)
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


class _Evaluator:
    """:math:`\\bar\\sigma(G(j\\omega))` of the balanced system: a fast modal form for the search and
    a backward-stable direct solve, with its error bound, for every value that is returned."""

    def __init__(self, A, B, C, D, modal: _Modal):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.n = A.shape[0]
        self.lam = modal.lam
        self.modal_ok = modal.W is not None and modal.kappa < _MODAL_KAPPA_MAX
        if self.modal_ok:    # residues c_i b_i^T of G(s) = D + sum_i c_i b_i^T / (s - lambda_i)
            L, Rm = C @ modal.V, modal.W @ B
            self.res = (L.T[:, :, None] * Rm[:, None, :]).reshape(self.n, -1)
        self.sigma_d = float(np.linalg.norm(D, 2)) if D.size else 0.0
        # Relative error of the modal form near the least damped resonance, to first order: the
        # eigenvalues are off by about eps ||A|| kappa, which the peak feels divided by |Re lambda|.
        self.modal_error = math.inf
        if self.modal_ok and self.n and modal.W is not None:
            kappa_i = np.linalg.norm(modal.V, axis=0) * np.linalg.norm(modal.W, axis=1)
            with np.errstate(divide="ignore"):
                self.modal_error = float(10 * EPS * np.linalg.norm(A)
                                         * np.max(kappa_i / np.abs(self.lam.real)))
        self.vector = min(B.shape[1], C.shape[0]) == 1
        self.CH = np.asfortranarray(C.T.astype(complex))
        self.Bc = np.asfortranarray(B.astype(complex))
        self.B_ld, self.CH_ld = B.astype(np.clongdouble), self.CH.astype(np.clongdouble)
        self.C_ld, self.D_ld = C.astype(np.longdouble), D.astype(np.longdouble)
        self.absB, self.absC, self.absD = np.abs(B), np.abs(C), np.abs(D)
        self.absCH = self.absC.T
        nz = A != 0
        self.g_rows = (2.0 * (nz.sum(axis=1) + 4) * _EPS_LD)[:, None]   # + 1 for the diagonal
        self.g_cols = (2.0 * (nz.sum(axis=0) + 4) * _EPS_LD)[:, None]
        self._rows: tuple[_Rows, _Rows] | None = None
        self.last_step = math.nan

    @property
    def rows(self) -> _Rows:
        return self._row_split()[0]

    @property
    def cols(self) -> _Rows:
        return self._row_split()[1]

    def _row_split(self) -> tuple[_Rows, _Rows]:
        if self._rows is None:      # only the exact residuals need it
            self._rows = (_Rows(self.A), _Rows(self.A.T))
        return self._rows

    def f_values(self, w):
        """:math:`\\bar\\sigma^2` only (the screening of the starts)."""
        if self.modal_ok:
            with np.errstate(divide="ignore", invalid="ignore"):
                r = 1.0 / (1j * w[:, None] - self.lam[None, :])
            G = self.D.reshape(1, -1) + r @ self.res
            if self.vector:
                return np.sum(G.real ** 2 + G.imag ** 2, axis=1)
            G = G.reshape((w.size,) + self.D.shape)
        else:
            G = self._g(w)[0]
        return np.linalg.norm(G, 2, axis=(1, 2)) ** 2

    # search: f = sigma_max^2 and its first two derivatives in omega
    def _g(self, w):
        k = w.size
        if self.modal_ok:
            with np.errstate(divide="ignore", invalid="ignore"):
                r = 1.0 / (1j * w[:, None] - self.lam[None, :])
            r2 = r * r
            shape = (k,) + self.D.shape
            return (self.D[None] + (r @ self.res).reshape(shape), (-1j * (r2 @ self.res)).reshape(shape),
                    (-2.0 * ((r2 * r) @ self.res)).reshape(shape))
        M = 1j * w[:, None, None] * np.eye(self.n) - self.A[None]
        Mi = np.linalg.inv(M)
        X1 = Mi @ self.B
        X2 = Mi @ X1
        X3 = Mi @ X2
        return self.D[None] + self.C @ X1, -1j * (self.C @ X2), -2.0 * (self.C @ X3)

    def f_derivatives(self, w):
        return self._f_from(w, *self._g(w))

    def _f_from(self, w, G, G1, G2):
        if self.vector:
            g, g1, g2 = G.reshape(w.size, -1), G1.reshape(w.size, -1), G2.reshape(w.size, -1)
            f = np.sum(np.abs(g) ** 2, axis=1)
            f1 = 2.0 * np.sum((g.conj() * g1).real, axis=1)
            f2 = 2.0 * np.sum(np.abs(g1) ** 2 + (g.conj() * g2).real, axis=1)
            return f, f1, f2
        if G.shape[1] < G.shape[2]:     # work with the smaller Gram matrix G G^H
            G, G1, G2 = (np.conj(np.swapaxes(X, 1, 2)) for X in (G, G1, G2))
        GH = np.conj(np.swapaxes(G, 1, 2))
        M1 = np.conj(np.swapaxes(G1, 1, 2)) @ G
        M1 = M1 + np.conj(np.swapaxes(M1, 1, 2))
        M2 = np.conj(np.swapaxes(G2, 1, 2)) @ G
        M2 = M2 + np.conj(np.swapaxes(M2, 1, 2)) + 2.0 * np.conj(np.swapaxes(G1, 1, 2)) @ G1
        ev, U = np.linalg.eigh(GH @ G)
        u = U[:, :, -1]
        f = ev[:, -1]
        f1 = np.einsum("ki,kij,kj->k", u.conj(), M1, u).real
        f2 = np.einsum("ki,kij,kj->k", u.conj(), M2, u).real
        gap = f[:, None] - ev[:, :-1]
        cross = np.einsum("kil,kij,kj->kl", U[:, :, :-1].conj(), M1, u)
        with np.errstate(divide="ignore", invalid="ignore"):
            f2 = f2 + 2.0 * np.where(gap > 0, np.abs(cross) ** 2 / gap, 0.0).sum(axis=1)
        return f, f1, f2

    def accurate(self, w):
        r"""(sigma_max, relative error bound) at frequencies ``w``: LU solve, one correction from an
        extended-precision residual, and an a-posteriori error bound.

        With :math:`M = j\omega I - A` (exact in floating point), the computed :math:`\hat X`,
        :math:`\hat Z \approx M^{-H} C^H` and their residuals :math:`r = B - M \hat X`,
        :math:`s = C^H - M^H \hat Z` (``longdouble``), the identity
        :math:`G = D + C \hat X + \hat Z^H r + s^H M^{-1} r` holds exactly. The first three terms are
        evaluated in ``longdouble`` with the standard bound :math:`\gamma_k |a|^T |b|` on each
        product; the last one is second order, bounded by :math:`2 |s|^T |\widehat{M^{-1} r}|`.
        """
        w = np.atleast_1d(np.asarray(w, dtype=float))
        s_out, rel = np.empty(w.size), np.empty(w.size)
        for k, wk in enumerate(w):
            if not math.isfinite(wk) or self.n == 0:
                s_out[k], rel[k] = self.sigma_d, 10 * EPS
                continue
            s_out[k], rel[k] = self._accurate_one(wk)
        return s_out, rel

    def _accurate_one(self, wk: float, want: float = 0.0, newton: bool = False
                      ) -> tuple[float, float]:
        """One frequency; the residuals in ``longdouble``, or (when that bound exceeds ``want``)
        exactly rounded by error-free transformations (:func:`_exact_residual`). With ``newton``,
        ``self.last_step`` is the Newton step on sigma_max^2 from the same LU factors."""
        n, ld = self.n, np.clongdouble
        M = -self.A.astype(complex)
        M.flat[:: n + 1] += 1j * wk
        lu, piv, info = _zgetrf(M)
        if info != 0:
            return math.nan, math.inf
        X = _zgetrs(lu, piv, self.Bc)[0]
        Z = _zgetrs(lu, piv, self.CH, trans=2)[0]
        if not (np.isfinite(X).all() and np.isfinite(Z).all()):
            return math.nan, math.inf
        if newton:
            X2 = _zgetrs(lu, piv, X)[0]
            X3 = _zgetrs(lu, piv, X2)[0]
            _, f1, f2 = self._f_from(np.array([wk]), (self.D + self.C @ X)[None],
                                     (-1j * (self.C @ X2))[None], (-2.0 * (self.C @ X3))[None])
            self.last_step = float(-f1[0] / f2[0]) if f2[0] < 0 else math.nan
        aM, aX, aZ = np.abs(M), np.abs(X), np.abs(Z)
        Ml, Xl, Zl = M.astype(ld), X.astype(ld), Z.astype(ld)
        r, s = self.B_ld - Ml @ Xl, self.CH_ld - Ml.conj().T @ Zl
        # A dot product of k nonzero complex terms errs by at most 2 (k + 3) eps |a|^T |b| (zero
        # terms add exact zeros): per row of M for r, per column for s.
        r_err = self.g_rows * (self.absB + aM @ aX)
        s_err = self.g_cols * (self.absCH + aM.T @ aZ)
        sk, rel = self._bound(lu, piv, X, Z, r, s, r_err, s_err)
        if rel > want and math.isfinite(sk):
            r, r_err = _exact_residual(self.B, self.rows, X, wk, +1.0)
            s, s_err = _exact_residual(self.C.T, self.cols, Z, wk, -1.0)
            sk, rel = self._bound(lu, piv, X, Z, r.astype(ld), s.astype(ld), r_err, s_err)
        return sk, rel

    def _bound(self, lu, piv, X, Z, r, s, r_err, s_err) -> tuple[float, float]:
        """:math:`G = D + C \\hat X + \\hat Z^H r` and the bound of its error (see :meth:`accurate`)."""
        ld, g = np.clongdouble, 2.0 * (self.n + 3) * _EPS_LD
        with np.errstate(all="ignore"):
            dX = _zgetrs(lu, piv, r.astype(complex))[0]
            G = (self.D_ld + self.C_ld @ X.astype(ld) + Z.astype(ld).conj().T @ r).astype(complex)
        aX, aZ = np.abs(X), np.abs(Z)
        dG = (aZ.T @ (r_err + g * np.abs(r).astype(float))                   # r and Z^H r
              + g * (self.absC @ aX + self.absD)                              # D + C X
              + 2.0 * ((np.abs(s).astype(float) + s_err).T @ np.abs(dX))      # second order
              + 2 * EPS * np.abs(G))                                          # to double
        sk = float(np.linalg.norm(G, 2)) if min(G.shape) > 1 else float(np.sqrt((np.abs(G) ** 2).sum()))
        if not sk > 0 or not math.isfinite(sk):
            return sk, math.inf
        return sk, float(np.sqrt((dG * dG).sum())) / sk + 8 * EPS


_SPLIT = 134217729.0   # 2^27 + 1, Veltkamp's splitting constant


def _split(a):
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def _two_prod(a, b, a_split):
    """Dekker's error-free product: ``p + e == a * b`` exactly."""
    p = a * b
    (ah, al), (bh, bl) = a_split, _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _sum_exact(terms):
    """Sum along axis 1 by a tree of error-free TwoSums (Knuth); the error terms are added at the
    end. Returns the sum and the bound of its error beyond the final rounding (Ogita--Rump--Oishi)."""
    total_abs = np.abs(terms).sum(axis=1)
    err = np.zeros(terms.shape[:1] + terms.shape[2:])
    levels = 0
    while terms.shape[1] > 1:
        if terms.shape[1] % 2:
            terms = np.concatenate([terms, np.zeros_like(terms[:, :1])], axis=1)
        x, y = terms[:, 0::2], terms[:, 1::2]
        t = x + y
        yy = t - x
        err = err + ((x - (t - yy)) + (y - yy)).sum(axis=1)
        terms, levels = t, levels + 1
    count = float(terms.shape[1] * 2 ** levels)
    out = terms[:, 0] + err
    return out, EPS * np.abs(out) + 2.0 * (count + 2) * (levels + 1) * EPS * EPS * total_abs


class _Rows:
    """The nonzeros of a real matrix row by row (padded), with their Veltkamp splits."""

    def __init__(self, A: np.ndarray):
        nz = A != 0
        k = max(int(nz.sum(axis=1).max()), 1)
        order = np.argsort(~nz, axis=1, kind="stable")[:, :k]
        self.idx = order
        self.vals = np.take_along_axis(A, order, axis=1)[:, :, None]
        self.split = _split(self.vals)


def _exact_residual(base: np.ndarray, rows: _Rows, V: np.ndarray, w: float, sign: float):
    r"""``base - M V`` for :math:`M = \pm j w I - A` (``sign`` +1: ``jwI - A``; -1: its adjoint),
    every product exact (TwoProduct) and the sums error-free; returns it and its error bound.

    Real and imaginary parts: :math:`\mathrm{Re} = b + A V_r \pm w V_i`,
    :math:`\mathrm{Im} = A V_i \mp w V_r`.
    """
    parts, bounds = [], []
    wsplit = _split(np.full((1, 1, 1), w))
    for base_part, Vp, Vq, sgn in ((base, V.real, V.imag, sign), (None, V.imag, V.real, -sign)):
        p, e = _two_prod(rows.vals, Vp[rows.idx], rows.split)
        pw, ew = _two_prod(np.full((1, 1, 1), w), sgn * Vq[:, None, :], wsplit)
        stack = [p, e, pw, ew]
        if base_part is not None:
            stack.append(base_part[:, None, :].astype(float))
        total, bound = _sum_exact(np.concatenate(stack, axis=1))
        parts.append(total)
        bounds.append(bound)
    return parts[0] + 1j * parts[1], np.hypot(bounds[0], bounds[1])


def _newton_step(f, f1, f2, scale):
    """Newton step on f (a gradient step of length ``scale`` where f is not concave); 0 where the
    predicted gain f1^2 / (2 |f2|) is below 1e-13 f (the value is then settled; the location is
    refined by the direct evaluation of :func:`_polished_bound`)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.where(f2 < 0, -f1 / f2, np.sign(f1) * scale)
        settled = (f2 < 0) & (f1 * f1 <= -2e-13 * f * f2)
    step = np.where(settled | ~np.isfinite(step), 0.0, step)
    return np.minimum(np.maximum(step, -scale), scale)


def _newton_peaks(ev: _Evaluator, w0: np.ndarray, scale: np.ndarray):
    r"""Local maxima of :math:`\bar\sigma^2` from the starts ``w0``: Newton steps (gradient steps of
    length ``scale`` where the function is not concave), a step that does not increase the value is
    cut by 4 and retried; returns the best frequency seen from each start and its (search) value."""
    f, f1, f2 = ev.f_derivatives(w0)
    w, best_f = w0.copy(), np.where(np.isfinite(f), f, -np.inf)
    step = _newton_step(f, f1, f2, scale)
    active = np.flatnonzero(np.abs(step) > 1e-10 * scale)
    cuts = np.zeros(w0.size, int)
    for _ in range(_NEWTON_STEPS):
        if active.size == 0:
            break
        wn = np.maximum(w[active] + step[active], 0.0)
        fn, f1n, f2n = ev.f_derivatives(wn)
        up = np.isfinite(fn) & (fn > best_f[active])
        acc, rej = active[up], active[~up]
        w[acc], best_f[acc], cuts[acc] = wn[up], fn[up], 0
        step[acc] = _newton_step(fn[up], f1n[up], f2n[up], scale[acc])
        step[rej] *= 0.25
        cuts[rej] += 1
        active = active[(np.abs(step[active]) > 1e-10 * scale[active]) & (cuts[active] < 4)]
    return w, best_f


# -- the Hamiltonian level test --------------------------------------------------------------------


def _hamiltonian(A, B, C, D, gamma):
    """:math:`\\mathcal{H}(\\gamma)` whose imaginary eigenvalues :math:`j\\omega` are the frequencies
    where :math:`\\gamma` is a singular value of :math:`G(j\\omega)` (requires
    :math:`\\gamma > \\sigma_{\\max}(D)`); zeros of :math:`\\gamma^2 I - G^\\sim G`."""
    if not D.any():
        Af, upper, lower = A, (B @ B.T) / gamma**2, -(C.T @ C)
    else:
        R = gamma**2 * np.eye(B.shape[1]) - D.T @ D
        RB = np.linalg.solve(R, B.T)          # R^{-1} B^T
        RDC = np.linalg.solve(R, D.T @ C)      # R^{-1} D^T C
        Af = A + B @ RDC
        upper, lower = B @ RB, -C.T @ (C + D @ RDC)
    # The symplectic similarity diag(t I, I / t) (t^2 a power of two, exact) scales the off-diagonal
    # blocks by t^2 and 1 / t^2: equal norms keep the QR iteration from stalling when gamma is large.
    nu, nl = np.abs(upper).max(), np.abs(lower).max()
    if nu > 0 and nl > 0:
        t2 = 2.0 ** round(0.5 * math.log2(nl / nu))
        upper, lower = upper * t2, lower / t2
    return np.block([[Af, upper], [lower, -Af.T]])


def _crossing_frequencies(Hm: np.ndarray) -> np.ndarray:
    """Candidate :math:`\\omega \\ge 0` with :math:`j\\omega` (nearly) an eigenvalue of ``Hm``."""
    lam = np.linalg.eigvals(Hm)
    scale = max(float(np.linalg.norm(Hm, 1)), 1e-300)
    near = np.abs(lam.real) <= _IMAG_AXIS_RTOL * scale
    return np.unique(np.abs(lam[near].imag))


def _search_scale(ev: _Evaluator, w: np.ndarray) -> np.ndarray:
    """Newton step cap at ``w``: the distance to the nearest pole (the width of a resonance there)."""
    d = np.abs(1j * w[:, None] - ev.lam[None, :]).min(axis=1)
    return np.maximum(d, 1e-12 * np.maximum(w, 1.0))


def _best_local_maximum(ev: _Evaluator, starts: np.ndarray):
    """Newton from ``starts``; returns the frequency of the best local maximum and its search value."""
    starts = np.unique(starts)
    w, f = _newton_peaks(ev, starts, _search_scale(ev, starts))
    j = int(np.argmax(np.where(np.isfinite(f), f, -np.inf)))
    return float(w[j]), float(f[j])


def _polished_bound(ev: _Evaluator, w: float, want: float):
    """:func:`_lower_bound` after up to two Newton steps on sigma_max^2 with derivatives from the
    direct LU of each evaluation, so that the frequency is the local maximum to the resolution of
    the direct evaluation (the modal form that located it may be some ulps off on a sharp peak).
    Returns (lower bound, sigma_max, relative error bound, frequency)."""
    if not math.isfinite(w) or ev.n == 0:
        return (*_lower_bound(ev, w, want), w)
    scale = float(_search_scale(ev, np.array([w]))[0])
    best = (-math.inf, math.nan, math.inf, w)
    for attempt in range(3):
        s, rel = ev._accurate_one(w, want, newton=attempt < 2)
        low = s * (1.0 - rel) if math.isfinite(s) and rel < 1.0 else 0.0
        if low > best[0]:
            best = (low, s, rel, w)
        step = ev.last_step if attempt < 2 else math.nan
        if not math.isfinite(step) or abs(step) < 0.5 * np.spacing(w):
            break
        w = max(w + max(-scale, min(scale, step)), 0.0)
    return best


def _lower_bound(ev: _Evaluator, w: float, want: float = 0.0):
    """(guaranteed lower bound, computed sigma_max, relative error bound) at ``w``; the exact
    residuals are used when the ``longdouble`` bound exceeds ``want``."""
    s, rel = ev._accurate_one(w, want) if math.isfinite(w) else (ev.sigma_d, 10 * EPS)
    low = s * (1.0 - rel) if math.isfinite(s) and rel < 1.0 else 0.0
    return low, s, rel


def _first_level(ev: _Evaluator, want: float = 0.0, hint: float = math.nan):
    r"""Best of :math:`\bar\sigma(D)` (infinity) and the peak found by Newton from 0 and every
    modal frequency :math:`\mathrm{Im}\,\lambda_i \ge 0`, :math:`|\lambda_i|` (real poles)."""
    lam = ev.lam
    starts = np.concatenate([[0.0], lam.imag[lam.imag > 0], np.abs(lam.real[lam.imag == 0])])
    if starts.size > _NEWTON_STARTS:    # Newton from the most promising only (the level test checks)
        f = ev.f_values(starts)
        starts = starts[np.argsort(np.where(np.isfinite(f), f, -np.inf))[::-1][:_NEWTON_STARTS]]
    if math.isfinite(hint):
        starts = np.append(starts, hint)
    low, s, rel, w = _polished_bound(ev, _best_local_maximum(ev, starts)[0], want)
    d_low = ev.sigma_d * (1.0 - 10 * EPS)
    if d_low >= low:
        return d_low, ev.sigma_d, math.inf, 10 * EPS
    return low, s, w, rel


def _between_doubles(ev: _Evaluator, w: float) -> float:
    """Relative rise of a resonance peak of half-width ``d`` (the distance to the nearest pole)
    within four floating-point spacings of ``w``: at most :math:`(4\\,\\mathrm{ulp}(w) / d)^2`."""
    if not math.isfinite(w) or ev.n == 0:
        return 0.0
    d = float(np.abs(1j * w - ev.lam).min())
    return float((4.0 * np.spacing(w) / d) ** 2) if d > 0 else math.inf


def _achieved(gamma: float, low: float, rtol: float) -> float:
    return rtol if gamma <= (1.0 + rtol) * low else gamma / low - 1.0


def _hinf_stable(ev: _Evaluator, rtol: float, hint: float = math.nan):
    """The certified iteration; returns (value, frequency, achieved rtol, iterations, method)."""
    low, s, w, rel = _first_level(ev, 0.2 * rtol, hint)
    if low <= 0.0:
        return 0.0, w, rtol, 0, "trivial"
    for it in range(1, _MAX_ITERATIONS + 1):
        # The level must clear the computed peak by its own error bound, else the peak itself crosses.
        # Between two doubles near w the peak can rise by about (spacing / half-width)^2 above s.
        gamma = max((1.0 + rtol) * low, s * (1.0 + rel) * (1.0 + _between_doubles(ev, w))
                    * (1.0 + 0.5 * rtol))
        cand = _crossing_frequencies(_hamiltonian(ev.A, ev.B, ev.C, ev.D, gamma))
        if cand.size == 0:
            return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        cand = np.concatenate([[0.0], np.sort(cand)])
        mids = 0.5 * (cand[:-1] + cand[1:])
        # The classical proof: sigma_max below the level at every midpoint. The modal form screens
        # them; the few it cannot place clearly below (the one between the peak's own pair) are
        # evaluated directly, with their error bound.
        tol_m = max(1e-6, 10.0 * ev.modal_error)
        near = mids[ev.f_values(mids) > gamma**2 * (1.0 - tol_m)] if mids.size else mids
        if near.size <= 3 and math.isfinite(w) and np.all(
                np.abs(cand[1:] - w) <= 0.5 * _search_scale(ev, np.array([w]))):
            if not any(sm * (1.0 + rm) > gamma for sm, rm in
                       (ev._accurate_one(float(m), 0.2 * rtol) for m in near)):
                # ... and the only candidates are the pair that the peak at w (a local maximum of
                # the direct evaluation) puts next to the axis: no interval exceeds the level.
                return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        w2, _ = _best_local_maximum(ev, np.concatenate([cand, mids]))
        if math.isfinite(w) and abs(w2 - w) <= 1e-9 * max(w, 1e-300):
            # Newton from every candidate and midpoint climbed back to the peak already evaluated,
            # which is below the level: no interval where sigma_max > gamma (Notes of hinf_norm).
            return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        low2, s2, rel2, w2 = _polished_bound(ev, w2, 0.2 * rtol)
        if s2 > gamma:                       # sigma_max above the level: raise it and repeat
            low, s, w, rel = low2, s2, w2, rel2
            continue
        if low2 > low:                       # a better value below the proved level
            low, w = low2, w2
        return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
    return low, w, math.inf, _MAX_ITERATIONS, "hamiltonian-capped"


def _prepare(A, B, C, D):
    A, B, C, D = _as_system(A, B, C, D)
    As, Bs, Cs = _balance(A, B, C)
    modal = _Modal(As) if As.shape[0] else None
    return As, Bs, Cs, D, modal


def hinf_norm(A, B, C, D, rtol: float = 1e-9) -> HinfNorm:
    """H-infinity norm with a certified bracket.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices of :math:`G(s) = D + C (sI - A)^{-1} B`.
    rtol : float
        Requested relative accuracy: the true norm lies in ``[value, (1 + rtol) value]``.

    Returns
    -------
    HinfNorm
        ``value`` is a lower bound (an attained :math:`\\bar\\sigma`, less its evaluation error
        bound); ``rtol`` is the achieved bracket (the requested one unless floating point cannot
        resolve it, ``inf`` if the iteration did not close). ``stability`` is from
        :func:`stability`; an unstable system has ``value = inf``, an undecided one keeps a finite
        lower bound with ``rtol = inf``.

    Notes
    -----
    What is guaranteed, and how (``value = v``, ``rtol = r``):

    1. *Lower bound* :math:`v \\le \\|G\\|_\\infty`. Newton on :math:`\\bar\\sigma^2(\\omega)` (exact
       derivatives of the modal form) from 0 and the best modal frequencies, polished by Newton steps
       from a direct LU of :math:`j\\omega I - A`. At the final frequency :math:`\\bar\\sigma` is
       computed with one correction from an extended-precision residual (``longdouble``, or an
       error-free TwoProduct/TwoSum residual when that is not enough), and :math:`v` is that value
       less an a-posteriori bound of its error (:meth:`_Evaluator.accurate`; rigorous up to a
       second-order term that is itself bounded with a factor 2). So :math:`v` is at most
       :math:`\\bar\\sigma` at an actual frequency: a lower bound.
    2. *Upper bound* :math:`\\|G\\|_\\infty \\le (1 + r)\\,v`. The level
       :math:`\\gamma = (1 + r_0) v` is raised, if needed, above the computed peak plus its error
       bound and above the rise of the peak between adjacent doubles (a resonance a few thousand
       ulps wide cannot be sampled closer); :math:`r = \\gamma / v - 1`. The eigenvalues of
       :math:`\\mathcal{H}(\\gamma)` within ``1e-6 ||H||`` of the axis are the candidate crossings
       (with 0). Every interval where :math:`\\bar\\sigma > \\gamma` has both ends among the true
       crossings, so it contains a midpoint of consecutive candidates (the classical argument);
       the midpoints are evaluated, and Newton runs from every candidate and midpoint, so that a
       crossing whose computed frequency is off (stiff or lightly damped loops, where the
       eigenvalues of :math:`\\mathcal{H}` lose digits) still leads to the peak. If nothing reaches
       :math:`\\gamma` the bracket is proved; otherwise the level is raised and the test repeated.
       The residual assumption is the band: a true crossing is computed within ``1e-6 ||H||`` of
       the axis (its eigenvalue condition number is below about :math:`10^{-6} / (n\\epsilon)`).
    3. *When it cannot*: ``rtol`` comes back larger than requested (the evaluation error or the
       double spacing dominates, e.g. :math:`\\zeta = 10^{-13}` at :math:`\\omega = 10^5`), ``inf``
       with method ``hamiltonian-capped`` if the iteration did not close, and stability
       ``undecided`` gives ``rtol = inf``. A requested 1e-9 is never reported unless it is proved.
    """
    return _hinf_norm(A, B, C, D, rtol)


def _hinf_norm(A, B, C, D, rtol: float, hint: float = math.nan) -> HinfNorm:
    As, Bs, Cs, D, modal = _prepare(A, B, C, D)
    if As.shape[0] == 0 or Bs.shape[1] == 0 or Cs.shape[0] == 0:
        value = float(np.linalg.norm(D, 2)) if D.size else 0.0
        return HinfNorm(value, math.inf if value else 0.0, True, rtol, 0,
                        "trivial" if As.shape[0] == 0 else "empty", "stable")
    verdict = _stability_of(As, modal)
    if verdict == "unstable":
        return HinfNorm(math.inf, math.nan, False, rtol, 0, "unstable", verdict)
    ev = _Evaluator(As, Bs, Cs, D, modal)
    if verdict == "undecided":
        low, _, w, _ = _first_level(ev)
        return HinfNorm(low, w, False, math.inf, 0, "undecided-stability", verdict)
    value, w, achieved, it, method = _hinf_stable(ev, rtol, hint)
    return HinfNorm(value, w, True, achieved, it, method, verdict)


def hinf_norm_many(systems, rtol: float = 1e-9) -> list[HinfNorm]:
    """:func:`hinf_norm` of many systems, e.g. the closed loops on a grid of the polytope.

    Each system is certified on its own (same bracket as :func:`hinf_norm`); the previous system's
    peak frequency is added to the Newton starts, which on neighbouring grid points usually makes
    the first value the norm, so one Hamiltonian eigenvalue computation per system suffices.
    """
    out: list[HinfNorm] = []
    hint = math.nan
    for system in systems:
        A, B, C, D = system
        h = _hinf_norm(A, B, C, D, rtol=rtol, hint=hint)
        out.append(h)
        if h.stable and math.isfinite(h.frequency):
            hint = h.frequency
    return out


def level_test(A, B, C, D, gamma: float) -> tuple[float, float]:
    r"""One level-set step: the largest :math:`\sigma_{\max}` found by Newton from the candidate
    crossings of level ``gamma`` and the midpoints between consecutive ones, and its frequency.

    For a stable system with :math:`\gamma > \sigma_{\max}(D)`: if the returned value is
    ``<= gamma`` then :math:`\|G\|_\infty \le \gamma` (see :func:`hinf_norm`).
    """
    As, Bs, Cs, D, modal = _prepare(A, B, C, D)
    if As.shape[0] == 0 or Bs.shape[1] == 0 or Cs.shape[0] == 0:
        return (float(np.linalg.norm(D, 2)) if D.size else 0.0), math.inf
    ev = _Evaluator(As, Bs, Cs, D, modal)
    cand = np.unique(np.concatenate([[0.0], _crossing_frequencies(_hamiltonian(As, Bs, Cs, D,
                                                                               gamma))]))
    w, _ = _best_local_maximum(ev, np.concatenate([cand, 0.5 * (cand[:-1] + cand[1:])]))
    return _lower_bound(ev, w)[1], w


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


def _undecided_checks(i, exact, gamma, prefix):
    ev = {"norm_lower": exact.value, "gamma": gamma, "method": exact.method,
          "stability": exact.stability, "note": "closed-loop stability cannot be decided in floating "
          "point (an eigenvalue within its error bound of the imaginary axis)"}
    return (Check.from_margin(f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}: closed-loop stability "
                              "undecided, H-infinity norm not certified (Theorem 1)", math.nan,
                              math.inf, ev),
            Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}: stability "
                              "undecided, no self-consistency check", math.nan, math.inf, ev))


def _vertex_checks(i, system, gamma, rtol, prefix):
    exact = hinf_norm(*system, rtol=rtol)
    if exact.stability == "undecided":
        return _undecided_checks(i, exact, gamma, prefix)
    if exact.stability == "unstable":
        ev = {"norm": "inf", "gamma": gamma, "method": exact.method, "stable": False,
              "stability": "unstable"}
        return (Check.from_margin(f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}: closed loop proved "
                                  "unstable, H-infinity norm infinite (Theorem 1)", -math.inf,
                                  rtol, ev),
                Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}: both "
                                  "methods report an unstable closed loop", math.inf, 1e-9, ev))
    # value <= ||T|| <= (1 + rtol) value, evaluation error included: the margin's own rounding is all
    # that is left for the tolerance.
    tol = exact.rtol * exact.value / gamma + 4 * EPS
    ev = {"norm": exact.value, "norm_upper": exact.value * (1 + exact.rtol),
          "frequency": exact.frequency, "gamma": gamma, "method": exact.method,
          "iterations": exact.iterations, "rtol": exact.rtol, "stability": exact.stability}
    hinf = Check.from_margin(
        f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}: ||T_wz||_inf < gamma (Theorem 1, LMI (12))",
        (gamma - exact.value) / gamma, tol, ev)
    return hinf, _grid_check(i, system, exact, prefix)


def _grid_check(i, system, exact, prefix):
    """``hinf-grid``: the grid's best point and one more level test at ``(1 + 100 rtol) value``, both
    as certified lower bounds (:func:`_lower_bound`), must not exceed that certified upper bound."""
    grid = hinf_norm_grid(*system)
    As, Bs, Cs, D, modal = _prepare(*system)
    evaluator = _Evaluator(As, Bs, Cs, D, modal)
    grid_low = _lower_bound(evaluator, grid.frequency)[0]
    upper = exact.value * (1 + _GRID_SLACK * max(exact.rtol, EPS))
    found, found_w = 0.0, math.nan
    if upper > 0 and As.shape[0] and Bs.shape[1] and Cs.shape[0]:
        cand = np.unique(np.concatenate([[0.0], _crossing_frequencies(
            _hamiltonian(As, Bs, Cs, D, upper))]))
        found_w, _ = _best_local_maximum(evaluator, np.concatenate([cand, 0.5 * (cand[:-1] +
                                                                                  cand[1:])]))
        found = _lower_bound(evaluator, found_w)[0]
    if upper > 0:
        margin = (upper - max(grid_low, found)) / upper
    else:
        margin = math.inf if grid.value == 0 else -math.inf
    gev = {"grid": grid.value, "grid_lower_bound": grid_low, "grid_frequency": grid.frequency,
           "exact": exact.value, "certified_upper": upper, "level_test_max": found,
           "level_test_frequency": found_w, "points": grid.iterations}
    return Check.from_margin(
        f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}: grid lower bound <= Hamiltonian "
        "upper bound (self-consistency)", margin, 4 * EPS, gev)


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
        Requested accuracy of :func:`hinf_norm`.

    Returns
    -------
    list of Check
        Family ``hinf``: margin :math:`(\\gamma - \\|T\\|_\\infty)/\\gamma`, tolerance
        ``rtol * norm / gamma`` with the achieved ``rtol`` of :func:`hinf_norm` (whose bracket
        already contains the evaluation error); a loop proved unstable fails, a loop whose
        stability is undecided gives an inconclusive pair (margin NaN).
        Family ``hinf-grid``: margin ``(upper - grid) / upper`` with
        ``upper = (1 + 100 rtol) value`` certified by one more level test; the grid's best point and
        the level test's are certified lower bounds, so it fails only if one of them provably
        exceeds what the Hamiltonian method certified.
    """
    if gamma is None:
        return []
    checks: list[Check] = []
    for i, system in enumerate(closed_loops):
        checks.extend(_vertex_checks(i, tuple(np.asarray(X, float) for X in system), gamma, rtol,
                                     label_prefix))
    return checks
