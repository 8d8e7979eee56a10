"""Part of :mod:`proofs_check.hinf`: :math:`\\bar\\sigma(G(j\\omega))` for the search and with a rigorous bound.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._hinf_exact_sum import _exact_residual, _Rows
from ._hinf_modal import EPS, _Modal

_zgetrf, _zgetrs = scipy.linalg.lapack.zgetrf, scipy.linalg.lapack.zgetrs
_zgesdd, _dgesdd = scipy.linalg.lapack.zgesdd, scipy.linalg.lapack.dgesdd
_EPS_LD = float(np.finfo(np.longdouble).eps)   # 2^-63 on x86 (80-bit), EPS where longdouble is double
_MODAL_KAPPA_MAX = 1e8   # above this eigenvector condition the modal form is not used for Newton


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
        self.sigma_d = _norm2(D)
        # Relative error of the modal form near the least damped resonance, to first order: the
        # eigenvalues are off by about eps ||A|| kappa, which the peak feels divided by |Re lambda|.
        self.modal_error = math.inf
        if self.modal_ok and self.n and modal.W is not None:
            aV, aW = np.abs(modal.V), np.abs(modal.W)
            kappa_i = np.sqrt((aV * aV).sum(axis=0) * (aW * aW).sum(axis=1))
            with np.errstate(divide="ignore"):
                self.modal_error = float(10 * EPS * math.sqrt((A * A).sum())
                                         * np.max(kappa_i / np.abs(self.lam.real)))
        self.vector = min(B.shape[1], C.shape[0]) == 1
        self.D_flat = D.reshape(1, -1)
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
        self._lu: tuple[float, tuple] | None = None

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
            G = self.D_flat + (1.0 / (1j * w[:, None] - self.lam[None, :])) @ self.res
            if self.vector:
                return np.sum(G.real ** 2 + G.imag ** 2, axis=1)
            G = G.reshape((w.size,) + self.D.shape)
        else:
            G = self._g(w)[0]
        return np.linalg.svd(G, compute_uv=False)[:, 0] ** 2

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
        """:math:`f = \\bar\\sigma^2` and its first two derivatives in :math:`\\omega` at ``w``."""
        if not self.modal_ok:
            return self._f_from(w, *self._g(w))
        k = w.size
        r = 1.0 / (1j * w[:, None] - self.lam[None, :])
        r2 = r * r
        # one product for G - D, its derivative times j and half its second derivative times -1
        P = np.concatenate((r, r2, r2 * r)) @ self.res
        g, q, t = P[:k] + self.D_flat, P[k:2 * k], P[2 * k:]
        if self.vector:     # G' = -j q and G'' = -2 t: Re(conj(g) G') = Im(conj(g) q)
            gc = g.conj()
            f = (g.real * g.real + g.imag * g.imag).sum(axis=1)
            f1 = 2.0 * (gc * q).imag.sum(axis=1)
            f2 = 2.0 * ((q.real * q.real + q.imag * q.imag).sum(axis=1) - 2.0 * (gc * t).real.sum(axis=1))
            return f, f1, f2
        shape = (k,) + self.D.shape
        return self._f_from(w, g.reshape(shape), (-1j * q).reshape(shape), (-2.0 * t).reshape(shape))

    def _f_from(self, w, G, G1, G2):
        if self.vector:
            g, g1, g2 = G.reshape(w.size, -1), G1.reshape(w.size, -1), G2.reshape(w.size, -1)
            f = np.sum(np.abs(g) ** 2, axis=1)
            f1 = 2.0 * np.sum((g.conj() * g1).real, axis=1)
            f2 = 2.0 * np.sum(np.abs(g1) ** 2 + (g.conj() * g2).real, axis=1)
            return f, f1, f2
        if G.shape[1] < G.shape[2]:     # work with the smaller Gram matrix G G^H
            G, G1, G2 = (np.conj(np.swapaxes(X, 1, 2)) for X in (G, G1, G2))
        # f = largest eigenvalue of G^H G with eigenvector u; with M1 = G1^H G + G^H G1 and
        # M2 = G2^H G + G^H G2 + 2 G1^H G1: f' = u^H M1 u, f'' = u^H M2 u + 2 sum_l |u_l^H M1 u|^2 / gap_l
        # (perturbation theory of a simple eigenvalue), every term through v_i = G_i u.
        GH = np.conj(np.swapaxes(G, 1, 2))
        ev, U = np.linalg.eigh(GH @ G)
        f = ev[:, -1]
        v, v1, v2 = np.stack((G, G1, G2)) @ U[:, :, -1:]         # (k, rows, 1) each
        f1 = 2.0 * (v1.conj() * v).real.sum(axis=(1, 2))
        f2 = 2.0 * ((v2.conj() * v).real + (v1.real * v1.real + v1.imag * v1.imag)).sum(axis=(1, 2))
        # u_l^H M1 u for the other eigenvectors u_l: U^H (G1^H v + G^H v1), all but the last entry
        cross = (np.conj(np.swapaxes(U, 1, 2)) @ (np.conj(np.swapaxes(G1, 1, 2)) @ v + GH @ v1))
        cross = cross[:, :-1, 0]
        gap = f[:, None] - ev[:, :-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = (cross.real * cross.real + cross.imag * cross.imag) / gap
        return f, f1, f2 + 2.0 * np.where(gap > 0, terms, 0.0).sum(axis=1)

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

    def _factor(self, wk: float):
        """``(M, lu, piv, info)`` for :math:`M = j\\omega I - A`; the factors of the last frequency are
        kept, so that the polishing Newton step and the bound at the same point share one LU."""
        if self._lu is not None and self._lu[0] == wk:
            return self._lu[1]
        M = -self.A.astype(complex)
        M.flat[:: self.n + 1] += 1j * wk
        lu, piv, info = _zgetrf(M)
        self._lu = (wk, (M, lu, piv, info))
        return M, lu, piv, info

    def direct(self, wk: float) -> tuple[float, float, float]:
        """:math:`f = \\bar\\sigma^2` at ``wk`` from the direct LU (double precision, no bound: the
        search only), the Newton step on it and the gain :math:`f'^2 / (2 |f''|)` it predicts (step NaN
        and gain infinite where :math:`f` is not concave)."""
        _, lu, piv, info = self._factor(wk)
        if info != 0:
            return math.nan, math.nan, math.nan
        X = _zgetrs(lu, piv, self.Bc)[0]
        X2 = _zgetrs(lu, piv, X)[0]
        X3 = _zgetrs(lu, piv, X2)[0]
        f, f1, f2 = self._f_from(np.array([wk]), (self.D + self.C @ X)[None],
                                 (-1j * (self.C @ X2))[None], (-2.0 * (self.C @ X3))[None])
        if not np.isfinite(f[0]):
            return math.nan, math.nan, math.nan
        if not f2[0] < 0:
            return float(f[0]), math.nan, math.inf
        return float(f[0]), float(-f1[0] / f2[0]), float(f1[0] ** 2 / (-2.0 * f2[0]))

    def _accurate_one(self, wk: float, want: float = 0.0) -> tuple[float, float]:
        """One frequency; the residuals in ``longdouble``, or (when that bound exceeds ``want``)
        exactly rounded by error-free transformations (:func:`_exact_residual`)."""
        ld = np.clongdouble
        M, lu, piv, info = self._factor(wk)
        if info != 0:
            return math.nan, math.inf
        X = _zgetrs(lu, piv, self.Bc)[0]
        Z = _zgetrs(lu, piv, self.CH, trans=2)[0]
        if not (np.isfinite(X).all() and np.isfinite(Z).all()):
            return math.nan, math.inf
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
        sk = _norm2(G)
        if not sk > 0 or not math.isfinite(sk):
            return sk, math.inf
        return sk, float(np.sqrt((dG * dG).sum())) / sk + 8 * EPS


def _norm2(G: np.ndarray) -> float:
    """Largest singular value of a small matrix (LAPACK ``gesdd`` without vectors, as
    ``numpy.linalg.norm(G, 2)`` computes it, without its overhead); 0 for an empty one."""
    if G.size == 0 or not G.any():
        return 0.0
    if min(G.shape) == 1:
        return float(np.sqrt((G.real * G.real + G.imag * G.imag).sum()))
    if not np.isfinite(G).all():
        return math.nan
    s, info = (_zgesdd if np.iscomplexobj(G) else _dgesdd)(G, compute_uv=0)[1::2]
    return float(s[0]) if info == 0 else float(np.linalg.norm(G, 2))
