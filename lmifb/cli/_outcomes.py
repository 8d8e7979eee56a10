"""The outcomes of a command and their exit codes: the one table, and the one map from exceptions.

Equation numbers refer to the paper cited in README.md. Every command of :mod:`lmifb.cli` ends in one
:class:`Outcome`; :data:`EXIT_CODE` is the only place where an outcome becomes a number, and
:func:`outcome_of` the only place where an exception becomes an outcome. The ``--help`` epilog and the
README's table are this table in words.
"""

from __future__ import annotations

import enum
import json
from typing import Any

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


def outcome_of(exc: BaseException, design: Any = None) -> Outcome:
    """The outcome of a command that stopped with ``exc`` (on the parsed design file ``design``).

    Refused input (the design file, the plant's assumptions) is ``BAD_INPUT``; infeasible LMIs are a
    proof that nothing can be certified (``NOT_CERTIFIED``) only when proofs_check proves their dual
    certificate for ``design`` itself (:func:`proved_infeasible`); an unproved infeasibility, a solver
    failure, a time-out or any other lmifb error leaves the question open (``INCONCLUSIVE``) -- never
    ``CERTIFIED``.
    """
    if isinstance(exc, (DesignFileError, AssumptionError)):
        return Outcome.BAD_INPUT
    if isinstance(exc, InfeasibleError):
        return Outcome.NOT_CERTIFIED if proved_infeasible(exc, design) else Outcome.INCONCLUSIVE
    if isinstance(exc, KeyboardInterrupt):
        return Outcome.INTERRUPTED
    if isinstance(exc, (LmifbError, DeadlineExceeded)):
        return Outcome.INCONCLUSIVE
    raise TypeError(f"{type(exc).__name__} is not an outcome of lmifb; it is a bug") from exc


def _certificate_proved(exc: InfeasibleError) -> bool:
    """``proofs_check.check_infeasibility`` passes every check of the certificate attached to ``exc``
    (at the vertices it carries; computed once per exception)."""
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


def proved_infeasible(exc: InfeasibleError, design: Any = None) -> bool:
    """The design file ``design`` (parsed) is proved infeasible: its certificate passes
    ``proofs_check.check_infeasibility`` *and* ``proofs_check.infeasible_result`` binds it to ``design``
    -- the document is the design's and its vertices are exactly the design's corners, exact binary64
    numbers (a Farkas certificate proves infeasibility only for the exact data it is checked on).
    Without ``design`` that cannot be decided: ``False``."""
    if design is None or not _certificate_proved(exc):
        return False
    from lmifb.design_file import load_design

    from ._infeasible_doc import certify_infeasible, infeasible_document

    try:
        spec = load_design(design)
    except LmifbError:
        return False
    doc = certify_infeasible(infeasible_document(spec, exc, None), design)
    return bool(doc["certificate"]["verdict"] == "not-certified")


def infeasible_message(exc: BaseException, source: str, verdict: Any = None) -> str:
    """The line printed for an infeasibility, from the certificate ``verdict`` proofs_check gave the
    design's document (a dict; ``None``: not certified yet, so not proved)."""
    if verdict and verdict.get("verdict") == "not-certified":
        return f"{source}: infeasible (proved: dual certificate verified): {exc}"
    exact = next((c for c in (verdict or {}).get("checks") or []
                  if c.get("id") == "infeasibility.exact-corners"), None)
    if exact is not None and exact.get("status") != "pass":
        return (f"{source}: inconclusive: the LMIs at the rounded corner plants are infeasible (dual "
                "certificate verified); the design's corners are not exactly representable, so "
                f"infeasibility of the design itself is not proved ({exc})")
    return (f"{source}: inconclusive: the solver reported infeasibility, but no dual certificate was "
            f"verified by proofs_check ({exc})")


def exit_code_help() -> str:
    """The table as the ``--help`` epilog."""
    rows = [f"  {code:<3} {meaning}" for code, meaning in EXIT_CODE.values()]
    return "exit codes:\n" + "\n".join(rows)
