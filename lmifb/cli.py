"""Command line: ``lmifb-verify DESIGN.json`` (the CI gate) and ``lmifb <subcommand>``.

Equation numbers refer to the paper in ``../shared/paper/``. This module only parses arguments and maps
outcomes to exit codes; :mod:`lmifb._run` does the work. Exit codes:

====  ==========================================================================================
0     certified: every proofs_check check passed
1     not certified: a check failed, or the LMIs are infeasible
2     bad input or usage: invalid JSON, schema violation, refused plant (e.g. det(A) = 0 for
      velocity feedback)
3     inconclusive: solver inaccurate or failed, time-out, a margin floating point cannot resolve
4     outputs could not be written (the verdict is still printed)
====  ==========================================================================================
"""

from __future__ import annotations

import argparse
import sys

EXIT_CODES = """exit codes:
  0  certified (every check passed)
  1  not certified (a check failed, or the LMIs are infeasible)
  2  bad input or usage (invalid JSON, schema violation, refused plant)
  3  inconclusive (solver inaccurate/failed, time-out, unresolvable margin)
  4  outputs could not be written (the verdict is still printed)"""

SOLVERS = ["CLARABEL", "SCS", "CVXOPT", "MOSEK"]


def _verify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("design", help="design file (schema lmifb/design/v1)")
    p.add_argument("--out", help="output folder (default lmifb-out/<name>/)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout, logs on stderr")
    p.add_argument("--no-pdf", action="store_true", help="do not write report.pdf")
    p.add_argument("--no-html", action="store_true", help="do not write report.html")
    p.add_argument("--no-simulate", action="store_true", help="skip the design file's simulations")
    p.add_argument("--solver", choices=SOLVERS, help="SDP solver (default: design file, else CLARABEL)")
    p.add_argument("--timeout", type=float, metavar="S", help="stop after S seconds with exit code 3")
    p.add_argument("--quiet", action="store_true", help="print only the verdict line")


def verify_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="lmifb-verify", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Design the robust controller of DESIGN.json (or audit its gain), certify it with "
                    "the independent checker proofs_check, and write results.json, controller.mat, "
                    "report.html and report.pdf.", epilog=EXIT_CODES)
    _verify_arguments(p)
    return p


def main_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lmifb", formatter_class=argparse.RawDescriptionHelpFormatter,
                                description="Robust LMI control of uncertain mechanical systems with "
                                            "position-only or velocity-only feedback.", epilog=EXIT_CODES)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _verify_arguments(sub.add_parser("run", help="same as lmifb-verify"))
    d = sub.add_parser("design", help="synthesize (or audit) and write results.json, without certifying")
    d.add_argument("design")
    d.add_argument("--out")
    d.add_argument("--solver", choices=SOLVERS)
    d.add_argument("--timeout", type=float, metavar="S")
    v = sub.add_parser("verify", help="re-verify an existing results.json with proofs_check only")
    v.add_argument("results")
    v.add_argument("--json", action="store_true")
    r = sub.add_parser("report", help="render report.html / report.pdf from a results.json")
    r.add_argument("results")
    r.add_argument("--out")
    r.add_argument("--no-pdf", action="store_true")
    r.add_argument("--no-html", action="store_true")
    s = sub.add_parser("schema", help="print the JSON Schema of design files (or of results.json)")
    s.add_argument("--result", action="store_true", help="print the results.json schema instead")
    e = sub.add_parser("example", help="write a shipped example design to stdout")
    e.add_argument("name", nargs="?", help="example name (omit to list them)")
    sim = sub.add_parser("simulate", help="run the design file's simulations and write simulations.json")
    sim.add_argument("design")
    sim.add_argument("--out")
    sim.add_argument("--solver", choices=SOLVERS)
    return p


def verify_main(argv: list[str] | None = None) -> int:
    """Entry point of ``lmifb-verify``."""
    args = verify_parser().parse_args(argv)
    from ._run import run_verify

    return _guarded(run_verify, args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``lmifb``."""
    args = main_parser().parse_args(argv)
    from . import _run

    handler = {"run": _run.run_verify, "design": _run.run_design, "verify": _run.run_reverify,
               "report": _run.run_report, "schema": _run.run_schema, "example": _run.run_example,
               "simulate": _run.run_simulate}[args.command]
    return _guarded(handler, args)


def _guarded(handler, args: argparse.Namespace) -> int:  # type: ignore[no-untyped-def]
    import signal

    def _term(signum, frame):  # type: ignore[no-untyped-def]
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    try:
        return int(handler(args))
    except KeyboardInterrupt:
        print("interrupted: no partial output was left behind", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug must still end with a verdict, not a traceback
        return _internal_error(args, exc)


def _internal_error(args: argparse.Namespace, exc: Exception) -> int:
    """Exit 3 (nothing was certified) with a one-line message; LMIFB_DEBUG=1 shows the traceback."""
    import json
    import os
    import traceback

    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" at {os.path.basename(where.filename)}:{where.lineno}" if where else ""
    message = (f"internal error{at}: {type(exc).__name__}: {exc} -- this is a bug in lmifb, "
               f"nothing was certified (set LMIFB_DEBUG=1 for the traceback)")
    if os.environ.get("LMIFB_DEBUG"):
        traceback.print_exception(exc, file=sys.stderr)
    print(message, file=sys.stderr)
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps({"verdict": "inconclusive", "exit_code": 3, "error": message,
                                     "checks": []}) + "\n")
    return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
