"""Task 1 (chains, every configuration, three settings) and the solver comparison; task 2 (COMPleib)."""

from __future__ import annotations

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


@pytest.mark.parametrize("config", ss.SOLVER_CONFIGS, ids=lambda c: f"v{c[0]}-{c[1]}-{c[2]}")
@pytest.mark.parametrize("setting", [s for s in ss.SOLVER_SETTINGS if s not in ss.GRID_SETTINGS])
def test_solver_comparison(benchmark, config, setting):
    records = benchmark.pedantic(ss.sweep, args=(*config, setting), rounds=1, iterations=1)
    save("synthesis", f"{setting}|v{config[0]}|{config[1]}|{config[2]}", records)


@pytest.mark.parametrize("name", list(compleib.examples()))
def test_compleib(benchmark, name):
    def run():
        out = []
        for fb in compleib.FEEDBACKS:
            doc = compleib.design_dict(name, fb)
            for setting in ("lmifb-default", "naive-clarabel"):
                rec = cases.capped_record(doc, setting)
                rec.update(example=name, n=compleib.examples()[name]["n"], feedback=fb, setting=setting,
                           alpha=compleib.ALPHA[name])
                out.append(rec)
        return out

    save("compleib", name, benchmark.pedantic(run, rounds=1, iterations=1))
