"""The parsers and the two entry points: ``lmifb-verify DESIGN.json`` (the CI gate) and ``lmifb COMMAND``.

Equation numbers refer to the paper cited in README.md. This module parses arguments, dispatches to
:mod:`lmifb.cli._run` (which does the work) and turns what escapes into an outcome; the exit codes are
the table of :mod:`lmifb.cli._outcomes`.
"""

from __future__ import annotations

import argparse
import atexit
import gc
import importlib
import json
import os
import signal
import sys
import traceback
from collections.abc import Callable
from typing import Any

from ._outcomes import Outcome, exit_code, exit_code_help
from ._solvers import installed_solvers, unavailable


def _solver_name(value: str) -> str:
    """``--solver``: a known solver that is installed; otherwise a usage error (exit 2) that says how
    to install it."""
    name = value.upper()
    problem = unavailable(name)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return name


def _solver_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--solver", type=_solver_name, metavar="NAME",
                   help=f"SDP solver: {', '.join(installed_solvers())} (the ones installed here; "
                        "default: the design file's, else CLARABEL)")


def _verify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("design", help="design file (schema lmifb/design/v1)")
    p.add_argument("--out", help="output folder (default lmifb-out/<name>/)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout, logs on stderr")
    p.add_argument("--no-pdf", action="store_true", help="do not write report.pdf")
    p.add_argument("--no-html", action="store_true", help="do not write report.html")
    p.add_argument("--no-simulate", action="store_true", help="skip the design file's simulations")
    _solver_argument(p)
    p.add_argument("--timeout", type=float, metavar="S", help="stop after S seconds with exit code 3")
    p.add_argument("--quiet", action="store_true", help="print only the verdict line")


def verify_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="lmifb-verify", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Design the robust controller of DESIGN.json (or audit its gain), certify it with "
                    "the independent checker proofs_check, and write results.json, controller.mat, "
                    "report.html and report.pdf.", epilog=exit_code_help())
    _verify_arguments(p)
    return p


def main_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lmifb", formatter_class=argparse.RawDescriptionHelpFormatter,
                                description="Robust LMI control of uncertain mechanical systems with "
                                            "position-only or velocity-only feedback.", epilog=exit_code_help())
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _verify_arguments(sub.add_parser("run", help="same as lmifb-verify"))
    d = sub.add_parser("design", help="synthesize (or audit) and write results.json, without certifying")
    d.add_argument("design")
    d.add_argument("--out")
    _solver_argument(d)
    d.add_argument("--timeout", type=float, metavar="S")
    v = sub.add_parser("verify", help="re-verify an existing results.json with proofs_check only")
    v.add_argument("results")
    v.add_argument("--json", action="store_true")
    v.add_argument("--design", metavar="DESIGN.json",
                   help="the design file the results claim to come from: the scope is derived from "
                        "its expressions and the stored sha256 of the design must match")
    r = sub.add_parser("report", help="re-verify a results.json and render report.html / report.pdf")
    r.add_argument("results")
    r.add_argument("--stored", action="store_true",
                   help="render the stored certificate without re-verifying it (shown as such)")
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
    _solver_argument(sim)
    an = sub.add_parser("analyze", help="worst-case analysis of the gain: sampled worst plant, common-X "
                                        "and parameter-dependent certified bounds")
    an.add_argument("source", metavar="design.json|results.json")
    an.add_argument("--json", action="store_true")
    an.add_argument("--starts", type=int, default=32, metavar="N", help="Sobol starts (default 32)")
    _sweep_arguments(sub.add_parser(
        "sweep", help="trade-off sweep: every point designed and certified (sweep.json, sweep.html)",
        description="Design and certify one design file over a grid of regions, feedback kinds and "
                    "uncertainty widths. Ranges are a:b:n (n points, ends included) or lists a,b,c. "
                    "Exit 0 when every point has a definite outcome (certified or refused), 3 when a "
                    "point is inconclusive or was lost, 2 on bad usage, 4 when the outputs cannot be "
                    "written."))
    return p


