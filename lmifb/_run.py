"""What the command line does: design -> certify (proofs_check) -> render (reports) -> write.

Equation numbers refer to the paper in ``../shared/paper/``. This is the one place that wires the three
packages together; ``lmifb`` proper never imports ``reports``, and ``proofs_check`` never imports
``lmifb``. Heavy modules are imported only on the paths that need them.
"""

from __future__ import annotations

import io
import json
import os
import signal
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import AssumptionError, DesignFileError, InfeasibleError, LmifbError, SolverError

CERTIFIED, NOT_CERTIFIED, BAD_INPUT, INCONCLUSIVE, WRITE_FAILED = 0, 1, 2, 3, 4
_VERDICT_CODE = {"certified": CERTIFIED, "not-certified": NOT_CERTIFIED, "inconclusive": INCONCLUSIVE}


def _log(msg: str) -> None:
    print(msg, file=sys.stderr)


class _Timeout(BaseException):
    """Raised by the --timeout alarm; a BaseException so that no ``except Exception`` on the way
    (solver wrappers, the infeasibility diagnosis) can swallow it."""


@contextmanager
def _deadline(seconds: float | None):  # type: ignore[no-untyped-def]
    """Hard time limit for the whole design step (the solver's own limit covers only its iterations)."""
    if not seconds:
        yield
        return

    def _alarm(signum, frame):  # type: ignore[no-untyped-def]
        raise _Timeout

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _input_error(exc: Exception, source: str) -> int:
    if isinstance(exc, DesignFileError):
        prefix = "" if exc.source else f"{source}: "
        for line in str(exc).splitlines():
            _log(f"{prefix}{line}")
    else:
        _log(f"{source}: {exc}" if not str(exc).startswith(source) else str(exc))
    return BAD_INPUT


def load_and_design(path: str, solver: str | None, timeout: float | None) -> tuple[Any, Any]:
    """``(spec, design)``; raises the lmifb errors (or _Timeout)."""
    from .design_file import load_design
    from .pipeline import design

    spec = load_design(path)
    with _deadline(timeout):
        return spec, design(spec, solver=solver, timeout_s=timeout)


def certify(doc: dict[str, Any]) -> dict[str, Any]:
    """Run proofs_check on the plain document and return the certificate as JSON."""
    import proofs_check

    return proofs_check.verify(json.loads(json.dumps(doc))).to_json()


def simulate_all(doc: dict[str, Any]) -> list[dict[str, Any]] | None:
    scenarios = doc["design"].get("scenarios") or []
    if not scenarios:
        return None
    from .simulate import simulate

    return [run for sc in scenarios for run in simulate(doc, sc)["runs"]]


def controller_mat(doc: dict[str, Any]) -> bytes:
    """controller.mat for MATLAB/Simulink: 2-D float arrays K K1 K2 K3 Ac Bc Cc Dc."""
    import numpy as np
    import scipy.io

    g, c = doc["gain"], doc["controller"]
    arrays = {k: g.get(k) for k in ("K", "K1", "K2", "K3")}
    arrays.update({k: c.get(k) for k in ("Ac", "Bc", "Cc", "Dc")})
    out = {k: np.atleast_2d(np.array(v if v is not None else np.zeros((0, 0)), dtype=float))
           for k, v in arrays.items()}
    buf = io.BytesIO()
    scipy.io.savemat(buf, out)
    return buf.getvalue()


def render_files(doc: dict[str, Any], html: bool, pdf: bool) -> dict[str, bytes]:
    files = {"results.json": (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode(),
             "controller.mat": controller_mat(doc)}
    if html or pdf:
        import reports

        files.update(reports.render_reports(doc, html=html, pdf=pdf))
    return files


def _default_out(name: str) -> Path:
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name).strip(".") or "design"
    return Path("lmifb-out") / safe


def _worst_by_family(cert: dict[str, Any]) -> dict[str, tuple[float | None, str]]:
    worst: dict[str, tuple[float | None, str]] = {}
    for c in cert["checks"]:
        m = c["margin"] if isinstance(c["margin"], (int, float)) else None
        cur = worst.get(c["family"])
        if cur is None or (m is not None and (cur[0] is None or m < cur[0])):
            worst[c["family"]] = (m, c["id"])
    return worst


