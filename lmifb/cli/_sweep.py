"""``lmifb sweep``: trade-off sweeps in which every point is a certified (or refused) design.

One point is one design file with the region, the feedback kind or the width of the uncertainty
intervals changed; it is designed by :mod:`lmifb` and certified by :mod:`proofs_check` exactly as
``lmifb-verify`` does (the checker derives the point's scope from the point's own design document).
Points are independent, so they run in parallel: local worker processes by default, sequentially with
``--workers 1``, or on a Dask distributed cluster (``--dask ADDRESS``, ``--dask local`` starts a
``distributed.LocalCluster``). The result of a point does not depend on the executor (the same
deterministic solver runs on the same document), so ``sweep.json`` is identical whatever the executor;
timings are printed, never stored. A point whose worker is lost is retried once; a second loss is
reported as ``lost`` for that point only.

Points that differ only in the region values (alpha, r, theta) re-use one compiled LMI problem per
worker (DPP, one solve per point, :mod:`lmifb.cli._sweep_reuse`); a re-used point that is not certified
is designed again from scratch, and that answer stands.

``--bisect-uncertainty`` adds, for every combination of the other axes, the largest certified
uncertainty scale ``s`` (every interval ``[c - h, c + h]`` becomes ``[c - s h, c + s h]``) found by
bisection on ``[0, S]``; certification is not monotone in ``s`` in general, so the result is the
largest *tested* certified scale with the next tested scale refused, stated as such.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

SWEEP_SCHEMA = "lmifb/sweep/v1"
AXES = ("alpha", "radius", "theta_deg", "feedback", "scale_uncertainty")
_KILL_ENV = "LMIFB_SWEEP_TEST_KILL_ONCE"   # tests only: "<marker dir>:<point index>"


class SweepUsageError(ValueError):
    """A sweep that cannot be built from the given options (the message names the option)."""


def parse_range(text: str, option: str) -> list[float]:
    """``a:b:n`` (n points from a to b inclusive) or a comma-separated list of numbers."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            count = int(n)
            if count < 1 or count > 1000:
                raise ValueError("n must be between 1 and 1000")
            lo, hi = float(a), float(b)
            return [lo] if count == 1 else [lo + (hi - lo) * k / (count - 1) for k in range(count)]
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError as exc:
        raise SweepUsageError(f"{option} {text!r}: expected a:b:n or a comma-separated list ({exc})") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise SweepUsageError(f"{option} {text!r}: no finite value")
    return values


def sweep_points(axes: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """The Cartesian product of the given axes, in a fixed order (first axis slowest)."""
    names = [a for a in AXES if a in axes]
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*[axes[a] for a in names])]


def scaled_design(design: dict[str, Any], point: dict[str, Any]) -> dict[str, Any]:
    """The design document of one point (a deep copy; ``design`` is not changed)."""
    doc = copy.deepcopy(design)
    if not point.get("_simulate"):
        doc.pop("simulations", None)
    region = dict(doc.get("region") or {})
    for key in ("alpha", "radius", "theta_deg"):
        if key in point:
            region[key] = point[key]
    doc["region"] = region
    if "feedback" in point:
        doc["feedback"] = point["feedback"]
    if "scale_uncertainty" in point:
        s = float(point["scale_uncertainty"])
        for name, spec in (doc.get("plant", {}).get("parameters") or {}).items():
            if isinstance(spec, dict) and "min" in spec:
                c, h = 0.5 * (spec["min"] + spec["max"]), 0.5 * (spec["max"] - spec["min"])
                doc["plant"]["parameters"][name] = {"min": c - s * h, "max": c + s * h}
    return doc


def sweep_tasks(design: dict[str, Any], points: list[dict[str, Any]]) -> list[tuple[int, dict[str, Any], dict[str, Any]]]:
    """``(index, design, point)`` per point; points that differ from others only in the region values
    carry their group's reference point (``_reference``): they re-use one compiled problem per worker
    (:mod:`lmifb.cli._sweep_reuse`)."""
    from ._sweep_reuse import reference_points

    return [(k, design, p if ref is None else dict(p, _reference=ref))
            for k, (p, ref) in enumerate(zip(points, reference_points(points), strict=True))]


