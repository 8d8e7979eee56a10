"""pytest-benchmark configuration: helper modules on ``sys.path`` and :func:`save`, which writes the
records of one task to ``results/<task>.json`` (read by ``make_report.py``).

Equation numbers refer to the paper cited in README.md (none are used here).
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
RESULTS = HERE / "results"


def save(task: str, key: str, payload: Any) -> None:
    """Merge ``payload`` under ``key`` into ``results/<task>.json`` (under a lock: two benchmark
    processes may write the same file)."""
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{task}.json"
    folder = os.open(RESULTS, os.O_RDONLY)       # the folder itself is the lock: no lock file left over
    try:
        fcntl.flock(folder, fcntl.LOCK_EX)
        data = json.loads(path.read_text()) if path.exists() else {}
        data[key] = payload
        path.write_text(json.dumps(data, indent=1, default=float) + "\n")
    finally:
        os.close(folder)
