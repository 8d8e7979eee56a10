"""LMI families, one module each: Theorem 1 (:mod:`.hinf`), Theorem 2 (:mod:`.region`) and the
invariant-ellipsoid input limits (:mod:`.input_limits`, docs/proofs.md "Input limits").

Equation numbers refer to the paper cited in README.md. Every builder of Theorems 1-2 works on numpy
arrays and on cvxpy expressions alike: it returns the nested list of blocks; the caller assembles it with
``np.block`` (to evaluate a solution) or ``cp.bmat`` (to state a constraint).
"""

from .hinf import hinf_blocks
from .input_limits import InputLimitSet, input_limit_set
from .region import alpha_blocks, radius_blocks, theta_blocks

__all__ = ["InputLimitSet", "alpha_blocks", "hinf_blocks", "input_limit_set", "radius_blocks", "theta_blocks"]
