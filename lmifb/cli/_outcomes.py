"""The outcomes of a command and their exit codes: the one table, and the one map from exceptions.

Equation numbers refer to the paper cited in README.md. Every command of :mod:`lmifb.cli` ends in one
:class:`Outcome`; :data:`EXIT_CODE` is the only place where an outcome becomes a number, and
:func:`outcome_of` the only place where an exception becomes an outcome. The ``--help`` epilog and the
README's table are this table in words.
"""

from __future__ import annotations

import enum
import json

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
    proof that nothing can be certified (``NOT_CERTIFIED``) only when proofs_check verifies their dual
    certificate (:func:`proved_infeasible`); an unproved infeasibility, a solver failure, a time-out or
    any other lmifb error leaves the question open (``INCONCLUSIVE``) -- never ``CERTIFIED``.
    """
    if isinstance(exc, (DesignFileError, AssumptionError)):
        return Outcome.BAD_INPUT
    if isinstance(exc, InfeasibleError):
        return Outcome.NOT_CERTIFIED if proved_infeasible(exc) else Outcome.INCONCLUSIVE
    if isinstance(exc, KeyboardInterrupt):
        return Outcome.INTERRUPTED
    if isinstance(exc, (LmifbError, DeadlineExceeded)):
        return Outcome.INCONCLUSIVE
    raise TypeError(f"{type(exc).__name__} is not an outcome of lmifb; it is a bug") from exc


def proved_infeasible(exc: InfeasibleError) -> bool:
    """``proofs_check.check_infeasibility`` passes every check of the certificate attached to ``exc``
    (its Farkas certificate, proved in exact arithmetic); computed once per exception."""
    cached = getattr(exc, "_proved_by_proofs_check", None)
    if cached is None:
        cert = getattr(exc, "certificate", None)
        cached = False
        if cert:
            import proofs_check

            checks = proofs_check.check_infeasibility(json.loads(json.dumps(cert)))
            cached = bool(checks) and all(c.status is proofs_check.Status.PASS for c in checks)
        exc._proved_by_proofs_check = cached  # type: ignore[attr-defined]
    return bool(cached)


def infeasible_message(exc: InfeasibleError, source: str) -> str:
    """The line printed for an :class:`InfeasibleError`: proved (exit 1) or not (exit 3)."""
    if proved_infeasible(exc):
        return f"{source}: infeasible (proved: dual certificate verified): {exc}"
    return (f"{source}: inconclusive: the solver reported infeasibility, but no dual certificate was "
            f"verified by proofs_check ({exc})")


def exit_code_help() -> str:
    """The table as the ``--help`` epilog."""
    rows = [f"  {code:<3} {meaning}" for code, meaning in EXIT_CODE.values()]
    return "exit codes:\n" + "\n".join(rows)
