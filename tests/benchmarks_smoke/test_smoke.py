"""Smoke pass over ``benchmarks/``: every benchmark function once at its smallest size (q = 1, one
vertex pair), so that the benchmark code keeps working. Never asserts on wall-clock time."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
sys.path.insert(0, str(BENCH))

import cases  # noqa: E402
import command_line  # noqa: E402
import compleib  # noqa: E402
import kernels  # noqa: E402
import synthesis_scaling  # noqa: E402


@pytest.mark.parametrize("setting", ["naive-clarabel", "lmifb-clarabel"])
def test_chain_sweep_smallest(setting):
    (rec,) = synthesis_scaling.sweep(2, "end", "state", setting, q_values=(1,))
    assert rec["q"] == 1 and rec["setting"] == setting
    assert "status" in rec and "wall_s" in rec


def test_compleib_converter_and_one_design():
    docs = [compleib.design_dict(name, fb) for name in compleib.examples() for fb in compleib.FEEDBACKS]
    assert len(docs) == 33
    assert all(len(d["plant"]["vertices"]) == 2 for d in docs)
    rec = cases.design_record(compleib.design_dict("NN2", "state"), "lmifb-clarabel")
    assert rec["status"] in {"optimal", "numerical"} or rec["status"].startswith("infeasible")


def test_dpp_sweep_two_alphas():
    out = kernels.dpp_sweep(n_alpha=2)
    assert len(out["reuse_s"]) == len(out["fresh_problem_s"]) == 2


def test_hinf_smallest():
    import hinf_suite

    result = hinf_suite.suite(sizes=(10,), per_row=1, repeats=1)
    assert len(result["records"]) == len(hinf_suite.FAMILIES)
    assert all(r["failure"] is None and r["rel_diff"] < 1e-6 for r in result["records"])


def test_grid_and_exact_smallest():
    assert kernels.grid_eigs(5, points=50)["points"] == 50
    assert kernels.exact_ldl(5, repeats=1)["status"] == "pass"


def test_command_line_startup():
    rec = command_line.imported_heavy(["--help"])
    assert rec["exit_code"] == 0
    assert rec["heavy_imports"] == []
