"""Reproduce Section V of the paper: designs, audits of the published gains, simulations, figures.

Equation numbers refer to the paper cited in README.md.

``python -m lmifb.reproduce --out docs/figures [--low-res] [--doc docs/reproduction.md]`` (``make
reproduce``) runs every shipped example the way ``lmifb-verify`` does -- design (or audit), the design
file's simulations, certification by :mod:`proofs_check` -- plus the open-loop chirp runs of Figs. 23-24
and the suspension performance-output alternatives; then writes the PNG figures corresponding to
Figs. 7-12, 15-18 and 23-24, ``summary.json`` (machine readable) and ``docs/reproduction.md`` (from the
template in :mod:`lmifb.reproduce._template`). Every number in the document comes from this run.

Like the CLI this is a wiring script: it uses the public APIs of the design core, of
:mod:`lmifb.simulation`, of :mod:`proofs_check` and the outcome table of :mod:`lmifb.cli`; matplotlib is
imported lazily by :mod:`lmifb.reproduce._figures`. ``--low-res`` shortens every simulated time span (factor
:data:`LOW_RES_FACTOR`), caps the samples and skips the output alternatives, so CI exercises the whole
path in seconds.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

import proofs_check
from lmifb.cli import exit_code, outcome_of
from lmifb.design_file import load_design, read_json_file
from lmifb.errors import InfeasibleError, LmifbError
from lmifb.pipeline import design
from lmifb.simulation import simulate
from lmifb.spec import Feedback

from ._document import render_document
from ._figures import write_figures

LOW_RES_FACTOR = 0.3
LOW_RES_SAMPLES = 300
EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"

# (key, our design file, audit file with the paper's published gain)
PAPER_PAIRS = [
    ("pendulum_position", "pendulum_position.json", "pendulum_position_paper_gain.json"),
    ("pendulum_velocity", "pendulum_velocity.json", "pendulum_velocity_paper_gain.json"),
    ("quanser_suspension_position", "quanser_suspension_position.json",
     "quanser_suspension_position_paper_gain.json"),
    ("quanser_suspension_velocity", "quanser_suspension_velocity.json",
     "quanser_suspension_velocity_paper_gain.json"),
]
VARIANTS = ["pendulum_upright_position.json", "mimo_building_position.json", "mimo_building_velocity.json"]

# Performance outputs tried for the suspension (the paper does not state its own), Eqs. (61)-(62).
SUSPENSION_OUTPUTS: dict[str, dict[str, list[list[Any]]]] = {
    "suspension travel zs - zus": {"C": [[1, 0, 0, 0]], "D": [[0]], "G": [[0]]},
    "body position zs - zr": {"C": [[1, 1, 0, 0]], "D": [[0]], "G": [[0]]},
    "tire deflection zus - zr": {"C": [[0, 1, 0, 0]], "D": [[0]], "G": [[0]]},
    "[travel; tire deflection] = d (shipped, position)": {"C": [[1, 0, 0, 0], [0, 1, 0, 0]], "D": [[0], [0]], "G": [[0], [0]]},
    "velocities [dzs; dzus] (shipped, velocity)": {"C": [[0, 0, 1, 0], [0, 0, 0, 1]], "D": [[0], [0]], "G": [[0], [0]]},
    "body acceleration zs''": {"C": [["-ks/Ms", 0, "-bs/Ms", "bs/Ms"]], "D": [["1/Ms"]], "G": [[0]]},
}

def read_example(name: str, low_res: bool) -> dict[str, Any]:
    """The design file ``examples/<name>`` as plain JSON, shortened when ``low_res``."""
    raw = read_json_file(EXAMPLES_DIR / name)
    return shorten(raw) if low_res else raw


def shorten(raw: dict[str, Any], factor: float = LOW_RES_FACTOR) -> dict[str, Any]:
    """Scale every time span of the scenarios by ``factor`` and cap their samples (``--low-res``)."""
    out = copy.deepcopy(raw)
    for scenario in out.get("simulations") or []:
        scenario["duration"] = factor * float(scenario["duration"])
        if "closed_loop_from" in scenario:
            scenario["closed_loop_from"] = factor * float(scenario["closed_loop_from"])
        disturbance = scenario.get("disturbance") or {}
        if disturbance.get("type") == "chirp":
            disturbance["duration"] = factor * float(disturbance["duration"])
        scenario["samples"] = min(int(scenario.get("samples", 2000)), LOW_RES_SAMPLES)
    return out


def run_design_file(raw: dict[str, Any], *, simulate_and_certify: bool = True) -> dict[str, Any]:
    """Design (or audit), simulate and certify one design file, as ``lmifb-verify`` does.

    Returns ``{"doc": results document or None, "exit_code", "verdict", "error"}``.
    """
    try:
        doc = design(load_design(raw)).to_json()
    except LmifbError as exc:
        outcome = outcome_of(exc, raw)
        error = f"infeasible: {exc}" if isinstance(exc, InfeasibleError) else str(exc)
        return {"doc": None, "exit_code": exit_code(outcome), "verdict": outcome.value, "error": error}
    if not simulate_and_certify:
        return {"doc": doc, "exit_code": None, "verdict": None, "error": None}
    doc["simulations"] = simulate_scenarios(doc)
    doc["certificate"] = proofs_check.verify(json.loads(json.dumps(doc))).to_json()
    verdict = doc["certificate"]["verdict"]
    return {"doc": doc, "exit_code": exit_code(verdict), "verdict": verdict, "error": None}


def simulate_scenarios(doc: dict[str, Any]) -> list[dict[str, Any]] | None:
    """Every run of every scenario of the design, or None when it has none (as ``lmifb-verify``)."""
    scenarios = doc["design"].get("scenarios") or []
    return [run for sc in scenarios for run in simulate(doc, sc)["runs"]] if scenarios else None


def open_loop_document(doc: dict[str, Any]) -> dict[str, Any]:
    """The same plant with ``u = 0``: a zero state-feedback controller (for Figs. 23-24)."""
    plant = doc["plant"]
    n, m = plant["n"], plant["m"]
    out = {key: doc[key] for key in ("plant", "design")}
    out["gain"] = {"K": [[0.0] * n for _ in range(m)]}
    out["controller"] = {"kind": "state", "Ac": [], "Bc": [], "Cc": [[] for _ in range(m)],
                         "Dc": [[0.0] * n for _ in range(m)]}
    return out


def open_loop_runs(doc: dict[str, Any], raw: dict[str, Any]) -> list[dict[str, Any]]:
    """Open-loop runs of every chirp scenario of ``raw`` (same plant points, same road)."""
    runs = []
    for scenario in raw.get("simulations") or []:
        if (scenario.get("disturbance") or {}).get("type") != "chirp":
            continue
        runs += simulate(open_loop_document(doc), {**scenario, "name": f"open-loop {scenario['name']}",
                                                   "closed_loop_from": 0.0})["runs"]
    return runs


def closed_loop_poles(doc: dict[str, Any]) -> list[list[list[float]]]:
    """Eigenvalues of ``A_aug,i - B_aug,i K`` per vertex, as ``[re, im]`` pairs sorted by real part."""
    K = np.asarray(doc["gain"]["K"], dtype=float)
    out = []
    for vertex in doc["augmented"]["vertices"]:
        eig = np.linalg.eigvals(np.asarray(vertex["A"]) - np.asarray(vertex["B"]) @ K)
        ordered = sorted(eig, key=lambda s: (-s.real, -s.imag))
        out.append([[float(s.real), float(s.imag)] for s in ordered])
    return out


def hinf_at_vertices(doc: dict[str, Any]) -> float | None:
    """Largest exact H-infinity norm over the vertices (proofs_check's level-set method), or None."""
    plant = doc["plant"]
    if not plant["p"] or not plant["ny"]:
        return None
    data = proofs_check.parse_result(json.loads(json.dumps(doc)))
    worst = 0.0
    for vertex in data.vertices:
        loop = proofs_check.closed_loop(data.feedback, vertex, data.K)
        worst = max(worst, float(proofs_check.hinf_norm(loop.A, loop.H, loop.C, loop.G).value))
    return worst


def _worst_margins(cert: dict[str, Any]) -> dict[str, dict[str, Any]]:
    worst: dict[str, dict[str, Any]] = {}
    for check in cert["checks"]:
        margin = check["margin"] if isinstance(check["margin"], (int, float)) else None
        current = worst.get(check["family"])
        if current is None or (margin is not None and (current["margin"] is None or margin < current["margin"])):
            worst[check["family"]] = {"margin": margin, "id": check["id"], "status": check["status"]}
    return worst


def _run_summary(run: dict[str, Any]) -> dict[str, Any]:
    metrics = run["metrics"]
    return {"name": run["name"], "plant_point": run["plant_point"], "peak_u": metrics["peak_u"],
            "u_max": metrics["u_max"], "peak_u_within_limit": metrics["peak_u_within_limit"],
            "settling_time_s": metrics["settling_time_s"], "overshoot": metrics["overshoot"],
            "reference_time_s": metrics["reference_time_s"],
            "max_abs_difference": run["max_abs_difference"]}


def summarize(file: str, outcome: dict[str, Any]) -> dict[str, Any]:
    """Plain summary of one example: verdict, gain, gamma, poles, margins, simulation metrics."""
    doc = outcome["doc"]
    entry: dict[str, Any] = {"file": file, "verdict": outcome["verdict"], "exit_code": outcome["exit_code"],
                             "error": outcome["error"]}
    if doc is None:
        return entry
    cert = doc["certificate"]
    audit_hinf = next((c for c in cert["checks"] if c["id"] == "lyapunov.hinf"), None)
    entry.update({
        "name": doc["name"], "mode": doc["design"]["mode"], "feedback": doc["design"]["feedback"],
        "objective": doc["design"]["objective"], "region": doc["design"]["region"],
        "K": doc["gain"]["K"], "gamma_lmi": (doc.get("lmi") or {}).get("gamma"),
        "gamma_brl_audit": (audit_hinf or {}).get("evidence", {}).get("gamma_certified"),
        "hinf_norm_vertices": hinf_at_vertices(doc), "poles": closed_loop_poles(doc),
        "vertex_parameters": (doc["plant"].get("parametric") or {}).get("vertex_parameters"),
        "failed": cert["failed"], "inconclusive": cert["inconclusive"],
        "failed_margins": {c["id"]: c["margin"] for c in cert["checks"] if c["status"] != "pass"},
        "worst_margins": _worst_margins(cert),
        "simulations": [_run_summary(run) for run in doc.get("simulations") or []],
    })
    return entry


def output_alternatives(low_res: bool) -> list[dict[str, Any]]:
    """Theorem 1 + 2 synthesis of both suspension designs for each output of SUSPENSION_OUTPUTS."""
    chosen = list(SUSPENSION_OUTPUTS)[:1] if low_res else list(SUSPENSION_OUTPUTS)
    rows = []
    for label in chosen:
        row: dict[str, Any] = {"output": label}
        for feedback in (Feedback.POSITION, Feedback.VELOCITY):
            raw = read_example(f"quanser_suspension_{feedback.value}.json", low_res)
            raw.pop("simulations", None)
            raw["output"] = {**SUSPENSION_OUTPUTS[label], "names": [f"y{i + 1}" for i in
                                                                     range(len(SUSPENSION_OUTPUTS[label]["C"]))]}
            outcome = run_design_file(raw, simulate_and_certify=False)
            doc = outcome["doc"]
            row[feedback.value] = {"gamma": None if doc is None else doc["lmi"]["gamma"],
                             "hinf_norm_vertices": None if doc is None else hinf_at_vertices(doc),
                             "error": outcome["error"]}
        rows.append(row)
    return rows


def run_all(low_res: bool, log=print) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """Every example, the open-loop runs and the output study: ``(summary, documents by file)``."""
    docs: dict[str, dict[str, Any]] = {}
    examples: dict[str, dict[str, Any]] = {}
    files = [f for _, ours, audit in PAPER_PAIRS for f in (ours, audit)] + VARIANTS
    for file in files:
        raw = read_example(file, low_res)
        outcome = run_design_file(raw)
        examples[file] = summarize(file, outcome)
        log(f"{file}: {outcome['verdict']} (exit {outcome['exit_code']})")
        if outcome["doc"] is not None:
            docs[file] = outcome["doc"]
            if file.startswith("quanser_suspension"):
                docs[file]["open_loop_runs"] = open_loop_runs(outcome["doc"], raw)
    summary = {"schema": "lmifb/reproduction/v1", "low_res": low_res,
               "time_factor": LOW_RES_FACTOR if low_res else 1.0,
               "pairs": [{"key": k, "ours": o, "paper_gain": a} for k, o, a in PAPER_PAIRS],
               "variants": VARIANTS, "examples": examples,
               "suspension_outputs": output_alternatives(low_res)}
    return summary, docs


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m lmifb.reproduce", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs/figures", help="folder for the PNG figures and summary.json")
    p.add_argument("--doc", default=None, help="markdown file to regenerate (default: <out>/../reproduction.md)")
    p.add_argument("--low-res", action="store_true", help="short runs, few samples, no output study (CI)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns 0 when everything was written (the verdicts themselves are data)."""
    args = parser().parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary, docs = run_all(args.low_res, log=lambda msg: print(msg, file=sys.stderr))
    summary["figures"] = write_figures(docs, summary, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    doc_path = Path(args.doc) if args.doc else out.parent / "reproduction.md"
    doc_path.write_text(render_document(summary, docs, figure_dir=out, doc_dir=doc_path.parent))
    print(f"figures and summary.json in {out}/, document {doc_path}")
    return 0
