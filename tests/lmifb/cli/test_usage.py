"""Usage as a Unix tool: a closed pipe, solvers that are not installed, ``make demo``'s exit code.

Equation numbers refer to the paper cited in README.md (none are used here).
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest
from _cli_helpers import BIN, EXAMPLES, FAST, ROOT, example, run_cli, write_design

import lmifb.cli._solvers as solvers

PENDULUM = EXAMPLES / "pendulum_position.json"


def _with_closed_stdout(argv: list[str]) -> tuple[int, str]:
    """Run a console script whose stdout reader has gone away before it writes (``| head`` early)."""
    proc = subprocess.Popen([sys.executable, str(BIN / argv[0]), *map(str, argv[1:])], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read()
    return proc.wait(timeout=120), err


@pytest.fixture(scope="module")
def results_json(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("pendulum") / "out"
    assert run_cli([PENDULUM, "--out", out, "--quiet", *FAST]).code == 0
    return out / "results.json"


@pytest.mark.parametrize("argv", [["lmifb", "schema"], ["lmifb", "example", "pendulum_position"],
                                  ["lmifb", "verify", "{results}"], ["lmifb-verify", "{design}", "--json",
                                                                     "--out", "{out}", *FAST]])
def test_a_closed_pipe_ends_quietly(argv: list[str], results_json, tmp_path) -> None:
    argv = [a.format(results=results_json, design=PENDULUM, out=tmp_path / "out") for a in argv]
    code, err = _with_closed_stdout(argv)
    assert code == 141, err                       # 128 + SIGPIPE, as `yes | head` reports it
    assert "Traceback" not in err and "internal error" not in err and "BrokenPipe" not in err


def test_a_reader_that_stops_early_sees_the_head(tmp_path) -> None:
    shell = shutil.which("sh")
    if shell is None:
        pytest.skip("no POSIX shell")
    script = f'"{sys.executable}" "{BIN / "lmifb"}" schema | head -c 1; echo " $?"'
    res = subprocess.run([shell, "-c", script], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert res.stdout == "{ 0\n" and "Traceback" not in res.stderr and "internal error" not in res.stderr


@pytest.mark.parametrize("name", ["CVXOPT", "MOSEK"])
def test_a_solver_that_is_not_installed_is_a_usage_error(name: str, monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(solvers, "is_installed", lambda solver: solver in ("CLARABEL", "SCS"))
    res = run_cli([PENDULUM, "--solver", name.lower(), "--out", tmp_path / "out", *FAST])
    assert res.code == 2
    assert f"solver {name} is not installed; install it with: pip install {name.lower()}" in res.err
    assert "installed: CLARABEL, SCS" in res.err and not (tmp_path / "out").exists()


def test_the_design_files_solver_is_checked_too(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(solvers, "is_installed", lambda solver: solver != "MOSEK")
    path = write_design(tmp_path, {**example("pendulum_position"), "solver": {"name": "MOSEK"}})
    res = run_cli([path, "--out", tmp_path / "out", "--json", *FAST])
    assert res.code == 2 and res.json()["verdict"] == "bad-input"
    assert "$.solver.name: solver MOSEK is not installed; install it with: pip install mosek" in res.err
    assert not (tmp_path / "out").exists()


def test_a_design_file_may_name_sdpa(monkeypatch, tmp_path) -> None:
    """``solver.name: SDPA`` is accepted by the schema; without sdpa-python it is refused with the install
    command (exit 2), with it the design is SDPA's alone."""
    path = write_design(tmp_path, {**example("pendulum_position"), "solver": {"name": "SDPA"}})
    if not solvers.is_installed("SDPA"):
        res = run_cli([path, "--out", tmp_path / "out", "--json", *FAST])
        assert res.code == 2 and "pip install sdpa-python" in res.err
        return
    res = run_cli([path, "--out", tmp_path / "out", "--quiet", *FAST])
    assert res.code == 0, res.err
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["solver"]["name"] == "SDPA"
    monkeypatch.setattr(solvers, "is_installed", lambda solver: solver != "SDPA")
    res = run_cli([path, "--out", tmp_path / "out2", "--json", *FAST])
    assert res.code == 2 and res.json()["verdict"] == "bad-input"
    assert "$.solver.name: solver SDPA is not installed; install it with: pip install sdpa-python" in res.err


def test_an_installed_solver_still_runs(tmp_path) -> None:
    res = run_cli([PENDULUM, "--solver", "CLARABEL", "--out", tmp_path / "out", "--quiet", *FAST])
    assert res.code == 0, res.err


def test_help_lists_the_installed_solvers(monkeypatch) -> None:
    monkeypatch.setattr(solvers, "is_installed", lambda solver: solver in ("CLARABEL", "MOSEK"))
    for verify in (True, False):
        res = run_cli(["--help"] if verify else ["run", "--help"], verify=verify)
        assert res.code == 0
        assert "SDP solver: CLARABEL, MOSEK (the ones installed here" in " ".join(res.out.split())


@pytest.mark.parametrize("verdict_code", [0, 1, 3])
def test_make_demo_passes_the_verdict_through(verdict_code: int, tmp_path) -> None:
    make = shutil.which("make")
    if make is None:
        pytest.skip("make is not installed")
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "lmifb-verify").write_text(f"#!/bin/sh\nexit {verdict_code}\n")
    (fake / "lmifb-verify").chmod(0o755)
    stamp = tmp_path / "installed"
    stamp.touch()                                   # newer than pyproject.toml: no install
    res = subprocess.run([make, "-s", "-C", str(ROOT), "demo", f"BIN={fake}", f"STAMP={stamp}"],
                         capture_output=True, text=True, timeout=60)
    assert f"exit code {verdict_code} --" in res.stdout
    assert (res.returncode == 0) is (verdict_code == 0), res.stderr
