"""The outcomes of a command and their exit codes: the one table, and the one map from exceptions.

Equation numbers refer to the paper cited in README.md. Every command of :mod:`lmifb.cli` ends in one
:class:`Outcome`; :data:`EXIT_CODE` is the only place where an outcome becomes a number, and
:func:`outcome_of` the only place where an exception becomes an outcome. The ``--help`` epilog and the
README's table are this table in words.
"""

from __future__ import annotations

import enum

from lmifb.errors import AssumptionError, DesignFileError, InfeasibleError, LmifbError


class Outcome(enum.Enum):
    """How a command ended; the value is the word printed and written in ``--json`` output."""

    CERTIFIED = "certified"
    NOT_CERTIFIED = "not-certified"
    BAD_INPUT = "bad-input"
    INCONCLUSIVE = "inconclusive"
    WRITE_FAILED = "write-failed"
    INTERRUPTED = "interrupted"
    PIPE_CLOSED = "pipe-closed"


class DeadlineExceeded(BaseException):
    """Raised by the ``--timeout`` alarm; a BaseException so that no ``except Exception`` on the way
    (solver wrappers, the infeasibility diagnosis) can swallow it."""


#: outcome -> (exit code, meaning); the one table.
EXIT_CODE: dict[Outcome, tuple[int, str]] = {
    Outcome.CERTIFIED: (0, "certified (every check passed)"),
    Outcome.NOT_CERTIFIED: (1, "not certified (a check failed, or the LMIs are infeasible)"),
    Outcome.BAD_INPUT: (2, "bad input or usage (invalid JSON, schema violation, refused plant)"),
    Outcome.INCONCLUSIVE: (3, "inconclusive (solver inaccurate/failed, time-out, unresolvable margin)"),
    Outcome.WRITE_FAILED: (4, "outputs could not be written (the verdict is still printed)"),
    Outcome.INTERRUPTED: (130, "interrupted (Ctrl-C or SIGTERM; no partial output is left behind)"),
    Outcome.PIPE_CLOSED: (141, "the reader of stdout went away (e.g. `| head`); stopped quietly"),
}


def exit_code(outcome: Outcome | str) -> int:
    """The exit code of ``outcome`` (an :class:`Outcome` or its word, e.g. a certificate's verdict)."""
    return EXIT_CODE[Outcome(outcome)][0]


def outcome_of(exc: BaseException) -> Outcome:
    """The outcome of a command that stopped with ``exc``.

    Refused input (the design file, the plant's assumptions) is ``BAD_INPUT``; infeasible LMIs are a
    proof that nothing can be certified (``NOT_CERTIFIED``); a solver failure, a time-out or any other
    lmifb error leaves the question open (``INCONCLUSIVE``) -- never ``CERTIFIED``.
    """
    if isinstance(exc, (DesignFileError, AssumptionError)):
        return Outcome.BAD_INPUT
    if isinstance(exc, InfeasibleError):
        return Outcome.NOT_CERTIFIED
    if isinstance(exc, KeyboardInterrupt):
        return Outcome.INTERRUPTED
    if isinstance(exc, (LmifbError, DeadlineExceeded)):
        return Outcome.INCONCLUSIVE
    raise TypeError(f"{type(exc).__name__} is not an outcome of lmifb; it is a bug") from exc


def exit_code_help() -> str:
    """The table as the ``--help`` epilog."""
    rows = [f"  {code:<3} {meaning}" for code, meaning in EXIT_CODE.values()]
    return "exit codes:\n" + "\n".join(rows)
