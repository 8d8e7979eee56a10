"""Benchmark task 7: ``lmifb-verify`` wall time and peak RSS, start-up imports of ``lmifb --help``
and ``lmifb schema``.

Equation numbers refer to the paper cited in README.md (none are used here). Baselines measured in
the same run: a bare ``python -c pass`` and ``python -c "import cvxpy, control, matplotlib"`` (the floor
below which a full verify cannot go).
"""

from __future__ import annotations

import re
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
    """Wall time, exit code and peak RSS (``/usr/bin/time -v``) of ``cmd``."""
    t0 = time.perf_counter()
    proc = subprocess.run([TIME, "-v", *cmd], capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    return {"wall_s": wall, "exit_code": proc.returncode,
            "peak_rss_mb": int(rss.group(1)) / 1024 if rss else None}


def verify_example(path: Path, pdf: bool = True) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as out:
        cmd = [str(BIN / "lmifb-verify"), str(path), "--out", out, "--quiet"]
        rec = timed(cmd if pdf else [*cmd, "--no-pdf"])
    rec["example"] = path.name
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


def baselines() -> dict[str, Any]:
    return {"python -c pass": timed([sys.executable, "-c", "pass"]),
            "import cvxpy, control, matplotlib": timed(
                [sys.executable, "-c", "import cvxpy, control, matplotlib"])}


def examples() -> list[Path]:
    return sorted((ROOT / "examples").glob("*.json"))
