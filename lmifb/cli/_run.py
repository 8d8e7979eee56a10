"""What the command line does: design -> simulate -> certify (proofs_check) -> render (reports) -> write.

Equation numbers refer to the paper cited in README.md. This is the one place that wires the three
packages together; the design core never imports ``reports``, and ``proofs_check`` never imports
``lmifb``. Every command ends in an :class:`~lmifb.cli._outcomes.Outcome`; every file goes through
:mod:`lmifb.cli._outputs`. Heavy modules are imported only on the paths that need them.
"""

from __future__ import annotations

import json
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from lmifb.design_file import load_design, read_json_file, schema
from lmifb.errors import DesignFileError, InfeasibleError, LmifbError
from lmifb.pipeline import design as design_or_audit

from . import _infeasible, _infeasible_doc
from ._matfile import controller_mat
from ._outcomes import DeadlineExceeded, Outcome, exit_code, infeasible_message, outcome_of
from ._outputs import MANIFEST, write_file_atomically, write_output_folder
from ._progress import Progress
from ._render_worker import RenderWorker, as_written
from ._solvers import unavailable
from ._traces import TRACES_FILE, split_traces

_DESIGN_FAILURES = (LmifbError, DeadlineExceeded)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr)


@contextmanager
def _deadline(seconds: float | None) -> Iterator[None]:
    """Hard time limit for the whole design step (the solver's own limit covers only its iterations)."""
    if not seconds:
        yield
        return

    def _alarm(signum: int, frame: object) -> None:
        raise DeadlineExceeded

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _input_error(exc: BaseException, source: str) -> int:
    """Log refused input, one line per problem, each starting with the file name."""
    if isinstance(exc, DesignFileError):
        prefix = "" if exc.source else f"{source}: "
        for line in str(exc).splitlines():
            _log(f"{prefix}{line}")
    else:
        _log(f"{source}: {exc}" if not str(exc).startswith(source) else str(exc))
    return exit_code(Outcome.BAD_INPUT)


def _failure_message(exc: BaseException, source: str, timeout: float | None) -> str:
    if isinstance(exc, InfeasibleError):
        return infeasible_message(exc, source)
    if isinstance(exc, DeadlineExceeded):
        return f"{source}: stopped after the --timeout of {timeout} s; nothing certified"
    return str(exc) if isinstance(exc, DesignFileError) else f"{source}: {exc}"


def _design_failed(args: Any, exc: BaseException, source: str) -> int:
    """The one way a command ends when the design step (or a scenario) raised ``exc``."""
    outcome = outcome_of(exc)
    if outcome is Outcome.BAD_INPUT:
        _input_error(exc, source)
    return _fail(args, outcome, _failure_message(exc, source, getattr(args, "timeout", None)))


def load_and_design(path: str, solver: str | None, timeout: float | None) -> tuple[Any, Any]:
    """``(spec, design)``; raises the lmifb errors (or DeadlineExceeded).

    ``solver`` (``--solver``) was checked by the parser; the design file's ``solver.name`` is checked
    here, before any work: a solver that is not installed is bad input, not an inconclusive solve.
    """
    spec = load_design(path)
    if spec.plant.positions_inferred:
        _log(f"{path}: note: positions not given: inferred q = {spec.plant.q} from n = {spec.plant.n} states "
             f"(the first {spec.plant.q} are positions d); set plant.positions to say so")
    problem = None if solver or spec.gain is not None else unavailable(spec.solver.name)
    if problem:
        raise DesignFileError([("$.solver.name", problem)], path)
    with _deadline(timeout):
        return spec, design_or_audit(spec, solver=solver, timeout_s=timeout)


