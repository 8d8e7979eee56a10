"""LMI families of the paper, one module each: Theorem 1 (:mod:`.hinf`) and Theorem 2 (:mod:`.region`).

Equation numbers refer to the paper cited in README.md. Every builder works on numpy arrays and on
cvxpy expressions alike: it returns the nested list of blocks; the caller assembles it with ``np.block``
(to evaluate a solution) or ``cp.bmat`` (to state a constraint).
"""

from .hinf import hinf_blocks
from .region import alpha_blocks, radius_blocks, theta_blocks

__all__ = ["alpha_blocks", "hinf_blocks", "radius_blocks", "theta_blocks"]
