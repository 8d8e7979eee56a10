"""Theorem 2 of the paper (from its ref. [13], Chilali-Gahinet): D-stability in S(alpha, r, theta).

Equation numbers refer to the paper cited in README.md. With ``W = A_i X - B_i M``:

.. math::

    \\mathrm{He}\\{W\\} + 2\\alpha X \\prec 0 \\quad (14), \\qquad
    \\begin{bmatrix} -rX & W \\\\ * & -rX \\end{bmatrix} \\prec 0 \\quad (15), \\qquad
    \\begin{bmatrix} \\sin\\theta\\,\\mathrm{He}\\{W\\} & \\cos\\theta\\,(W - W^T) \\\\
                     * & \\sin\\theta\\,\\mathrm{He}\\{W\\} \\end{bmatrix} \\prec 0 \\quad (16).

The ``*`` of (16) is the transpose of the upper-right block, ``cos(theta) (W^T - W)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def alpha_blocks(A: np.ndarray, B: np.ndarray, X: Any, M: Any, alpha: Any) -> list[list[Any]]:
    """LMI (14): decay rate ``Re(s) < -alpha``."""
    W = A @ X - B @ M
    return [[W + W.T + 2 * alpha * X]]                          # Eq. (14)


def radius_blocks(A: np.ndarray, B: np.ndarray, X: Any, M: Any, radius: Any) -> list[list[Any]]:
    """LMI (15): eigenvalues in the disk ``|s| < r``."""
    W = A @ X - B @ M
    return [[-radius * X, W], [W.T, -radius * X]]               # Eq. (15)


def theta_blocks(A: np.ndarray, B: np.ndarray, X: Any, M: Any, sin_t: Any, cos_t: Any
                 ) -> list[list[Any]]:
    """LMI (16): conic sector ``|Im s| < -Re(s) tan(theta)`` (damping ``zeta > cos(theta)``)."""
    W = A @ X - B @ M
    S = W + W.T
    return [[sin_t * S, cos_t * (W - W.T)], [cos_t * (W.T - W), sin_t * S]]   # Eq. (16)
