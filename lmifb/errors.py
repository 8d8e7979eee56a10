"""Exceptions raised by lmifb.

Equation numbers in lmifb refer to the paper cited in README.md.

Hierarchy::

    LmifbError                      root of everything lmifb raises on purpose
    ├── DesignFileError(ValueError) a design.json (or Python input) is malformed; carries ``problems``,
    │                               a list of (json_path, message) pairs, all of them
    ├── AssumptionError(ValueError) the plant violates an assumption of the method: kinematic structure
    │                               d' = S v + E w, controllability (PBH), det(A) != 0 for velocity
    │                               feedback (Theorem 4, Remark 3), invertible K3
    ├── InfeasibleError             the LMIs have no solution; ``culprit`` names the likely constraint family,
    │                               ``certificate`` the dual (Farkas) certificate that proves it (plain JSON)
    └── SolverError                 the solver failed or its answer is not trustworthy (inaccurate, error,
                                    time-out); ``status`` holds the solver status
"""

from __future__ import annotations


class LmifbError(Exception):
    """Root of all lmifb errors."""


class DesignFileError(LmifbError, ValueError):
    """Invalid design input. ``problems`` lists every ``(path, message)`` found."""

    def __init__(self, problems: list[tuple[str, str]], source: str | None = None) -> None:
        self.problems = list(problems)
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__("\n".join(f"{prefix}{path}: {msg}" for path, msg in self.problems))


class AssumptionError(LmifbError, ValueError):
    """The plant or gain violates an assumption of the paper's method."""


class InfeasibleError(LmifbError):
    """The LMI problem is infeasible (or reported so by the solver)."""

    def __init__(self, message: str, culprit: str | None = None, status: str | None = None,
                 certificate: dict | None = None) -> None:
        self.culprit = culprit
        self.status = status
        self.certificate = certificate
        super().__init__(message)


class SolverError(LmifbError):
    """The solver raised, timed out, or returned an answer that is not a usable optimum."""

    def __init__(self, message: str, status: str | None = None) -> None:
        self.status = status
        super().__init__(message)
