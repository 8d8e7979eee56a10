"""Task 1 (chains, every configuration, three settings) and the solver comparison; task 2 (COMPleib)."""

from __future__ import annotations

import importlib.util

import cases
import compleib
import pytest
import synthesis_scaling as ss
from conftest import save


@pytest.mark.parametrize("config", ss.configurations(), ids=lambda c: f"v{c[0]}-{c[1]}-{c[2]}")
@pytest.mark.parametrize("setting", ss.GRID_SETTINGS)
def test_chain_sweep(benchmark, config, setting):
    records = benchmark.pedantic(ss.sweep, args=(*config, setting), rounds=1, iterations=1)
    save("synthesis", f"{setting}|v{config[0]}|{config[1]}|{config[2]}", records)
    benchmark.extra_info["largest_certified_q"] = max(
        [r["q"] for r in records if cases.certified(r)], default=0)


@pytest.mark.parametrize("config", ss.TARGET_CONFIGS, ids=lambda c: f"v{c[0]}-{c[1]}-{c[2]}")
@pytest.mark.parametrize("setting", ss.TARGET_SETTINGS)
def test_target_sweep(benchmark, config, setting):
    """The scale targets: q up to 30, lmifb as shipped against both naive baselines."""
    if setting == "naive-sdpa" and importlib.util.find_spec("sdpap") is None:
        pytest.skip("sdpa-python is not installed (pip install 'lmifb[sdpa]')")
    records = benchmark.pedantic(ss.sweep, args=(*config, setting), rounds=1, iterations=1)
    save("synthesis", f"{setting}|v{config[0]}|{config[1]}|{config[2]}", records)


@pytest.mark.parametrize("config", ss.SOLVER_CONFIGS, ids=lambda c: f"v{c[0]}-{c[1]}-{c[2]}")
@pytest.mark.parametrize("setting", [s for s in ss.SOLVER_SETTINGS if s not in ss.GRID_SETTINGS])
def test_solver_comparison(benchmark, config, setting):
    records = benchmark.pedantic(ss.sweep, args=(*config, setting), rounds=1, iterations=1)
    save("synthesis", f"{setting}|v{config[0]}|{config[1]}|{config[2]}", records)


@pytest.mark.parametrize("name", list(compleib.examples()))
def test_compleib(benchmark, name):
    save("compleib", name, benchmark.pedantic(compleib.records, args=(name,), rounds=1, iterations=1))
