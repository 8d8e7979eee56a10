"""Sweep throughput (issue 15.3): the same alpha sweep sequentially, in local worker processes and on a
Dask LocalCluster, in the same run; points per second are written to ``results/sweep.json``.

Every executor runs the same points through :func:`lmifb.cli._sweep.run_point` (design + certificate),
so the rows are identical (checked here) and only the wall time differs. On 2 cores the parallel gain is
bounded by 2 and by the start-up of the workers (imports of cvxpy/clarabel per process).

``test_sweep_reuse`` (issue 14): the design time per point of an alpha sweep on the suspension with one
compiled problem per worker (:mod:`lmifb.cli._sweep_reuse`) against a fresh ``synthesize``, and the
whole sweep both ways (identical verdicts asserted).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from conftest import save

from lmifb.cli import _sweep

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "pendulum_position.json"
POINTS = [{"alpha": a, "feedback": f} for a in (1.0, 2.0, 3.0, 4.0) for f in ("position", "velocity")]


def _run(workers: int, dask: str | None) -> tuple[list[dict], float]:
    design = json.loads(EXAMPLE.read_text())
    tasks = [(k, design, p) for k, p in enumerate(POINTS)]
    start = time.perf_counter()
    rows = _sweep.run_tasks(tasks, _sweep.run_point, workers, dask, lambda done, total: None)
    return rows, time.perf_counter() - start


@pytest.mark.parametrize("executor", ["sequential", "local-2", "dask-local-2"])
def test_sweep_throughput(benchmark, executor):
    if executor.startswith("dask"):
        pytest.importorskip("distributed")
    workers, dask = {"sequential": (1, None), "local-2": (2, None), "dask-local-2": (2, "local")}[executor]
    reference, _ = _run(1, None) if executor != "sequential" else (None, 0.0)
    rows, seconds = benchmark.pedantic(lambda: _run(workers, dask), rounds=1, iterations=1)
    if reference is not None:
        assert rows == reference          # identical whatever the executor
    save("sweep", executor, {"points": len(POINTS), "seconds": seconds,
                             "points_per_second": len(POINTS) / seconds,
                             "outcomes": sorted({r["outcome"] for r in rows})})


SUSPENSION = EXAMPLE.parent / "quanser_suspension_position.json"
ALPHAS = [2.0 + 7.5 * k / 9 for k in range(10)]     # 10 alphas in [2, 9.5], r = 48, position feedback


def _design_times(design: dict, tasks: list[tuple]) -> tuple[list[float], list[float], list[tuple]]:
    """Per point: a fresh ``synthesize`` and the re-used problem of :mod:`lmifb.cli._sweep_reuse`
    (the first re-use pays the reference point's fresh design and the compilation), and both gammas."""
    from lmifb.cli import _sweep_reuse
    from lmifb.design_file import load_design
    from lmifb.synthesis import synthesize

    _sweep_reuse.clear()
    fresh, reuse, gammas = [], [], []
    for _, _, point in tasks:
        spec = load_design(_sweep.scaled_design(design, point))
        start = time.perf_counter()
        one = synthesize(spec)
        fresh.append(time.perf_counter() - start)
        start = time.perf_counter()
        again = _sweep_reuse.reused_design(_sweep.scaled_design(design, point["_reference"]), spec)
        reuse.append(time.perf_counter() - start)
        gammas.append((one.gamma, None if again is None else again.gamma))
    return fresh, reuse, gammas


def test_sweep_reuse(benchmark):
    """alpha sweep on the suspension: design time per point with one compiled problem per worker
    against a fresh synthesize, and the whole sweep (designs + certificates) both ways, sequentially."""
    import statistics

    design = json.loads(SUSPENSION.read_text())
    points = [{"alpha": a} for a in ALPHAS]
    tasks = _sweep.sweep_tasks(design, points)
    fresh, reuse, gammas = benchmark.pedantic(lambda: _design_times(design, tasks), rounds=1, iterations=1)
    start = time.perf_counter()
    plain = _sweep.run_tasks([(k, design, p) for k, p in enumerate(points)], _sweep.run_point, 1, None,
                             lambda done, total: None)
    plain_s = time.perf_counter() - start
    start = time.perf_counter()
    reused = _sweep.run_tasks(tasks, _sweep.run_point, 1, None, lambda done, total: None)
    reused_s = time.perf_counter() - start
    assert [r["outcome"] for r in reused] == [r["outcome"] for r in plain]
    med = statistics.median
    save("sweep", "reuse", {
        "example": SUSPENSION.name, "alphas": ALPHAS, "fresh_design_s": fresh, "reuse_design_s": reuse,
        "median_fresh_design_s": med(fresh), "median_reuse_design_s": med(reuse[1:]),
        "first_reuse_design_s": reuse[0], "mean_reuse_design_s": sum(reuse) / len(reuse),
        "gamma_fresh": [g[0] for g in gammas], "gamma_reuse": [g[1] for g in gammas],
        "sweep_fresh_s": plain_s, "sweep_reuse_s": reused_s,
        "outcomes": [r["outcome"] for r in reused],
        "gamma_rows_fresh": [r.get("gamma") for r in plain], "gamma_rows_reuse": [r.get("gamma") for r in reused]})