def _maybe_killed(index: int) -> None:
    spec = os.environ.get(_KILL_ENV)
    if not spec:
        return
    folder, _, which = spec.rpartition(":")
    marker = Path(folder) / f"killed-{index}"
    if int(which) == index and not marker.exists():
        marker.write_text("killed once\n")
        os._exit(17)   # the worker process dies without a word, as a lost machine would


def run_point(task: tuple[int, dict[str, Any], dict[str, Any]]) -> dict[str, Any]:
    """Design and certify one point; never raises for a design problem (it becomes the outcome)."""
    index, design, point = task
    _maybe_killed(index)
    from lmifb.design_file import load_design
    from lmifb.pipeline import design as design_or_audit

    from . import _sweep_reuse as _reuse
    from ._outcomes import Outcome, exit_code, outcome_of
    from ._run import certify, simulate_all

    doc = scaled_design(design, point)
    row: dict[str, Any] = {"index": index, "point": {k: v for k, v in point.items() if not k.startswith("_")}}

    def checked(found: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        result = found.to_json()
        if point.get("_simulate"):
            result["simulations"] = simulate_all(result)
        return result, certify(result, doc)

    try:
        spec = load_design(doc)
        reference = point.get("_reference")
        reused = _reuse.reused_design(None if reference is None else scaled_design(design, reference), spec)
        outputs = checked(reused) if reused is not None else None
        if outputs is None or outputs[1]["verdict"] != "certified":   # the path without re-use
            outputs = checked(design_or_audit(spec))
        result, cert = outputs
    except Exception as exc:   # noqa: BLE001 - every failure of a point is that point's outcome
        try:
            outcome = outcome_of(exc, doc)
        except TypeError:
            raise exc from None
        return {**row, "outcome": outcome.value, "exit_code": exit_code(outcome),
                "reason": str(exc).splitlines()[0][:300]}
    return {**row, **_summary(result, cert, Outcome)}


def _summary(result: dict[str, Any], cert: dict[str, Any], outcome_enum: Any) -> dict[str, Any]:
    import numpy as np

    from ._outcomes import exit_code

    K = np.array(result["gain"]["K"], dtype=float)
    peak = None
    for run in result.get("simulations") or []:
        value = (run.get("metrics") or {}).get("peak_u")
        if isinstance(value, (int, float)):
            peak = max(peak or 0.0, float(value))
        elif isinstance(value, list) and value:
            peak = max(peak or 0.0, max(float(v) for v in value))
    gamma = (result.get("lmi") or {}).get("gamma")
    return {"outcome": cert["verdict"], "exit_code": exit_code(cert["verdict"]),
            "gamma": gamma if cert["verdict"] == "certified" else None, "gamma_claimed": gamma,
            "K_norm": float(np.linalg.norm(K, 2)), "K_max_abs": float(np.max(np.abs(K))),
            "peak_abs_u": peak, "failed": cert["failed"][:10], "inconclusive": cert["inconclusive"][:10],
            "scope": cert.get("scope", "").split(". ")[0]}


def run_tasks(tasks: list[tuple], fn: Callable[[tuple], dict[str, Any]], workers: int,
              dask: str | None, progress: Callable[[int, int], None]) -> list[dict[str, Any]]:
    """Run every task with the chosen executor; results in task order."""
    if dask:
        return _run_dask(tasks, fn, dask, progress)
    if workers <= 1:
        out = []
        for k, task in enumerate(tasks, start=1):
            out.append(fn(task))
            progress(k, len(tasks))
        return out
    return _run_local(tasks, fn, workers, progress)


def _run_local(tasks, fn, workers, progress) -> list[dict[str, Any]]:
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    results: dict[int, dict[str, Any]] = {}
    pending = list(range(len(tasks)))
    for _attempt in range(2):   # the run and one retry of the points whose worker was lost
        lost: list[int] = []
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(fn, tasks[k]): k for k in pending}
            for fut, k in futures.items():
                try:
                    results[k] = fut.result()
                    progress(len(results), len(tasks))
                except BrokenProcessPool:
                    lost.append(k)
        pending = lost
        if not pending:
            break
    for k in pending:
        results[k] = _lost(tasks[k])
    return [results[k] for k in range(len(tasks))]


