"""``lmifb analyze design.json|results.json [--json] [--starts N]``: worst-case analysis of a gain.

Equation numbers refer to the paper cited in README.md. The work is :func:`lmifb.analysis.analyze`;
this module prints the table (or one JSON object) and maps the result to an exit code:

* 0 (certified): every quantity has a proved parameter-dependent bound that meets the design's own
  requirement (alpha, r, theta, the printed gamma);
* 1 (not certified): a sampled plant of the box violates a requirement (a counterexample);
* 3 (inconclusive): otherwise (a bound could not be proved, or it does not reach the requirement);
* 2: bad input.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

from lmifb.analysis import Bound, WorstCase, analyze
from lmifb.errors import LmifbError

from ._outcomes import Outcome, exit_code, outcome_of
from ._run import _design_failed, _input_error


def outcome(wc: WorstCase) -> Outcome:
    """The verdict of an analysis (see the module docstring)."""
    if any(b.margin is not None and b.margin < 0 for b in wc.bounds):
        return Outcome.NOT_CERTIFIED
    for b in wc.bounds:
        pd = b.parameter_dependent
        if pd is None:
            return Outcome.INCONCLUSIVE
        if b.spec is not None and (pd > b.spec if b.worst_is_largest else pd < b.spec):
            return Outcome.INCONCLUSIVE
    return Outcome.CERTIFIED


def _fmt(x: float | None, digits: int = 6) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _row(b: Bound) -> str:
    where = ", ".join(f"{k}={v:.6g}" for k, v in b.where.items())
    return (f"{b.quantity:<16} {_fmt(b.sampled):>11} {_fmt(b.quadratic):>11} "
            f"{_fmt(b.parameter_dependent):>11} {_fmt(b.ratio(b.quadratic), 5):>8} "
            f"{_fmt(b.ratio(b.parameter_dependent), 5):>8} {_fmt(b.spec):>9}  {where}")


def table(wc: WorstCase) -> str:
    """The printed report: one row per quantity (sampled, common X, PDLF, ratios, requirement)."""
    head = (f"{'quantity':<16} {'sampled':>11} {'common-X':>11} {'PDLF':>11} {'ratio-X':>8} "
            f"{'ratio-PD':>8} {'required':>9}  worst plant found ({wc.space})")
    lines = [f"worst-case analysis of {wc.name} ({wc.feedback} feedback, {wc.starts} Sobol starts)",
             head] + [_row(b) for b in wc.bounds]
    lines.append("sampled: attained by a plant (hinf: certified lower bound of its norm); common-X, PDLF: "
                 "upper bounds (decay rate: lower bounds) proved by proofs_check.pdlf; ratio = upper/lower")
    return "\n".join(lines)


def run_analyze(args: Any) -> int:
    """Handler of ``lmifb analyze``."""
    try:
        wc = analyze(args.source, starts=args.starts)
    except (OSError, ValueError) as exc:
        if isinstance(exc, LmifbError):
            return _design_failed(args, exc, args.source)
        return _input_error(exc, args.source)
    except LmifbError as exc:
        if outcome_of(exc) is Outcome.BAD_INPUT:
            return _input_error(exc, args.source)
        return _design_failed(args, exc, args.source)
    result = outcome(wc)
    code = exit_code(result)
    if args.json:
        sys.stdout.write(json.dumps({"verdict": result.value, "exit_code": code, **wc.to_json()},
                                    allow_nan=False) + "\n")
    else:
        print(table(wc))
        print(f"verdict: {result.value} (exit {code})")
    return code