def summary(doc: dict[str, Any], cert: dict[str, Any], out: Path | None,
            outputs: tuple[str, ...] = ("html", "pdf")) -> str:
    lines = [f"{doc['name']}: {cert['verdict'].upper()}"]
    gamma = (doc.get("lmi") or {}).get("gamma")
    if gamma is not None:
        lines.append(f"  guaranteed H-inf cost gamma = {gamma:.6g} (Theorem 1)")
    for fam, (m, cid) in sorted(_worst_by_family(cert).items()):
        lines.append(f"  {fam:<16} worst margin {m:.3g}  ({cid})" if m is not None else f"  {fam:<16} {cid}")
    for cid in cert["failed"]:
        lines.append(f"  FAILED: {cid}")
    for cid in cert["inconclusive"]:
        lines.append(f"  INCONCLUSIVE: {cid}")
    if out is not None:
        names = ["results.json", "controller.mat"] + [f for f, on in (
            ("report.html", "html" in outputs), ("report.pdf", "pdf" in outputs)) if on]
        lines.append(f"  outputs: {out}/ ({', '.join(names)})")
    return "\n".join(lines)


def _emit_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(payload, allow_nan=False) + "\n")


def run_verify(args: Any) -> int:
    """lmifb-verify: the whole job."""
    source = args.design
    try:
        spec, design = load_and_design(source, args.solver, args.timeout)
    except (DesignFileError, AssumptionError) as exc:
        return _fail(args, _input_error(exc, source), "bad-input", str(exc))
    except InfeasibleError as exc:
        return _fail(args, NOT_CERTIFIED, "not-certified", f"{source}: infeasible: {exc}")
    except SolverError as exc:
        return _fail(args, INCONCLUSIVE, "inconclusive", f"{source}: {exc}")
    except _Timeout:
        return _fail(args, INCONCLUSIVE, "inconclusive",
                     f"{source}: stopped after the --timeout of {args.timeout} s; nothing certified")
    except LmifbError as exc:
        return _fail(args, INCONCLUSIVE, "inconclusive", f"{source}: {exc}")
    doc = design.to_json()
    doc["created"] = _now()
    if not args.no_simulate:
        try:
            doc["simulations"] = simulate_all(doc)
        except DesignFileError as exc:   # a scenario that does not fit the designed loop
            return _fail(args, _input_error(exc, source), "bad-input", str(exc))
    doc["certificate"] = certify(doc)
    return _finish(args, doc, Path(args.out) if args.out else _default_out(spec.name))


def _now() -> str:
    from datetime import UTC, datetime

    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _fail(args: Any, code: int, verdict: str, message: str) -> int:
    if code != BAD_INPUT:
        _log(message)
    if getattr(args, "json", False):
        _emit_json({"verdict": verdict, "exit_code": code, "error": message, "checks": []})
    elif not getattr(args, "quiet", False) or code != BAD_INPUT:
        print(f"{verdict.upper()}: see the message above", file=sys.stderr)
    return code


def _finish(args: Any, doc: dict[str, Any], out: Path) -> int:
    cert = doc["certificate"]
    code = _VERDICT_CODE[cert["verdict"]]
    written: Path | None = out
    try:
        from ._outputs import write_output_folder

        write_output_folder(out, render_files(doc, not args.no_html, not args.no_pdf))
    except OSError as exc:
        _log(f"{out}: cannot write outputs: {exc.strerror or exc}")
        written, code = None, WRITE_FAILED
    if args.json:
        _emit_json({"verdict": cert["verdict"], "exit_code": code, "name": doc["name"],
                    "gamma": (doc.get("lmi") or {}).get("gamma"), "out": None if written is None else str(written),
                    "checks": cert["checks"], "failed": cert["failed"], "inconclusive": cert["inconclusive"]})
    elif args.quiet:
        print(f"{doc['name']}: {cert['verdict']}")
    else:
        print(summary(doc, cert, written, tuple(k for k, off in (("html", args.no_html), ("pdf", args.no_pdf)) if not off)))
    return code