def _lost(task: tuple) -> dict[str, Any]:
    index, _, point = task
    return {"index": index, "point": {k: v for k, v in point.items() if not k.startswith("_")},
            "outcome": "lost", "exit_code": None, "reason": "the worker was lost twice"}


def _run_dask(tasks, fn, address: str, progress) -> list[dict[str, Any]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepUsageError("--dask needs the 'distributed' package: pip install 'lmifb[dask]'") from None
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True) if address == "local" else None
    client = Client(cluster if cluster is not None else address)
    try:
        futures = [client.submit(fn, t, retries=1, pure=False, key=f"lmifb-point-{t[0]}") for t in tasks]
        index = {f.key: k for k, f in enumerate(futures)}
        results: dict[int, dict[str, Any]] = {}
        for fut in as_completed(futures):
            k = index[fut.key]
            try:
                results[k] = fut.result()
            except Exception:   # noqa: BLE001 - a point lost after its retry is reported, not fatal
                results[k] = _lost(tasks[k])
            progress(len(results), len(tasks))
        return [results[k] for k in range(len(tasks))]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def bisect_tasks(design: dict[str, Any], bases: Iterable[dict[str, Any]], upper: float, steps: int
                 ) -> list[tuple[int, dict[str, Any], dict[str, Any]]]:
    return [(10_000 + k, design, dict(base, _bisect=(upper, steps))) for k, base in enumerate(bases)]


def run_bisection(task: tuple[int, dict[str, Any], dict[str, Any]]) -> dict[str, Any]:
    """Largest tested certified uncertainty scale for one combination of the other axes."""
    index, design, base = task
    upper, steps = base["_bisect"]
    point = {k: v for k, v in base.items() if k != "_bisect"}
    tested: list[tuple[float, str]] = []

    def certified(s: float) -> bool:
        row = run_point((index, design, dict(point, scale_uncertainty=s)))
        tested.append((s, row["outcome"]))
        return row["outcome"] == "certified"

    lo, hi = 0.0, float(upper)
    if not certified(lo):
        best = None
    elif certified(hi):
        best = hi
    else:
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if certified(mid) else (lo, mid)
        best = lo
    return {"index": index, "point": point, "largest_certified_scale": best,
            "refused_scale": None if best == upper else hi, "tested": tested,
            "intervals": None if best is None else _intervals(design, best)}


def _intervals(design: dict[str, Any], s: float) -> dict[str, list[float]]:
    doc = scaled_design(design, {"scale_uncertainty": s})
    return {k: [v["min"], v["max"]] for k, v in (doc["plant"].get("parameters") or {}).items()
            if isinstance(v, dict) and "min" in v}


def progress_printer(quiet: bool) -> Callable[[int, int], None]:
    """A one-line progress counter on stderr when it is a terminal (nothing otherwise)."""
    if quiet or not sys.stderr.isatty():
        return lambda done, total: None
    start = time.monotonic()

    def show(done: int, total: int) -> None:
        sys.stderr.write(f"\r  sweep: {done}/{total} points  {time.monotonic() - start:6.1f} s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return show


__all__ = ["AXES", "SWEEP_SCHEMA", "SweepUsageError", "parse_range", "run_bisection", "run_point",
           "run_tasks", "scaled_design", "sweep_points", "sweep_tasks"]


def build_axes(args: Any) -> dict[str, list[Any]]:
    """The sweep axes from the command-line options (at least one is required)."""
    axes: dict[str, list[Any]] = {}
    for option, key in (("alpha", "alpha"), ("radius", "radius"), ("theta", "theta_deg")):
        text = getattr(args, option, None)
        if text:
            axes[key] = parse_range(text, f"--{option}")
    if getattr(args, "feedback", None):
        kinds = [k.strip() for k in args.feedback.split(",") if k.strip()]
        bad = [k for k in kinds if k not in ("position", "velocity", "state")]
        if bad or not kinds:
            raise SweepUsageError(f"--feedback {args.feedback!r}: expected position, velocity, state")
        axes["feedback"] = kinds
    if getattr(args, "scale_uncertainty", None):
        axes["scale_uncertainty"] = parse_range(args.scale_uncertainty, "--scale-uncertainty")
        if min(axes["scale_uncertainty"]) < 0:
            raise SweepUsageError("--scale-uncertainty: scales must be >= 0")
    if not axes and not getattr(args, "bisect_uncertainty", False):
        raise SweepUsageError("give at least one axis: --alpha, --radius, --theta, --feedback, "
                              "--scale-uncertainty (or --bisect-uncertainty)")
    return axes


def sweep_document(design: dict[str, Any], axes: dict[str, list[Any]], rows: list[dict[str, Any]],
                   bisections: list[dict[str, Any]]) -> dict[str, Any]:
    """``sweep.json``: the axes, one row per point, the bisections (no timings: executor-free)."""
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["outcome"]] = counts.get(row["outcome"], 0) + 1
    return {"schema": SWEEP_SCHEMA, "name": design.get("name", ""), "axes": axes, "points": rows,
            "counts": counts, "bisections": bisections}


