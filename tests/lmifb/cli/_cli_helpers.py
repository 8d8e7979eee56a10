"""Helpers of the CLI tests: run ``lmifb-verify`` / ``lmifb`` in-process or as console scripts.

Equation numbers refer to the paper cited in README.md. In-process runs capture stdout and stderr
with :func:`contextlib.redirect_stdout` (the CLI resolves ``sys.stdout`` at call time) and restore the
SIGTERM handler that :func:`lmifb.cli._commands._guarded` installs, so the test process is left as it was.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"
BIN = Path(sys.executable).parent
FAST = ["--no-pdf", "--no-html", "--no-simulate"]
EXAMPLE_NAMES = sorted(p.stem for p in EXAMPLES.glob("*.json"))


@dataclass(frozen=True)
class Outcome:
    code: int
    out: str
    err: str

    def json(self) -> Any:
        return json.loads(self.out)


def run_cli(argv: list[str], *, verify: bool = True) -> Outcome:
    """``lmifb-verify argv`` (or ``lmifb argv``) in-process; argparse's SystemExit becomes the code."""
    from lmifb.cli import main, verify_main

    out, err = io.StringIO(), io.StringIO()
    old_term = signal.getsignal(signal.SIGTERM)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = (verify_main if verify else main)([str(a) for a in argv])
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 2
    finally:
        signal.signal(signal.SIGTERM, old_term)
    return Outcome(int(code), out.getvalue(), err.getvalue())


def run_script(script: str, argv: list[str], *, timeout: float = 120, env: dict[str, str] | None = None,
               python_flags: tuple[str, ...] = ()) -> Outcome:
    """The installed console script ``script`` (``lmifb-verify`` or ``lmifb``) in a subprocess."""
    cmd = [sys.executable, *python_flags, str(BIN / script), *map(str, argv)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})}, cwd=ROOT)
    return Outcome(proc.returncode, proc.stdout, proc.stderr)


def example(name: str) -> dict[str, Any]:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


def write_design(tmp_path: Path, doc: Any, name: str = "design.json") -> Path:
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def mutated(name: str, **changes: Any) -> dict[str, Any]:
    """A copy of example ``name`` with top-level keys replaced (``None`` deletes the key)."""
    doc = copy.deepcopy(example(name))
    for key, value in changes.items():
        if value is None:
            doc.pop(key, None)
        else:
            doc[key] = value
    return doc


#: the pendulum of Section V-A with exact binary64 data (-g/l = -20, b = 1/(m l^2) in [36, 44], JSON
#: integers): proofs_check proves an infeasibility for a design only at exactly representable corners
#: (docs/proofs.md, "Proved infeasibility"); the shipped example's 9.8/0.5 and 1/(m l^2) are not.
EXACT_PENDULUM_PLANT = {
    "parameters": {"b": {"min": 36, "max": 44}},
    "A": [[0, 1], [-20, 0]],
    "B": [[0], ["b"]],
    "positions": 1,
    "names": {"states": ["phi", "dphi"], "inputs": ["tau"]},
}


def exact_pendulum(**changes: Any) -> dict[str, Any]:
    """The pendulum example with :data:`EXACT_PENDULUM_PLANT` (no simulations: they use m, g, l)."""
    return mutated("pendulum_position", plant=copy.deepcopy(EXACT_PENDULUM_PLANT), simulations=None,
                   **changes)


def leftovers(folder: Path) -> list[str]:
    """Temporary siblings of an output folder that must not survive a run (``.x.tmp-*``, ``.x.old-*``)."""
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name)
