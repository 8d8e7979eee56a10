"""One call from a spec to a design: synthesis, or audit of a given gain.

Equation numbers refer to the paper cited in README.md.
"""

from __future__ import annotations

from .result import Design
from .spec import DesignSpec
from .synthesis import audit, synthesize


def design(spec: DesignSpec, *, solver: str | None = None, timeout_s: float | None = None) -> Design:
    """``audit(spec)`` when the design file carries a gain, otherwise ``synthesize(spec)``."""
    if spec.gain is not None:
        return audit(spec)
    return synthesize(spec, solver=solver, timeout_s=timeout_s)