def run_sweep(args: Any) -> int:
    """``lmifb sweep DESIGN.json --alpha a:b:n ...``: every point designed and certified."""
    import json

    from lmifb.design_file import read_json_file
    from lmifb.errors import DesignFileError

    from ._outcomes import Outcome, exit_code
    from ._outputs import write_output_folder
    from ._run import _input_error, _log

    try:
        design = read_json_file(args.design)
        axes = build_axes(args)
        if "gain" in design:
            raise SweepUsageError("the design has a 'gain' (audit mode): a sweep designs every point")
        if (axes.get("scale_uncertainty") or args.bisect_uncertainty) and not any(
                isinstance(v, dict) and "min" in v for v in (design.get("plant", {}).get("parameters") or {}).values()):
            raise SweepUsageError("uncertainty scaling needs interval parameters in $.plant.parameters")
    except DesignFileError as exc:
        return _input_error(exc, args.design)
    except SweepUsageError as exc:
        _log(f"lmifb sweep: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    points = [dict(p, _simulate=True) if args.simulate else p for p in sweep_points(axes)] if axes else []
    tasks = sweep_tasks(design, points)
    start = time.monotonic()
    show = progress_printer(args.quiet or args.json)
    try:
        rows = run_tasks(tasks, run_point, args.workers, args.dask, show) if tasks else []
        bisections = []
        if args.bisect_uncertainty:
            bases = sweep_points({k: v for k, v in axes.items() if k != "scale_uncertainty"}) or [{}]
            btasks = bisect_tasks(design, bases, args.bisect_max, args.bisect_steps)
            bisections = run_tasks(btasks, run_bisection, args.workers, args.dask, show)
    except SweepUsageError as exc:
        _log(f"lmifb sweep: {exc}")
        return exit_code(Outcome.BAD_INPUT)
    doc = sweep_document(design, axes, rows, bisections)
    files = {"sweep.json": (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode()}
    if not args.no_html:
        import reports

        files["sweep.html"] = reports.render_sweep_html(doc)
    out = Path(args.out) if args.out else Path("lmifb-out") / f"{Path(args.design).stem}-sweep"
    code = 3 if any(r["outcome"] in ("inconclusive", "lost") for r in rows) else 0
    try:
        write_output_folder(out, files)
    except OSError as exc:
        _log(f"{out}: cannot write outputs: {exc.strerror or exc}")
        code = exit_code(Outcome.WRITE_FAILED)
    elapsed = time.monotonic() - start
    if args.json:
        sys.stdout.write(json.dumps({"exit_code": code, "out": str(out), "counts": doc["counts"],
                                     "seconds": elapsed}) + "\n")
    elif not args.quiet:
        print(f"{doc['name']}: {len(rows)} points {doc['counts']} + {len(bisections)} bisections "
              f"in {elapsed:.1f} s -> {out}/ (sweep.json{', sweep.html' if not args.no_html else ''})")
    return code
