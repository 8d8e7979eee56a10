"""Tests of the public surface of lmifb: ``__all__`` and lazy imports.

Equation numbers refer to the paper cited in README.md. ``import lmifb`` must stay light: cvxpy,
python-control and matplotlib are imported only when a function that needs them runs.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

import lmifb


def test_all_is_sorted_and_unique() -> None:
    assert list(lmifb.__all__) == sorted(lmifb.__all__)
    assert len(set(lmifb.__all__)) == len(lmifb.__all__)


@pytest.mark.parametrize("name", lmifb.__all__)
def test_every_public_name_resolves(name: str) -> None:
    assert getattr(lmifb, name) is not None


def test_unknown_attribute() -> None:
    with pytest.raises(AttributeError, match="module 'lmifb' has no attribute 'synthesise'"):
        lmifb.synthesise  # noqa: B018


def test_import_is_light() -> None:
    code = ("import sys, lmifb; heavy = [m for m in ('cvxpy', 'control', 'matplotlib') if m in sys.modules]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_loading_a_design_is_light() -> None:
    code = ("import sys, lmifb; lmifb.load_design('examples/quanser_suspension_position.json'); "
            "print(','.join(m for m in ('cvxpy', 'control', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=str(__import__("pathlib").Path(__file__).resolve().parents[2]))
    assert out.stdout.strip() == ""


def test_realize_is_the_function_after_submodule_import() -> None:
    code = ("import lmifb, lmifb.result; print(callable(lmifb.realize), type(lmifb.realize).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "function"]


def test_errors_are_rooted() -> None:
    for name in ("AssumptionError", "DesignFileError", "InfeasibleError", "SolverError"):
        assert issubclass(getattr(lmifb, name), lmifb.LmifbError)
    assert issubclass(lmifb.DesignFileError, ValueError) and issubclass(lmifb.AssumptionError, ValueError)
