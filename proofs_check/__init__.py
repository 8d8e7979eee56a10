"""proofs_check: independent verifier of lmifb results (never imports lmifb).

Equation numbers refer to the paper in ``../shared/paper/``. Entry points: :func:`verify` and
:func:`verify_file`, returning a :class:`Certificate` of :class:`Check` results.
"""

from ._check import Certificate, Check, Status, Verdict
from ._data import ResultData, ResultFormatError, parse_result
from .augment import closed_loop
from .hinf import HinfNorm, hinf_norm
from .infeasibility import check_infeasibility
from .scope import Scope, canonical_sha256, derive_scope
from .verify import verify, verify_file

__all__ = [
    "Certificate",
    "Check",
    "HinfNorm",
    "ResultData",
    "ResultFormatError",
    "Scope",
    "Status",
    "Verdict",
    "canonical_sha256",
    "check_infeasibility",
    "closed_loop",
    "derive_scope",
    "hinf_norm",
    "parse_result",
    "verify",
    "verify_file",
]
