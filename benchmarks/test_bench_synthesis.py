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
    n = compleib.examples()[name]["n"]

    def run():
        out = []
        # n >= 40: state feedback with lmifb first; if that is not certified within the budget,
        # the other feedbacks and the baseline are skipped (recorded as such) to bound `make bench`.
        order = ("state", "position", "velocity") if n >= 40 else compleib.FEEDBACKS
        skip = False
        for fb in order:
            doc = compleib.design_dict(name, fb)
            for setting in ("lmifb-default", "naive-clarabel"):
                if skip or (n >= 40 and setting == "naive-clarabel"):
                    rec = {"status": "skipped", "verdict": "not-run",
                           "why": "n >= 40 and the first design exceeded the 60 s budget" if skip
                           else "baseline not run for n >= 40 (budget of make bench)"}
                else:
                    rec = cases.capped_record(doc, setting)
                rec.update(example=name, n=n, feedback=fb, setting=setting, alpha=compleib.ALPHA[name])
                out.append(rec)
            if n >= 40 and not cases.certified(out[-2]):
                skip = True
        return out

    save("compleib", name, benchmark.pedantic(run, rounds=1, iterations=1))
