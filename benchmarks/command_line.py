"""Benchmark task 7: ``lmifb-verify`` wall time and peak RSS, start-up imports of ``lmifb --help``
and ``lmifb schema``.

Equation numbers refer to the paper cited in README.md (none are used here). Baselines measured in
the same run: a bare ``python -c pass`` and ``python -c "import cvxpy, control, matplotlib"`` (the floor
below which a full verify cannot go).
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
HEAVY = ("cvxpy", "control", "matplotlib")
TIME = "/usr/bin/time"


def timed(cmd: list[str]) -> dict[str, Any]:
    """Wall time, CPU time (user + system), exit code and peak RSS (``/usr/bin/time -v``) of ``cmd``.
    On a shared machine the CPU time is the steadier figure: other work stretches the wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([TIME, "-v", *cmd], capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    cpu = [float(m) for m in re.findall(r"(?:User|System) time \(seconds\): ([0-9.]+)", proc.stderr)]
    return {"wall_s": wall, "cpu_s": sum(cpu) if len(cpu) == 2 else None, "exit_code": proc.returncode,
            "peak_rss_mb": int(rss.group(1)) / 1024 if rss else None}


FLOOR = [sys.executable, "-c", "import cvxpy, control, matplotlib"]


def verify_example(path: Path, pdf: bool = True, repeats: int = 1) -> dict[str, Any]:
    """``lmifb-verify`` with every output (best of ``repeats``), each run paired with a run of the
    import floor just before it; ``ratio_*``: median over the pairs of verify / floor."""
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(BIN / "lmifb-verify"), str(path), "--out", out, "--quiet"]
        runs = []
        for _ in range(repeats):
            floor = timed(FLOOR)
            runs.append(timed(cmd if pdf else [*cmd, "--no-pdf"]))
            walls.append(runs[-1]["wall_s"] / floor["wall_s"])
            if runs[-1]["cpu_s"] and floor["cpu_s"]:
                cpus.append(runs[-1]["cpu_s"] / floor["cpu_s"])
    rec = dict(min(runs, key=lambda r: r["wall_s"]))
    rec.update({"example": path.name, "wall_s_runs": [r["wall_s"] for r in runs],
                "cpu_s_runs": [r["cpu_s"] for r in runs],
                "ratio_wall_to_floor": statistics.median(walls),
                "ratio_cpu_to_floor": statistics.median(cpus) if cpus else None})
    return rec


def imported_heavy(argv: list[str]) -> dict[str, Any]:
    """Run ``lmifb ARGV`` under ``-X importtime``; which heavy packages it imports, and the wall time."""
    code = f"import sys; sys.argv = ['lmifb', *{argv!r}]; from lmifb.cli import main\ntry:\n main()\n" \
           "except SystemExit:\n pass"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True,
                          text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    modules = {line.split("|")[-1].strip().split(".")[0] for line in proc.stderr.splitlines()
               if line.startswith("import time:")}
    cumulative = [int(line.split("|")[1]) for line in proc.stderr.splitlines()
                  if line.startswith("import time:") and line.split("|")[1].strip().isdigit()
                  and not line.split("|")[-1].startswith("  ")]
    return {"command": "lmifb " + " ".join(argv), "wall_s": wall, "exit_code": proc.returncode,
            "heavy_imports": sorted(m for m in HEAVY if m in modules),
            "import_total_ms": sum(cumulative) / 1000 if cumulative else None}


def best_of(cmd: list[str], repeats: int) -> dict[str, Any]:
    """The run of least wall time of ``repeats``, with every run's wall and CPU seconds."""
    runs = [timed(cmd) for _ in range(repeats)]
    best = dict(min(runs, key=lambda r: r["wall_s"]))
    best["wall_s_runs"] = [r["wall_s"] for r in runs]
    best["cpu_s_runs"] = [r["cpu_s"] for r in runs]
    best["cpu_s"] = min((r["cpu_s"] for r in runs if r["cpu_s"] is not None), default=None)
    return best


def baselines(repeats: int = 3) -> dict[str, Any]:
    return {"python -c pass": best_of([sys.executable, "-c", "pass"], repeats),
            "import cvxpy, control, matplotlib": best_of(
                [sys.executable, "-c", "import cvxpy, control, matplotlib"], repeats)}


def examples() -> list[Path]:
    return sorted((ROOT / "examples").glob("*.json"))
