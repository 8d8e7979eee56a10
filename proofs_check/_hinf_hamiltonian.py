"""Part of :mod:`proofs_check.hinf`: the Hamiltonian of the level-set test and its near-axis eigenvalues.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._hinf_symplectic import hamiltonian_eigenvalues

_dgeev = scipy.linalg.lapack.dgeev
_IMAG_AXIS_RTOL = 1e-6   # loose on purpose: a false candidate only costs one more Newton start
_STRUCTURED_MIN_N = 16   # below this order numpy's dense eigenvalues are faster than MB03XD (measured)


def _hamiltonian_blocks(A, B, C, D, gamma):
    """``(A_f, G, Q)`` of :math:`\\mathcal{H}(\\gamma) = [A_f, G; Q, -A_f^T]` whose imaginary eigenvalues
    :math:`j\\omega` are the frequencies where :math:`\\gamma` is a singular value of
    :math:`G(j\\omega)` (requires :math:`\\gamma > \\sigma_{\\max}(D)`); zeros of
    :math:`\\gamma^2 I - G^\\sim G`."""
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
    return Af, upper, lower


def _hamiltonian(A, B, C, D, gamma):
    """The dense :math:`\\mathcal{H}(\\gamma)` of :func:`_hamiltonian_blocks`."""
    return _dense(*_hamiltonian_blocks(A, B, C, D, gamma))


def _dense(Af, upper, lower):
    n = Af.shape[0]
    Hm = np.empty((2 * n, 2 * n))
    Hm[:n, :n], Hm[:n, n:], Hm[n:, :n], Hm[n:, n:] = Af, upper, lower, -Af.T
    return Hm


def _crossing_frequencies(Hm: np.ndarray) -> np.ndarray:
    """Candidate :math:`\\omega \\ge 0` with :math:`j\\omega` (nearly) an eigenvalue of ``Hm``."""
    norm1 = float(np.abs(Hm).sum(axis=0).max())
    scale = max(norm1, 1e-300)
    lam = None
    if math.isfinite(norm1):        # LAPACK directly (numpy's eigvals, which raises, otherwise)
        wr, wi, _, _, info = _dgeev(Hm, compute_vl=0, compute_vr=0)
        lam = wr + 1j * wi if info == 0 else None
    if lam is None:
        lam = np.linalg.eigvals(Hm)
    near = np.abs(lam.real) <= _IMAG_AXIS_RTOL * scale
    return np.unique(np.abs(lam[near].imag))


def _level_crossings(A, B, C, D, gamma, structured: bool | None = None) -> np.ndarray:
    """:func:`_crossing_frequencies` of :math:`\\mathcal{H}(\\gamma)`, from the structured eigenvalues
    of ``MB03XD`` (:mod:`._hinf_symplectic`; same band, same backward-error assumption) when the order
    is at least ``_STRUCTURED_MIN_N`` and the routine is available, else from the dense ones.
    ``structured`` forces one path (``False``: dense; ``True``: structured where available)."""
    Af, upper, lower = _hamiltonian_blocks(A, B, C, D, gamma)
    if structured is None:
        structured = Af.shape[0] >= _STRUCTURED_MIN_N
    found = hamiltonian_eigenvalues(Af, upper, lower) if structured else None
    if found is None:
        return _crossing_frequencies(_dense(Af, upper, lower))
    lam, norm1 = found
    near = np.abs(lam.real) <= _IMAG_AXIS_RTOL * max(norm1, 1e-300)
    return np.unique(np.abs(lam[near].imag))
