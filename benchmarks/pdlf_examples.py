"""Parameter-dependent certificates on the shipped examples (issue 15, parts 1-2).

Equation numbers refer to the paper cited in README.md. For every shipped synthesis example: the
common-X design (Theorems 1-2) and the ``"certificate": "parameter-dependent"`` design, each analysed by
:func:`lmifb.analyze` (sampled worst case over the physical box; common-X and parameter-dependent
certified bounds, proved by proofs_check.pdlf). Writes ``benchmarks/results/pdlf.json`` and prints the
markdown tables of docs/benchmarks.md, section "Parameter-dependent certificates".

Run: ``.venv/bin/python benchmarks/pdlf_examples.py [--starts N]``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

import lmifb

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("quanser_suspension_position", "pendulum_position", "quanser_suspension_velocity",
            "pendulum_velocity", "mimo_building_position", "mimo_building_velocity")


def _design(name: str, certificate: str) -> tuple[lmifb.Design, float]:
    doc = json.loads((ROOT / "examples" / f"{name}.json").read_text())
    doc["certificate"] = certificate
    t0 = time.perf_counter()
    design = lmifb.synthesize(lmifb.load_design(doc))
    return design, time.perf_counter() - t0


def run_example(name: str, starts: int) -> dict[str, Any]:
    out: dict[str, Any] = {"example": name}
    for certificate in ("common", "parameter-dependent"):
        try:
            design, seconds = _design(name, certificate)
        except lmifb.LmifbError as exc:
            out[certificate] = {"error": f"{type(exc).__name__}: {exc}"[:300]}
            continue
        t0 = time.perf_counter()
        wc = lmifb.analyze(design, starts=starts)
        out[certificate] = {"gamma": design.gamma, "design_s": seconds,
                            "gain_norm": float(np.linalg.norm(design.K, 2)),
                            "analysis_s": time.perf_counter() - t0,
                            "analysis": {k: v for k, v in wc.to_json().items() if k != "certificates"}}
    return out


def _f(x: Any, digits: int = 5) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def tables(rows: list[dict[str, Any]]) -> str:
    """Two markdown tables: gamma per design, and every analysed quantity."""
    lines = ["| example | gamma common-X design (printed) | its worst case sampled | its PDLF bound "
             "| gamma PD design (printed = PDLF) | its worst case sampled | design s (common / PD) |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        c, p = r.get("common", {}), r.get("parameter-dependent", {})
        if "analysis" not in c or not any(b["quantity"] == "hinf" for b in c["analysis"]["bounds"]):
            continue
        hc = next(b for b in c["analysis"]["bounds"] if b["quantity"] == "hinf")
        hp = next((b for b in p.get("analysis", {}).get("bounds", []) if b["quantity"] == "hinf"), {})
        lines.append(f"| {r['example']} | {_f(c['gamma'])} | {_f(hc['sampled'])} | "
                     f"{_f(hc['parameter_dependent'])} | {_f(p.get('gamma'))} | {_f(hp.get('sampled'))} | "
                     f"{_f(c['design_s'], 2)} / {_f(p.get('design_s'), 2)} |")
    lines += ["", "| example | ||K|| common-X design | ||K|| PD design | design s (common / PD) |",
              "|---|---:|---:|---:|"]
    for r in rows:
        c, p = r.get("common", {}), r.get("parameter-dependent", {})
        lines.append(f"| {r['example']} | {_f(c.get('gain_norm'))} | {_f(p.get('gain_norm'))} | "
                     f"{_f(c.get('design_s'), 2)} / {_f(p.get('design_s'), 2)} |")
    lines += ["", "| example | design | quantity | sampled worst | common-X bound | PDLF bound "
              "| ratio common-X | ratio PDLF | required |", "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        for certificate in ("common", "parameter-dependent"):
            for b in r.get(certificate, {}).get("analysis", {}).get("bounds", []):
                lines.append(f"| {r['example']} | {certificate} | {b['quantity']} | {_f(b['sampled'], 6)} | "
                             f"{_f(b['quadratic'], 6)} | {_f(b['parameter_dependent'], 6)} | "
                             f"{_f(b['ratio_quadratic'])} | {_f(b['ratio_parameter_dependent'])} | "
                             f"{_f(b['spec'], 6)} |")
    return "\n".join(lines)


def section(data: dict[str, Any] | None) -> list[str]:
    """The section of docs/benchmarks.md (``make_report.py``) from ``results/pdlf.json``."""
    lines = ["## 8. Parameter-dependent certificates", ""]
    if not data:
        return lines + ["_no results_", ""]
    starts = next(iter(data.values())).get("starts")
    lines += [f"`benchmarks/pdlf_examples.py` (issue 15): every shipped synthesis example designed with the "
              "common X of Theorems 1-2 and with `\"certificate\": \"parameter-dependent\"`, each gain then "
              f"analysed by `lmifb.analyze` ({starts} Sobol starts plus the box corners, bounded Nelder-Mead "
              "from the 3 best). *sampled*: the worst value attained by a plant of the physical box (a lower "
              "bound of the worst case; decay rate: an upper bound); *common-X* / *PDLF*: certified bounds "
              "of the same gain proved by proofs_check.pdlf (decay rate: lower bounds); ratio = upper / "
              "lower. The printed gamma of a common-X design is Theorem 1 with the X shared by the region "
              "LMIs; the PD design prints its PDLF-proved gamma.", ""]
    return lines + tables(list(data.values())).splitlines() + [""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=32)
    args = parser.parse_args()
    data = {}
    for name in EXAMPLES:
        data[name] = {**run_example(name, args.starts), "starts": args.starts}
        (ROOT / "benchmarks" / "results" / "pdlf.json").write_text(
            json.dumps(data, indent=1, allow_nan=False) + "\n")
    print("\n".join(section(data)))


if __name__ == "__main__":
    main()
