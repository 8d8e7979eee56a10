"""Part of :mod:`proofs_check.hinf`: exactly rounded residuals by error-free transformations.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
Dekker's TwoProduct with Veltkamp's splitting and Knuth's TwoSum, summed in a tree with the error
bound of Ogita--Rump--Oishi.
"""

from __future__ import annotations

import numpy as np

from ._hinf_modal import EPS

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
