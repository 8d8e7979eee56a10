"""Part of :mod:`proofs_check.hinf`: the Hamiltonian of the level-set test and its near-axis eigenvalues.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import math

import numpy as np

_IMAG_AXIS_RTOL = 1e-6   # loose on purpose: a false candidate only costs one more Newton start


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
