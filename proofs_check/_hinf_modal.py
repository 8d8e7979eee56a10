"""Part of :mod:`proofs_check.hinf`: the balanced system and the tri-state stability of its matrix.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
The exact power-of-two balancing, the eigen-decomposition with a rigorous enclosure of the spectrum
(Bauer--Fike in Gershgorin form) and the Lyapunov second opinion.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg

_dgebal = scipy.linalg.lapack.dgebal

EPS = float(np.finfo(float).eps)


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
        self.kappa = (np.inf if self.W is None else     # 1-norms: largest column sums
                      float(np.abs(self.V).sum(axis=0).max() * np.abs(self.W).sum(axis=0).max()))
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