def run_design(args: Any) -> int:
    try:
        spec, design = load_and_design(args.design, args.solver, args.timeout)
    except (DesignFileError, AssumptionError) as exc:
        return _input_error(exc, args.design)
    except InfeasibleError as exc:
        _log(f"{args.design}: infeasible: {exc}")
        return NOT_CERTIFIED
    except (SolverError, _Timeout, LmifbError) as exc:
        _log(f"{args.design}: inconclusive: {exc or 'time-out'}")
        return INCONCLUSIVE
    out = Path(args.out) if args.out else _default_out(spec.name)
    try:
        from ._outputs import write_output_folder

        doc = design.to_json()
        write_output_folder(out, {"results.json": (json.dumps(doc, indent=1) + "\n").encode(),
                                  "controller.mat": controller_mat(doc)})
    except OSError as exc:
        _log(f"{out}: cannot write outputs: {exc.strerror or exc}")
        return WRITE_FAILED
    print(f"{spec.name}: designed (not yet certified); {out}/results.json")
    return 0


def _read_results(path: str) -> dict[str, Any]:
    from .design_file import read_json_file

    doc = read_json_file(path)
    if not isinstance(doc, dict):
        raise DesignFileError([("$", "results.json must be a JSON object")], path)
    return doc


def run_reverify(args: Any) -> int:
    """lmifb verify results.json: proofs_check alone, from the file alone."""
    import proofs_check

    try:
        doc = _read_results(args.results)
        cert = proofs_check.verify(doc).to_json()
    except DesignFileError as exc:
        return _input_error(exc, args.results)
    except proofs_check.ResultFormatError as exc:
        _log(f"{args.results}: {exc}")
        return BAD_INPUT
    code = _VERDICT_CODE[cert["verdict"]]
    if args.json:
        _emit_json({"verdict": cert["verdict"], "exit_code": code, "checks": cert["checks"],
                    "failed": cert["failed"], "inconclusive": cert["inconclusive"]})
    else:
        print(summary(doc, cert, None))
    return code


def run_report(args: Any) -> int:
    try:
        doc = _read_results(args.results)
    except DesignFileError as exc:
        return _input_error(exc, args.results)
    import proofs_check

    try:
        proofs_check.parse_result(doc)          # a malformed document is bad input, not a crash
        if doc.get("certificate") is None:
            doc["certificate"] = certify(doc)
    except proofs_check.ResultFormatError as exc:
        _log(f"{args.results}: {exc}")
        return BAD_INPUT
    out = Path(args.out) if args.out else Path(args.results).parent
    try:
        import reports

        for name, blob in reports.render_reports(doc, html=not args.no_html, pdf=not args.no_pdf).items():
            _atomic_file(out / name, blob)
    except OSError as exc:
        _log(f"{out}: cannot write report: {exc.strerror or exc}")
        return WRITE_FAILED
    print(f"{doc.get('name', '?')}: report written to {out}/")
    return 0


def _atomic_file(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def run_schema(args: Any) -> int:
    from .design_file import schema

    print(json.dumps(schema("result" if args.result else "design"), indent=2))
    return 0


def _examples_dir() -> Path:
    return Path(__file__).resolve().parent / "examples"


def run_example(args: Any) -> int:
    names = sorted(p.stem for p in _examples_dir().glob("*.json"))
    if not args.name:
        print("\n".join(names))
        return 0
    path = _examples_dir() / f"{args.name.removesuffix('.json')}.json"
    if not path.is_file():
        _log(f"unknown example {args.name!r}; available: {', '.join(names)}")
        return BAD_INPUT
    sys.stdout.write(path.read_text())
    return 0


def run_simulate(args: Any) -> int:
    try:
        spec, design = load_and_design(args.design, args.solver, None)
    except (DesignFileError, AssumptionError) as exc:
        return _input_error(exc, args.design)
    except (InfeasibleError, SolverError, LmifbError) as exc:
        _log(f"{args.design}: cannot simulate: {exc}")
        return NOT_CERTIFIED if isinstance(exc, InfeasibleError) else INCONCLUSIVE
    doc = design.to_json()
    sims = simulate_all(doc) or []
    out = Path(args.out) if args.out else _default_out(spec.name)
    try:
        _atomic_file(out / "simulations.json", (json.dumps(sims, allow_nan=False) + "\n").encode())
    except OSError as exc:
        _log(f"{out}: cannot write simulations: {exc.strerror or exc}")
        return WRITE_FAILED
    for run in sims:
        met = run.get("metrics", {})
        print(f"{run.get('name')}: peak |u| = {met.get('peak_u')}, settling time = {met.get('settling_time_s')}")
    print(f"{len(sims)} simulation run(s) written to {out}/simulations.json")
    return 0
