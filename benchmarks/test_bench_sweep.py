"""Sweep throughput (issue 15.3): the same alpha sweep sequentially, in local worker processes and on a
Dask LocalCluster, in the same run; points per second are written to ``results/sweep.json``.

Every executor runs the same points through :func:`lmifb.cli._sweep.run_point` (design + certificate),
so the rows are identical (checked here) and only the wall time differs. On 2 cores the parallel gain is
bounded by 2 and by the start-up of the workers (imports of cvxpy/clarabel per process).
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