def certify(doc: dict[str, Any], design: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run proofs_check on the plain document (and the design file it was made from, whose own
    expressions then define the scope) and return the certificate as JSON."""
    import proofs_check

    return proofs_check.verify(json.loads(json.dumps(doc)), design=design).to_json()


def simulate_all(doc: dict[str, Any], progress: Progress | None = None) -> list[dict[str, Any]] | None:
    scenarios = doc["design"].get("scenarios") or []
    if not scenarios:
        return None
    from lmifb.simulation import simulate

    runs = []
    for k, sc in enumerate(scenarios):
        if progress is not None:
            progress.update(f"simulating {k + 1}/{len(scenarios)}: {sc.get('name')}")
        runs += simulate(doc, sc)["runs"]
    return runs


def render_files(doc: dict[str, Any], html: bool, pdf: bool,
                 worker: RenderWorker | None = None) -> dict[str, bytes]:
    """Every file of an output folder; the simulation traces go to simulations.npz, not results.json.
    The reports come from ``worker`` when it has them (:mod:`lmifb.cli._render_worker`), else from here."""
    slim, traces = split_traces(doc)
    files = {"results.json": (json.dumps(slim, indent=1, allow_nan=False) + "\n").encode(),
             "controller.mat": controller_mat(doc)}
    if traces is not None:
        files[TRACES_FILE] = traces
    if html or pdf:
        rendered = worker.render(doc, html, pdf) if worker is not None else None
        if rendered is None:
            import reports

            rendered = reports.render_reports(as_written(doc), html=html, pdf=pdf)
        files.update(rendered)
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
    if cert.get("scope"):
        lines.append(f"  scope: {cert['scope'].split('. ')[0].rstrip('.')}")
    gamma = (doc.get("lmi") or {}).get("gamma")
    if gamma is not None:
        proved = cert["verdict"] == "certified"
        lines.append(f"  {'guaranteed' if proved else 'claimed (NOT proved)'} H-inf cost gamma = "
                     f"{gamma:.6g} (Theorem 1)")
    import reports  # lazily, like the renderers below
    if (floor := reports.structural_floor(doc)) is not None:
        lines.append(f"  structural floor gamma >= {floor:.6g} (velocity feedback: open-loop DC gain)")
    lines += _conditioning_line(doc) + _limit_lines(doc, cert)
    for fam, (m, cid) in sorted(_worst_by_family(cert).items()):
        lines.append(f"  {fam:<16} worst margin {m:.3g}  ({cid})" if m is not None else f"  {fam:<16} {cid}")
    for cid in cert["failed"]:
        lines.append(f"  FAILED: {cid}")
    for cid in cert["inconclusive"]:
        lines.append(f"  INCONCLUSIVE: {cid}")
    lines += _hint_lines(doc, cert)
    if out is not None:
        names = ["results.json", "controller.mat"] + ([TRACES_FILE] if doc.get("simulations") else []) + [f for f, on in (
            ("report.html", "html" in outputs), ("report.pdf", "pdf" in outputs)) if on]
        lines.append(f"  outputs: {out}/ ({', '.join(names)})")
    return "\n".join(lines)


def _hint_lines(doc: dict[str, Any], cert: dict[str, Any]) -> list[str]:
    """What to try when the realized loop's comparison with the design loop could not be decided for
    its conditioning (proofs_check says so in the check's ``reason``): a smaller gain, if the design
    did not already ask for the smallest."""
    undecided = [c for c in cert.get("checks", []) if c.get("id") in cert.get("inconclusive", [])
                 and str(c.get("id", "")).startswith("equivalence.")
                 and "ill-conditioned" in str((c.get("evidence") or {}).get("reason", ""))]
    objective = (doc.get("design") or {}).get("objective")
    if not undecided or objective == "min-gain" or (doc.get("gain") or {}).get("source") == "audit":
        return []
    gain = (doc.get("conditioning") or {}).get("gain_norm")
    size = f" (||K|| = {gain:.3g})" if isinstance(gain, (int, float)) else ""
    return [f"  hint: the realized loop is too ill-conditioned{size} for its comparison with the design "
            "loop to be decided; \"objective\": \"min-gain\" designs the smallest gain the same LMIs allow"]


def _conditioning_line(doc: dict[str, Any]) -> list[str]:
    """The gain's size and the design's conditioning (results.json ``conditioning``), with the gain
    bound r_b when one shaped the design (a design device, not part of the claim)."""
    cond = doc.get("conditioning") or {}
    if cond.get("gain_norm") is None:
        return []
    bound = cond.get("gain_bound")
    how = (f"gain bound |s| < r_b = {bound:.4g} at the vertices (a design device, not a claim)"
           if bound is not None else "no gain bound")
    def num(key: str, digits: int) -> str:
        value = cond.get(key)
        return "n/a" if not isinstance(value, (int, float)) else f"{value:.{digits}g}"

    parts = [f"gain ||K|| = {num('gain_norm', 3)}", f"largest closed-loop |lambda| = {num('max_abs_pole', 3)}"]
    if cond.get("cond_X") is not None:
        parts.append(f"cond(X) = {num('cond_X', 2)}")
    return ["  " + ", ".join(parts) + f"; {how}"]


def _limit_lines(doc: dict[str, Any], cert: dict[str, Any]) -> list[str]:
    """One line per input limit: PROVED (invariant ellipsoid, certificate green) or why not, and the
    simulation peak (family ``limits`` of proofs_check; docs/proofs.md "Input limits")."""
    u_max = ((doc.get("design") or {}).get("limits") or {}).get("u_max") or []
    found = {c["id"]: c for c in cert.get("checks", []) if c.get("family") == "limits"}
    units = ((doc.get("plant") or {}).get("units") or {}).get("inputs") or []
    lines = []
    for i, u in enumerate(u_max, start=1):
        unit = f" {units[i - 1]}" if i <= len(units) and units[i - 1] else ""
        proof, sim = found.get(f"limits.u{i}.proof"), found.get(f"limits.u{i}.simulations")
        ev = (proof or {}).get("evidence") or {}
        if proof is None:
            words = "not proved (no initial-state set stated; u_max is used by the simulations only)"
        elif proof["status"] == "pass" and cert["verdict"] == "certified":
            words = f"PROVED for {ev.get('statement')} (bound {ev.get('bound'):.6g}{unit})"
        elif proof["status"] == "pass":
            words = f"NOT proved (bound {ev.get('bound'):.6g} rests on the other checks; verdict {cert['verdict']})"
        else:
            words = f"NOT PROVED ({ev.get('reason') or 'bound ' + format(ev.get('bound', float('nan')), '.6g') + ' > u_max'})"
        peak = (sim or {}).get("evidence", {}).get("peak")
        tail = ("no simulation run" if sim is None else f"simulation peak {peak:.4g}{unit}"
                + (" EXCEEDS u_max" if sim["status"] == "fail" else ""))
        lines.append(f"  input limit |u{i}| <= {u:g}{unit}: {words}; {tail}")
    return lines


def _emit_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(payload, allow_nan=False) + "\n")


def run_verify(args: Any) -> int:
    """lmifb-verify: the whole job; the reports are rendered by a worker forked before the design
    step, which meanwhile imports the renderers on the other core (:mod:`lmifb.cli._render_worker`)."""
    worker = RenderWorker.start() if not (args.no_html and args.no_pdf) else None
    try:
        return _verify(args, worker)
    finally:
        if worker is not None:
            worker.close()


def _verify(args: Any, worker: RenderWorker | None) -> int:
    source = args.design
    progress = Progress.for_args(args)
    try:
        with progress.stage("designing"):
            spec, design = load_and_design(source, args.solver, args.timeout)
    except _DESIGN_FAILURES as exc:
        if _infeasible_doc.infeasible_like(exc):
            return _write_infeasible(args, exc, source, reports=True, progress=progress)
        return _design_failed(args, exc, source)
    doc = design.to_json()
    doc["created"] = _now()
    if worker is not None:                  # drawn while the simulations and the checker run
        worker.draw_early("pole_map", doc)
    if not args.no_simulate:
        try:
            with progress.stage("simulating"):
                doc["simulations"] = simulate_all(doc, progress)
        except DesignFileError as exc:   # a scenario that does not fit the designed loop
            return _design_failed(args, exc, source)
        if worker is not None and doc["simulations"]:
            worker.draw_early("simulations", doc)
    # certified as written: the traces go to simulations.npz, the checker reads the stored metrics
    with progress.stage("certifying with proofs_check (LMIs, grids, exact H-inf norms)"):
        doc["certificate"] = certify(split_traces(doc, compress=False)[0], _design_document(source))
    return _finish(args, doc, Path(args.out) if args.out else _default_out(spec.name), progress, worker)


def _write_infeasible(args: Any, exc: BaseException, source: str, reports: bool,
                      progress: Progress | None = None) -> int:
    """An infeasible design still gets its output folder: results.json with the diagnosis and the
    certificate, and (``reports``) its report; :mod:`lmifb.cli._infeasible`."""
    spec = load_design(source)
    out = Path(args.out) if getattr(args, "out", None) else _default_out(spec.name)
    return _infeasible.write_infeasible(args, exc, spec, out, reports, progress, _design_document(source),
                                        source=str(source))


def _design_document(source: Any) -> dict[str, Any] | None:
    """The design file as parsed (for the checker's scope and binding), when it is a file."""
    if not isinstance(source, (str, Path)):
        return None
    doc = read_json_file(source)
    return doc if isinstance(doc, dict) else None


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _fail(args: Any, outcome: Outcome, message: str) -> int:
    code = exit_code(outcome)
    if outcome is not Outcome.BAD_INPUT:
        _log(message)
    if getattr(args, "json", False):
        _emit_json({"verdict": outcome.value, "exit_code": code, "error": message, "checks": []})
    elif not getattr(args, "quiet", False) or outcome is not Outcome.BAD_INPUT:
        print(f"{outcome.value.upper()}: see the message above", file=sys.stderr)
    return code


def _finish(args: Any, doc: dict[str, Any], out: Path, progress: Progress | None = None,
            worker: RenderWorker | None = None) -> int:
    cert = doc["certificate"]
    code = exit_code(cert["verdict"])
    written: Path | None = out
    try:
        with (progress or Progress(enabled=False)).stage("writing the outputs and the report"):
            write_output_folder(out, render_files(doc, not args.no_html, not args.no_pdf, worker))
    except OSError as exc:
        _log(f"{out}: cannot write outputs: {exc.strerror or exc}")
        written, code = None, exit_code(Outcome.WRITE_FAILED)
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
    except _DESIGN_FAILURES as exc:
        if _infeasible_doc.infeasible_like(exc):
            return _write_infeasible(args, exc, args.design, reports=False)
        return _design_failed(args, exc, args.design)
    out = Path(args.out) if args.out else _default_out(spec.name)
    try:
        doc = design.to_json()
        write_output_folder(out, {"results.json": (json.dumps(doc, indent=1) + "\n").encode(),
                                  "controller.mat": controller_mat(doc)})
    except OSError as exc:
        _log(f"{out}: cannot write outputs: {exc.strerror or exc}")
        return exit_code(Outcome.WRITE_FAILED)
    print(f"{spec.name}: designed (not yet certified); {out}/results.json")
    return 0


def _read_results(path: str) -> dict[str, Any]:
    doc = read_json_file(path)
    if not isinstance(doc, dict):
        raise DesignFileError([("$", "results.json must be a JSON object")], path)
    return doc


def run_reverify(args: Any) -> int:
    """lmifb verify results.json: proofs_check alone, from the file alone."""
    import proofs_check

    try:
        doc = _read_results(args.results)
        design = read_json_file(args.design) if getattr(args, "design", None) else None
        if _infeasible_doc.is_infeasible_document(doc):
            return _infeasible.reverify(args, doc, design)
        checked = _with_bound_traces(doc, args.results)
        cert = proofs_check.verify(checked, design=design).to_json()
    except DesignFileError as exc:
        return _input_error(exc, args.results)
    except (proofs_check.ResultFormatError, _TracesUnavailable) as exc:
        _log(f"{args.results}: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    code = exit_code(cert["verdict"])
    if args.json:
        _emit_json({"verdict": cert["verdict"], "exit_code": code, "checks": cert["checks"],
                    "failed": cert["failed"], "inconclusive": cert["inconclusive"]})
    else:
        print(summary(doc, cert, None))
    return code


class _TracesUnavailable(ValueError):
    """The simulations' traces named by results.json are missing or are not the recorded ones."""


def _with_bound_traces(doc: dict[str, Any], results: str | Path) -> dict[str, Any]:
    """``doc`` with the traces of its simulations.npz attached, so that proofs_check re-derives the
    runs' peaks from the recorded series instead of reading the stored metrics (which anyone can
    edit; the npz is bound by its sha256). A referenced file that is absent is refused: the stored
    simulations could then not be re-checked."""
    from reports.traces import TracesError, attach_traces, trace_reference

    ref = trace_reference(doc)
    try:
        out = attach_traces(doc, Path(results).parent)
    except TracesError as exc:
        raise _TracesUnavailable(str(exc)) from None
    if ref is not None and out is doc:
        raise _TracesUnavailable(f"{ref.get('file')}: the traces file results.json names is missing "
                                 "beside it, so its simulations cannot be re-checked")
    return out


def run_report(args: Any) -> int:
    try:
        doc = _read_results(args.results)
    except DesignFileError as exc:
        return _input_error(exc, args.results)
    if _infeasible_doc.is_infeasible_document(doc):
        return _report_infeasible(args, doc)
    import proofs_check

    try:
        proofs_check.parse_result(doc)          # a malformed document is bad input, not a crash
        if getattr(args, "stored", False) and doc.get("certificate") is not None:
            doc["certificate"] = dict(doc["certificate"], reverified=False)
        else:                                   # a verdict is rendered only after re-deriving it,
            checked = _with_bound_traces(doc, args.results)    # from the recorded traces
            with Progress.for_args(args).stage("re-verifying with proofs_check"):
                doc["certificate"] = certify(checked)
    except (proofs_check.ResultFormatError, _TracesUnavailable) as exc:
        _log(f"{args.results}: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    from reports.traces import TracesError, attach_traces

    try:                                        # the figures need the traces of simulations.npz
        doc = attach_traces(doc, Path(args.results).parent)
    except TracesError as exc:
        _log(f"{args.results}: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    out = Path(args.out) if args.out else Path(args.results).parent
    try:
        import reports

        with Progress.for_args(args).stage("rendering the report"):
            rendered = reports.render_reports(doc, html=not args.no_html, pdf=not args.no_pdf)
            return _write_and_say(out, rendered, doc)
    except OSError as exc:
        _log(f"{out}: cannot write report: {exc.strerror or exc}")
        return exit_code(Outcome.WRITE_FAILED)


def _report_infeasible(args: Any, doc: dict[str, Any]) -> int:
    """``lmifb report`` on the results of an infeasible design (:mod:`lmifb.cli._infeasible`)."""
    import proofs_check

    out = Path(args.out) if args.out else Path(args.results).parent
    try:
        rendered = _infeasible.report(args, doc)
    except proofs_check.ResultFormatError as exc:
        _log(f"{args.results}: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    try:
        return _write_and_say(out, rendered, doc)
    except OSError as exc:
        _log(f"{out}: cannot write report: {exc.strerror or exc}")
        return exit_code(Outcome.WRITE_FAILED)


def _write_and_say(out: Path, rendered: dict[str, bytes], doc: dict[str, Any]) -> int:
    write_reports(out, rendered)
    print(f"{doc.get('name', '?')}: report written to {out}/")
    return 0


def write_reports(out: Path, rendered: dict[str, bytes]) -> None:
    """Add rendered reports to a folder through the one output writer: an lmifb output folder (it has
    a manifest) is rewritten whole, so its MANIFEST.json stays true; elsewhere each file is written
    atomically."""
    manifest = out / MANIFEST
    if manifest.is_file():
        listed = json.loads(manifest.read_text(encoding="utf-8")).get("files", {})
        files = {name: (out / name).read_bytes() for name in listed if (out / name).is_file()}
        files.update(rendered)
        write_output_folder(out, files)
        return
    for name, blob in rendered.items():
        write_file_atomically(out / name, blob)


def run_schema(args: Any) -> int:
    print(json.dumps(schema("result" if args.result else "design"), indent=2))
    return 0


def _examples_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "examples"


def run_example(args: Any) -> int:
    names = sorted(p.stem for p in _examples_dir().glob("*.json"))
    if not args.name:
        print("\n".join(names))
        return 0
    path = _examples_dir() / f"{args.name.removesuffix('.json')}.json"
    if not path.is_file():
        _log(f"unknown example {args.name!r}; available: {', '.join(names)}")
        return exit_code(Outcome.BAD_INPUT)
    sys.stdout.write(path.read_text())
    return 0


def run_simulate(args: Any) -> int:
    try:
        spec, design = load_and_design(args.design, args.solver, None)
        sims = simulate_all(design.to_json()) or []
    except _DESIGN_FAILURES as exc:
        return _design_failed(args, exc, args.design)
    out = Path(args.out) if args.out else _default_out(spec.name)
    try:
        write_file_atomically(out / "simulations.json", (json.dumps(sims, allow_nan=False) + "\n").encode())
    except OSError as exc:
        _log(f"{out}: cannot write simulations: {exc.strerror or exc}")
        return exit_code(Outcome.WRITE_FAILED)
    for run in sims:
        met = run.get("metrics", {})
        print(f"{run.get('name')}: peak |u| = {met.get('peak_u')}, settling time = {met.get('settling_time_s')}")
    print(f"{len(sims)} simulation run(s) written to {out}/simulations.json")
    return 0
