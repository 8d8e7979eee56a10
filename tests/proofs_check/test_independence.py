"""proofs_check must never import lmifb (it re-derives every claim from plain data)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "proofs_check"


def test_importing_proofs_check_loads_no_lmifb_module():
    code = ("import proofs_check, proofs_check.verify, proofs_check.exact, proofs_check.lyapunov, "
            "sys; print([m for m in sys.modules if m.startswith('lmifb')])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    assert out.stdout.strip() == "[]"


def test_no_source_file_imports_lmifb_or_uses_eval():
    for path in PACKAGE.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                assert not any(a.name.split(".")[0] == "lmifb" for a in node.names), path
            if isinstance(node, ast.ImportFrom):
                assert (node.module or "").split(".")[0] != "lmifb", path
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in ("eval", "exec"), path