def _sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("design")
    p.add_argument("--alpha", metavar="A:B:N", help="decay rates alpha of the region")
    p.add_argument("--radius", metavar="A:B:N", help="disk radii r of the region")
    p.add_argument("--theta", metavar="A:B:N", help="sector half-angles theta (degrees)")
    p.add_argument("--feedback", metavar="KINDS", help="comma-separated: position,velocity,state")
    p.add_argument("--scale-uncertainty", metavar="A:B:N",
                   help="scale every parameter interval about its centre by these factors")
    p.add_argument("--bisect-uncertainty", action="store_true",
                   help="for every combination of the other axes, the largest certified scale")
    p.add_argument("--bisect-max", type=float, default=4.0, metavar="S",
                   help="upper end of the bisection on the scale (default 4)")
    p.add_argument("--bisect-steps", type=int, default=6, metavar="N", help="bisection steps (default 6)")
    p.add_argument("--simulate", action="store_true", help="run the design's simulations at every point "
                   "(peak input per point)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                   help="local worker processes (1: sequential; default: the number of CPUs)")
    p.add_argument("--dask", metavar="ADDRESS", help="run the points on a Dask distributed cluster at "
                   "ADDRESS ('local' starts a LocalCluster with 2 workers); needs lmifb[dask]")
    p.add_argument("--out", help="output folder (default lmifb-out/<design>-sweep)")
    p.add_argument("--no-html", action="store_true", help="do not write sweep.html")
    p.add_argument("--json", action="store_true", help="one JSON line on stdout")
    p.add_argument("--quiet", action="store_true")


def verify_main(argv: list[str] | None = None) -> int:
    """Entry point of ``lmifb-verify``."""
    args = verify_parser().parse_args(argv)
    from ._run import run_verify

    return _guarded(run_verify, args)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``lmifb``."""
    args = main_parser().parse_args(argv)
    module, name = _HANDLERS[args.command]
    # only the command's own module is imported: `lmifb schema` needs neither the worst-case analysis
    # (scipy.optimize, scipy.stats) nor the sweep machinery
    handler = getattr(importlib.import_module(f"lmifb.cli.{module}"), name)
    return _guarded(handler, args)


#: ``lmifb COMMAND`` -> (module of lmifb.cli, function)
_HANDLERS = {"run": ("_run", "run_verify"), "design": ("_run", "run_design"),
             "verify": ("_run", "run_reverify"), "report": ("_run", "run_report"),
             "schema": ("_run", "run_schema"), "example": ("_run", "run_example"),
             "simulate": ("_run", "run_simulate"), "analyze": ("_analyze", "run_analyze"),
             "sweep": ("_sweep", "run_sweep")}


#: Collection thresholds of the console scripts' processes (Python's defaults are 700, 10, 10). One run
#: holds a large, long-lived heap -- cvxpy, scipy and matplotlib, and simulation traces of 10^5-10^6
#: numbers in lists -- that the default thresholds traverse again and again: 0.4-0.5 s of a verify run
#: (hundreds of young and four full collections, measured). With these, a few young collections and
#: no full one in a verify run (0.15-0.2 s), while a long sweep still collects its cycles: the oldest
#: generation is examined every 50_000 * 20 * 10 = 10^7 net allocations.
CLI_GC_THRESHOLDS = (50_000, 20, 10)


def verify_entry() -> None:
    """The ``lmifb-verify`` console script: :func:`verify_main` under :data:`CLI_GC_THRESHOLDS`, then
    :func:`exit_now`."""
    gc.set_threshold(*CLI_GC_THRESHOLDS)
    exit_now(verify_main())


def main_entry() -> None:
    """The ``lmifb`` console script: :func:`main` under :data:`CLI_GC_THRESHOLDS`, then
    :func:`exit_now`."""
    gc.set_threshold(*CLI_GC_THRESHOLDS)
    exit_now(main())


def exit_now(code: int) -> None:
    """End the process with ``code`` once the command's work is done: stdout and stderr flushed, the
    ``atexit`` handlers run (logging, multiprocessing, dask, coverage), then ``os._exit`` -- without
    the interpreter's teardown of every imported module, which after cvxpy, scipy and matplotlib
    takes about half a second and writes nothing. Every output file is closed by then (the writer
    renames complete files into place). With another thread still alive (a dask cluster's), the
    normal exit runs instead, so that the interpreter joins it."""
    import threading

    if threading.active_count() > 1:
        sys.exit(code)
    try:
        sys.stdout.flush()
    except (BrokenPipeError, ValueError):      # the reader went away: as _pipe_closed does
        code = _pipe_closed() if code == 0 else code
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):     # what an exit handler printed
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def _guarded(handler: Callable[[Any], int], args: argparse.Namespace) -> int:
    def _term(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _term)
    try:
        code = int(handler(args))
        sys.stdout.flush()          # a closed pipe shows here, not in the interpreter's last flush
        return code
    except BrokenPipeError:
        return _pipe_closed()
    except KeyboardInterrupt:
        print("interrupted: no partial output was left behind", file=sys.stderr)
        return exit_code(Outcome.INTERRUPTED)
    except Exception as exc:  # noqa: BLE001 - a bug must still end with a verdict, not a traceback
        return _internal_error(args, exc)


def _pipe_closed() -> int:
    """The reader of stdout went away (``lmifb schema | head``): stop quietly, as Unix tools do."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())   # what is still buffered must not fail again at exit
        os.close(devnull)
    except (OSError, ValueError):               # stdout is not a file (tests capture it): nothing to do
        pass
    return exit_code(Outcome.PIPE_CLOSED)


def _internal_error(args: argparse.Namespace, exc: Exception) -> int:
    """Exit 3 (nothing was certified) with a one-line message; LMIFB_DEBUG=1 shows the traceback."""
    where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" at {os.path.basename(where.filename)}:{where.lineno}" if where else ""
    message = (f"internal error{at}: {type(exc).__name__}: {exc} -- this is a bug in lmifb, "
               f"nothing was certified (set LMIFB_DEBUG=1 for the traceback)")
    if os.environ.get("LMIFB_DEBUG"):
        traceback.print_exception(exc, file=sys.stderr)
    print(message, file=sys.stderr)
    code = exit_code(Outcome.INCONCLUSIVE)
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps({"verdict": Outcome.INCONCLUSIVE.value, "exit_code": code,
                                     "error": message, "checks": []}) + "\n")
    return code
