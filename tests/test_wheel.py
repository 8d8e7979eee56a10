"""The wheel is self-contained: built from a clean copy of the sources, installed (not editable) in a
fresh virtual environment, it designs and certifies a shipped example and lists the examples.

Equation numbers refer to the paper cited in README.md (none are used here). Offline and fast: the
wheel is built without build isolation (setuptools and wheel come with the ``test`` extra), the fresh
venv has no pip and gets the wheel with ``--no-deps --no-index``; it sees the dependencies (numpy,
cvxpy, ...) of the running interpreter through a ``.pth`` line that adds their site-packages folder, a
plain path, so that the editable install of the checkout there is *not* activated. The commands run in
an empty folder, so nothing can be imported from the checkout.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ["pyproject.toml", "README.md", "lmifb", "proofs_check", "reports", "examples"]
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")

pytestmark = pytest.mark.wheel


def _run(cmd: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    return subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in SOURCES:           # a clean copy: no stale build/ of the checkout can leak in
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, symlinks=True, ignore=IGNORE)
        else:
            shutil.copy2(path, src / name)
    out = tmp_path_factory.mktemp("dist")
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                  "--no-index", "-q", "-w", out, src], cwd=src)
    assert built.returncode == 0, built.stderr
    (found,) = out.glob("lmifb-*.whl")
    return found


@pytest.fixture(scope="module")
def venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    env_dir = tmp_path_factory.mktemp("venv")
    made = _run([sys.executable, "-m", "venv", "--without-pip", env_dir], cwd=env_dir)
    assert made.returncode == 0, made.stderr
    python = env_dir / "bin" / "python"
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=env_dir).stdout.strip())
    (site / "_lmifb_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    installed = _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps",
                      "--no-index", "-q", wheel], cwd=env_dir)
    assert installed.returncode == 0, installed.stderr
    return env_dir


def test_wheel_holds_every_package_and_the_data(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for package in ("lmifb", "lmifb/lmis", "lmifb/cli", "lmifb/simulation", "lmifb/reproduce",
                    "proofs_check", "reports"):
        assert f"{package}/__init__.py" in names, package
    assert {"lmifb/schemas/design-v1.json", "lmifb/schemas/result-v1.json",
            "lmifb/examples/pendulum_position.json", "reports/templates/report.html.j2"} <= names
    shipped = {p.name for p in (ROOT / "examples").glob("*.json")}
    assert shipped == {Path(n).name for n in names if n.startswith("lmifb/examples/")}


def test_installed_wheel_is_imported_not_the_checkout(venv: Path, tmp_path: Path) -> None:
    res = _run([venv / "bin" / "python", "-c", "import lmifb, lmifb.synthesis; print(lmifb.__file__)"],
               cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert str(venv) in res.stdout and str(ROOT) not in res.stdout


def test_installed_lmifb_example_lists_and_writes(venv: Path, tmp_path: Path) -> None:
    listed = _run([venv / "bin" / "lmifb", "example"], cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "pendulum_position" in listed.stdout.split()
    written = _run([venv / "bin" / "lmifb", "example", "pendulum_position"], cwd=tmp_path)
    assert written.returncode == 0 and json.loads(written.stdout)["schema"] == "lmifb/design/v1"


def test_installed_lmifb_verify_certifies_a_shipped_example(venv: Path, tmp_path: Path) -> None:
    design = tmp_path / "design.json"
    design.write_text(_run([venv / "bin" / "lmifb", "example", "pendulum_position"], cwd=tmp_path).stdout)
    res = _run([venv / "bin" / "lmifb-verify", design, "--out", tmp_path / "out", "--no-pdf", "--no-html",
                "--no-simulate", "--json"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["verdict"] == "certified"
    assert (tmp_path / "out" / "results.json").is_file() and (tmp_path / "out" / "MANIFEST.json").is_file()
