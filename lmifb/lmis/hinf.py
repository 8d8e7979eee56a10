"""Theorem 1 of the paper (from its ref. [15]): the H-infinity guaranteed cost LMI (12).

Equation numbers refer to the paper cited in README.md. For a vertex ``i``

.. math::

    \\begin{bmatrix} \\mathrm{He}\\{A_i X - B_i M\\} & H_i & X C_i^T - M^T D_i^T \\\\
                     * & -\\mu I & G_i^T \\\\ * & * & -I \\end{bmatrix} \\prec 0,

with ``X = X^T > 0``; then ``K = M X^{-1}`` gives ``||H(s)||_inf < sqrt(mu)`` on the whole polytope.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def hinf_blocks(A: np.ndarray, B: np.ndarray, H: np.ndarray, C: np.ndarray, D: np.ndarray,
                G: np.ndarray, X: Any, M: Any, mu: Any) -> list[list[Any]]:
    """Blocks of LMI (12) for one vertex (numpy or cvxpy ``X``, ``M``, ``mu``)."""
    W = A @ X - B @ M
    p, ny = H.shape[1], C.shape[0]
    return [[W + W.T, H, X @ C.T - M.T @ D.T],                 # Eq. (12), first block row
            [H.T, -mu * np.eye(p), G.T],
            [C @ X - D @ M, G, -np.eye(ny)]]
