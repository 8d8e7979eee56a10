"""Red team, fifth pass: the CI gates -- ``lmifb-verify design.json`` and ``pytest --lmifb DIR``
(``lmifb/pytest_plugin.py``) must agree on which files are designs.

Equation numbers refer to the paper cited in README.md. The expectation is independent of lmifb: a
file is a design file when its JSON value has ``"schema": "lmifb/design/v1"`` (``json.loads``), which
is also what ``lmifb-verify`` reads (it refuses the designs below with exit 2, tested as the premise).

Holes found by this pass, closed (``is_design_file`` decides on the parsed JSON; the plugin's
``pytest_ignore_collect`` enters every folder under its roots): the plugin decided collection on the raw
bytes (:func:`lmifb.cli._gate.is_design_file`: the literal text ``lmifb/design/v1`` in the first 1 MB), so

* a design written with escaped solidus, ``"lmifb\\/design\\/v1"`` (the JSON default of PHP's
  ``json_encode`` and of several Java and JavaScript encoders), and
* a design whose ``schema`` key comes after the first 1 MB (a large model, or ``json.dumps`` with
  ``sort_keys=True``, which puts ``plant`` before ``schema``; here: insignificant whitespace), below the
  5 MB that ``lmifb-verify`` reads,

were silently not collected: ``pytest --lmifb designs/ tests/`` exited 0 while ``lmifb-verify`` refuses
the very same file (exit 2). Likewise a design in ``designs/build/`` or ``designs/dist/``: pytest's
default ``norecursedirs`` (``build dist venv node_modules .*`` ...) keeps the plugin from ever seeing
it, although the README says the gate "collects every design file under designs/". Refuted: the plain
file, and the same file in ``designs/building/``, fail the gate as they should.

Every run is a subprocess of the venv's console scripts (about a second each).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
SCHEMA = "lmifb/design/v1"
#: refused by lmifb-verify (exit 2) at once: a parameter given as a string
BAD = {"schema": SCHEMA, "name": "bad-parameter", "feedback": "position",
       "plant": {"parameters": {"k1": "100"}, "A": [[0, 1], ["-k1", 0]], "B": [[0], [1]], "positions": 1}}


def _plain() -> str:
    return json.dumps(BAD)


def _escaped_solidus() -> str:
    return _plain().replace(SCHEMA, SCHEMA.replace("/", "\\/"))


def _schema_after_one_megabyte() -> str:
    return "{" + " " * 1_100_000 + _plain()[1:]


def _run(argv: list, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}   # the outer run's options
    return subprocess.run([str(a) for a in argv], cwd=cwd, capture_output=True, text=True, timeout=60,
                          env=env)


def _gate(tmp_path: Path, text: str, folder: str = ""
          ) -> tuple[subprocess.CompletedProcess, subprocess.CompletedProcess]:
    """(``lmifb-verify design.json``, ``pytest --lmifb designs test_ordinary.py``) on one design, stored
    at ``designs/<folder>/design.json``."""
    designs = tmp_path / "designs"
    (designs / folder).mkdir(parents=True)
    design = designs / folder / "design.json"
    design.write_text(text)
    assert json.loads(design.read_text())["schema"] == SCHEMA       # it is a design file
    assert design.stat().st_size < 5_000_000                         # lmifb reads up to 5 MB
    (tmp_path / "test_ordinary.py").write_text("def test_ordinary():\n    assert True\n")
    verify = _run([BIN / "lmifb-verify", design, "--no-html", "--no-pdf", "--quiet"], tmp_path)
    gate = _run([sys.executable, "-m", "pytest", "--lmifb", designs, "test_ordinary.py", "-q",
                 "-p", "no:cacheprovider", "-p", "no:randomly", "--rootdir", tmp_path], tmp_path)
    return verify, gate


def test_premise_the_plain_refused_design_fails_both_gates(tmp_path):
    verify, gate = _gate(tmp_path, _plain())
    assert verify.returncode == 2, verify.stderr
    assert gate.returncode == 1, gate.stdout
    assert "1 failed, 1 passed" in gate.stdout


@pytest.mark.parametrize("text", [_escaped_solidus, _schema_after_one_megabyte],
                         ids=["escaped-solidus", "schema-after-1MB"])
def test_premise_lmifb_verify_refuses_the_same_design(tmp_path, text):
    verify, _ = _gate(tmp_path, text())
    assert verify.returncode == 2, verify.stderr
    assert "$.plant.parameters.k1" in verify.stderr


@pytest.mark.parametrize("text", [_escaped_solidus, _schema_after_one_megabyte],
                         ids=["escaped-solidus", "schema-after-1MB"])
def test_the_pytest_gate_fails_on_every_design_lmifb_verify_refuses(tmp_path, text):
    verify, gate = _gate(tmp_path, text())
    assert verify.returncode == 2                     # premise: not certified for lmifb-verify
    assert gate.returncode != 0, gate.stdout


@pytest.mark.parametrize("folder", ["build", "dist"])
def test_the_pytest_gate_collects_designs_in_every_subfolder(tmp_path, folder):
    verify, gate = _gate(tmp_path, _plain(), folder)
    assert verify.returncode == 2                     # premise: not certified for lmifb-verify
    assert gate.returncode != 0, gate.stdout


def test_premise_a_design_in_an_ordinary_subfolder_fails_the_gate(tmp_path):
    verify, gate = _gate(tmp_path, _plain(), "building")
    assert verify.returncode == 2
    assert gate.returncode == 1, gate.stdout
