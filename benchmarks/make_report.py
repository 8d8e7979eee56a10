"""Regenerate ``docs/benchmarks.md`` and ``docs/figures/bench_*.png`` from ``benchmarks/results/*.json``.

Equation numbers refer to the paper cited in README.md (none are used here). Run after
``pytest benchmarks --benchmark-only`` (``make bench`` does both). Sections whose results file is missing
say so instead of failing.
"""

from __future__ import annotations

import json
import platform
import statistics
import subprocess
import sys
from collections import defaultdict
from importlib.metadata import version
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
DOC = ROOT / "docs" / "benchmarks.md"
FIGS = ROOT / "docs" / "figures"
CAP_S = 60.0

sys.path.insert(0, str(HERE))


def load(task: str) -> dict[str, Any] | None:
    path = RESULTS / f"{task}.json"
    return json.loads(path.read_text()) if path.exists() else None


def fmt(x: Any, digits: int = 3) -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        if x != x:
            return "–"
        return f"{x:.{digits}g}"
    return str(x).replace("|", "/").replace("\n", " ")


def table(header: list[str], rows: list[list[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(c) for c in r) + " |" for r in rows]
    return out + [""]


def pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_fig(fig: Any, name: str) -> str:
    FIGS.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(FIGS / name, dpi=110)
    pyplot().close(fig)
    return f"![{name}](figures/{name})"


def machine() -> list[str]:
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    except OSError:
        lscpu = ""
    keep = ("Model name", "CPU(s):", "Thread(s) per core", "Core(s) per socket", "L3 cache")
    lines = [line.strip() for line in lscpu.splitlines() if line.strip().startswith(keep)]
    pkgs = []
    for p in ("numpy", "scipy", "cvxpy", "clarabel", "scs", "cvxopt", "sdpa-python", "control", "slycot"):
        try:
            pkgs.append(f"{p} {version(p)}")
        except Exception:  # noqa: BLE001
            pkgs.append(f"{p} (not installed)")
    return (["## Machine", "", "```", *lines, f"Python {platform.python_version()} ({platform.platform()})",
             ", ".join(pkgs), "```", ""])


def certified(r: dict[str, Any]) -> bool:
    return r.get("verdict") == "certified" and r.get("total_s", 1e9) <= r.get("cap_s", CAP_S)


def stop_reason(recs: list[dict[str, Any]]) -> str:
    last = recs[-1]
    if certified(last):
        return "all sizes certified"
    reason = last.get("status", "?")
    if last.get("solver_status") and last.get("solver_status") not in reason:
        reason += f" ({last['solver_status']})"
    if last.get("status") == "optimal":
        reason = f"solved, {last.get('verdict')}: {last.get('why') or ''}"
    cap = last.get("cap_s", CAP_S)
    if last.get("wall_s", 0) > cap:
        reason += f" [wall {last['wall_s']:.0f} s > {cap:.0f} s]"
    return f"q={last['q']}: {reason}"


# -- task 1 -------------------------------------------------------------------------------------

def synthesis_scaling_section(lines: list[str]) -> list[str]:
    data = load("synthesis")
    lines += ["## 1. Synthesis scaling (mass-spring-damper chains)", ""]
    if not data:
        return lines + ["_no results (run `make bench`)_", ""]
    lines += ["Chains of q unit masses and unit springs (damping 0.05 K), uncertain masses in [0.8, 1.2] "
              "(2 vertices: mass q; 4: masses q, 1; 8: masses q, 1, q/2), disturbance force on mass 1, "
              "output [d_q; 0.1 u], objective hinf, half-plane alpha = 0.02. Each design runs in a forked "
              "child killed at its budget (60 s; 180 s for q = 30) + 60 s for certification; q grows 1, 2, "
              "3, 5, 8, 10, 15, 20, 30 and stops at the first size that is not certified within its "
              "budget. Settings are described in `benchmarks/cases.py`; `naive-clarabel` is the baseline "
              "(fresh unscaled cvxpy problem, default Clarabel), `naive-sdpa` the same problem solved by "
              "SDPA (the side-by-side formulation of the scale issue); `lmifb-default` is "
              "`synthesize(spec)` as shipped (with sdpa-python installed: SDPA first from n_aug = "
              "10, `lmifb/_solver_choice.py`).", ""]
    lines += scale_targets(data)
    by_config: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(dict)
    for key, recs in data.items():
        setting, v, act, fb = key.split("|")
        if recs:
            by_config[f"{v} {act} {fb}"][setting] = recs
    settings = sorted({s for c in by_config.values() for s in c})
    rows = []
    for cfg in sorted(by_config):
        for s in settings:
            recs = by_config[cfg].get(s)
            if recs:
                best = max([r["q"] for r in recs if certified(r)], default=0)
                rows.append([cfg, s, best or "none", stop_reason(recs)])
    lines += ["### Largest certified q and where each sweep stops", ""]
    lines += table(["vertices / actuators / feedback", "setting", "largest certified q", "stops at"], rows)
    lines += throughput(data)
    lines += ["### Every design", "", "<details><summary>all records (status, gamma, times, certified, "
              "why not)</summary>", ""]
    rows = []
    for key in sorted(data):
        for r in data[key]:
            rows.append([r["setting"], r["vertices"], r["actuators"], r["feedback"], r["q"], r["n"],
                         r.get("status"), r.get("solver_status"), r.get("solver"), r.get("gamma"),
                         r.get("total_s"), r.get("cpu_s"), r.get("solve_s"), r.get("build_s"),
                         r.get("certify_s"), r.get("verdict"), r.get("why") or r.get("note")])
    lines += table(["setting", "N", "act", "feedback", "q", "n", "status", "solver status", "solver",
                    "gamma", "total s", "CPU s", "solve s", "build s", "certify s", "verdict",
                    "why / solver note"], rows)
    lines += ["</details>", ""]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for s in settings:
        pts = sorted((r["n"], r["total_s"]) for k, recs in data.items() if k.startswith(s + "|")
                     and "|v2|end|position" in k for r in recs if r.get("total_s"))
        if pts:
            ax.plot(*zip(*pts, strict=True), marker="o", label=s)
    ax.set(xlabel="n = 2q", ylabel="total time per design [s]", yscale="log",
           title="2 vertices, actuator at the end, position feedback")
    ax.legend(fontsize=7)
    return lines + [save_fig(fig, "bench_synthesis.png"), ""]


def scale_targets(data: dict[str, Any]) -> list[str]:
    """Issue 11's chain targets, one row per configuration and size: lmifb and the baselines side by side."""
    import synthesis_scaling as ss

    out = ["### Scale targets (one actuator at the end; same run)", "",
           "Target: certified by proofs_check with the design within 60 s at q = 20 (n_aug = 41) and "
           "180 s at q = 30, for 2 and 4 vertices, position and velocity feedback; lmifb never worse "
           "than the naive baseline at any size. Each cell: outcome (the design's wall time, the design's "
           "CPU time); `largest certified q` per setting in the order of the columns.", ""]
    rows = []
    for v, act, fb in ss.TARGET_CONFIGS:
        sweeps = {s: data.get(f"{s}|v{v}|{act}|{fb}") or [] for s in ss.TARGET_SETTINGS}
        if not sweeps["lmifb-default"]:
            continue
        by_q = {s: {r["q"]: r for r in recs} for s, recs in sweeps.items()}
        best = {s: max([r["q"] for r in recs if certified(r)], default=0) for s, recs in sweeps.items()}
        for q in (20, 30):
            r = by_q["lmifb-default"].get(q)
            cells = []
            for s in ss.TARGET_SETTINGS:
                b = by_q[s].get(q)
                cells.append("not reached" if b is None else
                             f"{'certified' if certified(b) else _outcome(b)} "
                             f"({b.get('total_s') or b.get('wall_s') or 0:.0f} s wall"
                             + (f", {b['cpu_s']:.0f} s CPU)" if b.get("cpu_s") else ")"))
            worse = [s for s in ss.TARGET_SETTINGS[1:] if best[s] > best["lmifb-default"]]
            rows.append([f"v{v} {act} {fb}", q, *cells, "yes" if r is not None and certified(r) else "**no**",
                         " / ".join(str(best[s] or "none") for s in ss.TARGET_SETTINGS),
                         "no" if not worse else f"**yes** ({', '.join(worse)})"])
    out += table(["configuration", "q", *ss.TARGET_SETTINGS, "target met", "largest certified q",
                  "naive certifies a larger q"], rows)
    return out


def _outcome(r: dict[str, Any]) -> str:
    if r.get("verdict") == "certified":
        return f"certified over the {r.get('cap_s', CAP_S):.0f} s budget"
    if r.get("verdict") not in (None, "not-run"):
        return str(r["verdict"])
    return str(r.get("solver_status") or r.get("status"))


def throughput(data: dict[str, Any]) -> list[str]:
    """Certified designs per second over the designs every setting attempted, per configuration group,
    and the time ratio against the naive baseline on the designs both certified."""
    out = ["### Certified designs per second (same run)", "",
           "Over each configuration, the sweep of a setting contributes its certified designs and its "
           "whole wall time (failures included). `ratio vs baseline` is the median, over designs that "
           "both certified, of (setting wall time) / (naive-clarabel wall time).", ""]
    groups: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for key, recs in data.items():
        setting, v, act, fb = key.split("|")
        group = "solver comparison (v2 end state+position)" if (v, act) == ("v2", "end") and \
            fb in ("state", "position") else None
        groups["all configurations"][setting] += recs
        if group:
            groups[group][setting] += recs
    rows = []
    for group, by_setting in groups.items():
        base = {(r["vertices"], r["actuators"], r["feedback"], r["q"]): r
                for r in by_setting.get("naive-clarabel", [])}
        for s, recs in sorted(by_setting.items()):
            if group.startswith("all") and s not in ("naive-clarabel", "lmifb-clarabel", "lmifb-default",
                                                     "naive-sdpa"):
                continue
            wall = sum(r.get("wall_s", 0.0) for r in recs)
            n_cert = sum(certified(r) for r in recs)
            ratios = [r["wall_s"] / b["wall_s"] for r in recs
                      if certified(r) and (b := base.get((r["vertices"], r["actuators"], r["feedback"],
                                                           r["q"]))) and certified(b)]
            rows.append([group, s, len(recs), n_cert, wall, n_cert / wall if wall else None,
                         statistics.median(ratios) if ratios else None])
    return out + table(["group", "setting", "designs tried", "certified", "wall s",
                        "certified / s", "ratio vs baseline"], rows)


# -- task 2 -------------------------------------------------------------------------------------

def compleib_section(lines: list[str]) -> list[str]:
    data = load("compleib")
    lines += ["## 2. COMPleib mechanical examples", ""]
    if not data:
        return lines + ["_no results_", ""]
    lines += ["Converter: `benchmarks/compleib.py` (data copied to `benchmarks/data/`). Two vertices: "
              "the stiffness part A[q:, :q] scaled by 0.9 and 1.1; H = B1, C = C1, D = D12, G = D11; "
              "objective hinf with the alpha of the table. `lmifb-default` is `synthesize(spec)` as "
              "shipped; `naive` is the baseline of task 1 on the same design. Budget per design (forked "
              "child): 60 s for n < 40, 120 s for n >= 40 (position feedback only at that size), + 60 s "
              "for certification.", ""]
    rows, pts = [], defaultdict(list)
    for name, recs in data.items():
        by_fb = defaultdict(dict)
        for r in recs:
            by_fb[r["feedback"]][r["setting"]] = r
        for fb, d in by_fb.items():
            r, b = d.get("lmifb-default", {}), d.get("naive-clarabel", {})
            why = r.get("why") or r.get("note") or ""
            cap = r.get("cap_s", CAP_S)
            if r.get("wall_s", 0) > cap:
                why = f"over the {cap:.0f} s budget ({r['wall_s']:.0f} s) " + why
            rows.append([name, r.get("n"), r.get("alpha"), fb, r.get("status"), r.get("solver"),
                         r.get("gamma"), r.get("total_s") or r.get("wall_s"), r.get("cpu_s"),
                         "certified" if certified(r) else r.get("verdict"), why[:160],
                         "certified" if certified(b) else b.get("verdict"), b.get("total_s") or b.get("wall_s")])
            if r.get("total_s"):
                pts[fb].append((r["n"], r["total_s"]))
    lines += table(["example", "n", "alpha", "feedback", "status", "solver", "gamma", "time s", "CPU s",
                    "certified?", "why / solver note", "naive verdict", "naive s"], rows)
    run = [r for r in rows if r[4] != "skipped"]
    n_cert = sum(1 for r in run if r[9] == "certified")
    n_base = sum(1 for r in run if r[11] == "certified")
    pos = [r for r in rows if r[3] == "position"]
    pos_cert = [r[0] for r in pos if r[9] == "certified"]
    big = [r for r in pos if (r[1] or 0) >= 40]
    lines += [f"lmifb certified **{n_cert} of {len(run)}** designs run within their budget; the naive "
              f"baseline {n_base}. Position feedback (target: at least 9 of {len(pos)}, n = 40-60 within "
              f"120 s): **{len(pos_cert)} of {len(pos)}** ({', '.join(pos_cert) or 'none'}); n >= 40: "
              f"{sum(1 for r in big if r[9] == 'certified')} of {len(big)}.", ""]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for fb, p in pts.items():
        ax.plot(*zip(*sorted(p), strict=True), "o", label=fb)
    ax.set(xlabel="n", ylabel="lmifb time [s]", yscale="log", title="COMPleib, lmifb default")
    ax.legend()
    return lines + [save_fig(fig, "bench_compleib.png"), ""]


# -- tasks 3-7 ----------------------------------------------------------------------------------

def dpp_resolve_section(lines: list[str], targets: list[list[Any]]) -> list[str]:
    d = (load("dpp") or {}).get("suspension")
    lines += ["## 3. DPP re-solve (alpha sweep on the Quanser suspension)", ""]
    if not d:
        return lines + ["_no results_", ""]
    ratio_problem = d["median_fresh_problem_s"] / d["median_reuse_s"]
    ratio_synth = d["median_fresh_synthesize_s"] / d["median_reuse_s"]
    lines += [f"{len(d['alphas'])} alphas in [2, 10], r = 48, position feedback. `reuse`: one "
              "`LmiProblem` passed to `synthesize(spec, problem=...)` for every alpha (the region values "
              "are cvxpy Parameters, DPP); `fresh problem`: a new `LmiProblem` per alpha, same call; "
              "`fresh synthesize`: plain `synthesize(spec)` (two balanced solves) per alpha.", ""]
    lines += table(["variant", "median s per design", "speed-up of reuse"],
                   [["reuse (first solve, compiles)", d["first_reuse_s"], None],
                    ["reuse (alphas 2..20)", d["median_reuse_s"], None],
                    ["fresh problem", d["median_fresh_problem_s"], ratio_problem],
                    ["fresh synthesize", d["median_fresh_synthesize_s"], ratio_synth]])
    same = sum(1 for a, b in zip(d["reuse_gamma"], d["fresh_gamma"], strict=True)
               if (a is None) == (b is None) and (a is None or abs(a - b) <= 1e-3 * abs(b)))
    lines += [f"gamma of reuse and fresh problem agree (1e-3 relative, or both infeasible) on {same} of "
              f"{len(d['alphas'])} alphas.", ""]
    targets.append(["3: DPP re-solve >= 3x faster than a fresh problem", f"{ratio_problem:.2f}x",
                    ratio_problem >= 3])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label in (("reuse_s", "reuse"), ("fresh_problem_s", "fresh problem"),
                       ("fresh_synthesize_s", "fresh synthesize")):
        ax.plot(d["alphas"], d[key], "o-", label=label)
    ax.set(xlabel="alpha", ylabel="time per design [s]", title="Quanser suspension alpha sweep")
    ax.legend()
    return lines + [save_fig(fig, "bench_dpp.png"), ""]


def hinf_vs_ab13dd_section(lines: list[str], targets: list[list[Any]]) -> list[str]:
    d = (load("hinf") or {}).get("suite")
    lines += ["## 4. Exact H-infinity norm: proofs_check.hinf.hinf_norm vs slycot AB13DD", ""]
    if not d:
        return lines + ["_no results_", ""]
    rows, records, run = d["rows"], d["records"], d.get("run") or {}
    if run:
        lines += [f"Run of {run['start_utc']} (load average {run['load_average_start']:.1f} at the start, "
                  f"{run['load_average_end']:.1f} at the end, from other work on the 2 cores; "
                  f"OPENBLAS_NUM_THREADS={run['blas_threads']}; the load includes the other benchmark "
                  "process of the same run, see the notes at the top)."
                  + (f" 'before' is proofs_check as of git revision {run['baseline_rev']}, timed in the "
                     "same interleaved loop." if run.get("baseline_rev") else ""), ""]
    lines += ["`benchmarks/hinf_suite.py`: random stable systems (spectrum shifted to max Re = "
              "-(0.1 + U(0,1))) and lightly damped mass-spring chains (masses and springs U(0.5, 2), "
              "damping c K with c log-uniform in [1e-4, 1e-2]), SISO and 4x4, "
              f"{rows[0]['systems']} systems per row. For each system, `hinf_norm` with its certified "
              "bracket (requested rtol 1e-9), AB13DD (tol 1e-10) and one dense eigenvalue computation of "
              "the 2n x 2n Hamiltonian at the level of the norm are timed interleaved (minimum of "
              f"{run.get('repeats', 5)} rounds: the machine is shared); the row shows medians over the systems, ratios are "
              "medians of the per-system ratios. Where the two norms differ by more than 1e-9, mpmath "
              "evaluates sigma_max at both peak frequencies (the referee; 'refereed' is the difference "
              "to that). A failure is an exception, a stability verdict other than stable, a certified "
              "bracket wider than 1e-9, or a bracket that mpmath contradicts.", ""]
    before = all("baseline_ms" in r for r in rows)
    lines += table(["n", "family", "systems", "failures", "hinf_norm ms", "AB13DD ms", "ratio",
                    "one Hamiltonian eig ms", "ratio to eig", "worst rel. diff to AB13DD",
                    "worst refereed", "worst rtol", "max iterations"]
                   + (["before ms", "speed-up vs before"] if before else []),
                   [[r["n"], r["family"], r["systems"], r["failures"], r["ours_ms"], r["ab13dd_ms"],
                     r["ratio_ab13dd"], r["eig_ms"], r["ratio_eig"], r["worst_rel_diff"],
                     r["worst_rel_diff_refereed"], r["worst_rtol"], r["max_iterations"]]
                    + ([r["baseline_ms"], r["ratio_baseline"]] if before else [])
                    for r in rows])
    failures = [r for r in records if r.get("failure")]
    refereed = [r for r in records if r.get("referee")]
    if refereed:
        worst_ab = max(abs(r["referee"]["ab13dd_error"]) for r in refereed)
        lines += [f"Refereed by mpmath: {len(refereed)} systems; on each, hinf_norm's value agrees with "
                  "sigma_max at its frequency and AB13DD's reported gain differs from sigma_max at its "
                  f"own frequency by up to {worst_ab:.2g} (AB13DD's evaluation error).", ""]
    worst = max(r["worst_rel_diff_refereed"] for r in rows)
    by_n: dict[int, list[float]] = defaultdict(list)
    for r in rows:
        by_n[r["n"]].append(r["ratio_ab13dd"])
    slow = [f"n={r['n']} {r['family']} ({r['ratio_ab13dd']:.2f}x)" for r in rows if r["ratio_ab13dd"] > 2]
    lines += [f"{len(records)} systems, {len(failures)} failures"
              + (": " + "; ".join(f"{r['family']} n={r['n']} seed={r['seed']}: {r['failure']}"
                                  for r in failures[:10]) if failures else "") + ".",
              f"Worst relative difference to the refereed norm {worst:.2g} (to AB13DD's value "
              f"{max(r['worst_rel_diff'] for r in rows):.2g}).",
              f"Rows slower than 2x AB13DD (median): {', '.join(slow) or 'none'}.",
              "Rows above 5x one Hamiltonian eig (median): "
              + (", ".join(f"n={r['n']} {r['family']} ({r['ratio_eig']:.2f}x)" for r in rows
                           if r["ratio_eig"] > 5) or "none")
              + ". The measured causes are in the profile of the last section.", ""]
    targets.append(["4: zero failures", f"{len(failures)} of {len(records)}", not failures])
    targets.append(["4: agreement 1e-9 on every system (refereed)", f"worst {worst:.2g}",
                    worst <= 1e-9])
    targets.append(["4: median within 2x of AB13DD in every row",
                    f"worst row {max(r['ratio_ab13dd'] for r in rows):.2f}x", not slow])
    targets.append(["4: median within 5x one Hamiltonian eig in every row",
                    f"worst row {max(r['ratio_eig'] for r in rows):.2f}x",
                    all(r["ratio_eig"] <= 5 for r in rows)])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for family, mark in zip(sorted({r["family"] for r in rows}), "osd^", strict=False):
        p = [(r["n"], r["ratio_ab13dd"]) for r in rows if r["family"] == family]
        ax.plot(*zip(*p, strict=True), mark + "-", label=family)
    ax.axhline(2, color="k", ls="--", lw=0.8)
    ax.set(xlabel="n", ylabel="median time(hinf_norm) / time(AB13DD)", yscale="log", xscale="log")
    ax.legend()
    lines += [save_fig(fig, "bench_hinf.png"), ""]
    return certificate_cost_lines(lines)


def certificate_cost_lines(lines: list[str]) -> list[str]:
    d = (load("hinf") or {}).get("certificate")
    if not d:
        return lines
    rows = d["rows"]
    base = d.get("baseline_rev")
    lines += ["**A certificate's H-infinity work** (`hinf_suite.certificate_cost`): `check_hinf` on 4 "
              "vertices (the certified bracket of each, and the frequency-grid lower bound of its "
              "`hinf-grid` check) plus `hinf_norm_many` on 50 simplex points, against AB13DD on the same "
              f"54 systems (one norm each, no second method); {rows[0]['seeds']} seeds per row, "
              "medians, minimum of interleaved rounds"
              + (f"; 'before' is proofs_check as of {base}, timed in the same loop" if base else "")
              + ".", ""]
    lines += table(["n", "family", "proofs_check ms", "AB13DD ms", "ratio"]
                   + (["before ms", "speed-up vs before"] if base else []),
                   [[r["n"], r["family"], r["ours_ms"], r["ab13dd_ms"], r["ratio_ab13dd"]]
                    + ([r["baseline_ms"], r["speedup"]] if base else []) for r in rows])
    return lines + [""]


def grid_eigenvalues_section(lines: list[str]) -> list[str]:
    d = load("grid")
    lines += ["## 5. Gridded eigenvalues (10^4 simplex points, 4 vertices)", ""]
    if not d:
        return lines + ["_no results_", ""]
    rows = [[r["n"], r["points"], r["vectorized_pps"], r["loop_pps"], r["speedup"]]
            for r in sorted(d.values(), key=lambda r: r["n"])]
    lines += table(["n", "points", "vectorized points/s", "Python loop points/s", "speed-up"], rows)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r[0] for r in rows], [r[2] for r in rows], "o-", label="np.linalg.eigvals on a stack")
    ax.plot([r[0] for r in rows], [r[3] for r in rows], "s-", label="Python loop")
    ax.set(xlabel="n", ylabel="points / s", yscale="log")
    ax.legend()
    return lines + [save_fig(fig, "bench_grid.png"), ""]


def exact_ldl_section(lines: list[str]) -> list[str]:
    d = load("exact")
    lines += ["## 6. Exact rational LDL^T (proofs_check.exact.prove_negative_definite)", ""]
    if not d:
        return lines + ["_no results_", ""]
    rows = [[r["n"], r["bits"], r["exact_s"], r["eigvalsh_s"], r["ratio"], r["status"]]
            for r in sorted(d.values(), key=lambda r: r["n"])]
    lines += ["One n x n negative definite block with full 53-bit float entries (an LMI (14)-like "
              "He(A X) matrix); baseline: float `np.linalg.eigvalsh` of the same matrix.", ""]
    lines += table(["n", "entry bits", "exact s", "eigvalsh s", "ratio", "status"], rows)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog([r[0] for r in rows], [r[2] for r in rows], "o-")
    ax.set(xlabel="n", ylabel="exact LDL^T time [s]")
    return lines + [save_fig(fig, "bench_exact.png"), ""]


def command_line_section(lines: list[str], targets: list[list[Any]]) -> list[str]:
    d = load("cli")
    lines += ["## 7. Command line", ""]
    if not d:
        return lines + ["_no results_", ""]
    base = d.get("baselines", {})
    floor = base.get("import cvxpy, control, matplotlib", {}).get("wall_s")
    rows = [[k, v["wall_s"], v.get("peak_rss_mb"), v["exit_code"]] for k, v in base.items()]
    verifies = {k[len("verify "):]: v for k, v in d.items() if k.startswith("verify ")}
    for name, v in sorted(verifies.items()):
        rows.append([f"lmifb-verify {name} (HTML+PDF)", v["wall_s"], v.get("peak_rss_mb"),
                     v["exit_code"]])
    lines += ["Best of 2 runs each, `/usr/bin/time -v`. Baselines in the same run: bare interpreter "
              "and the import floor (`import cvxpy, control, matplotlib`); where given, each verify run "
              "is paired with a floor run just before it, and the ratio is the median over the pairs.", ""]
    for row, (_name, v) in zip(rows[len(base):], sorted(verifies.items()), strict=True):
        row += [v.get("cpu_s"), v.get("ratio_wall_to_floor"), v.get("ratio_cpu_to_floor")]
    for row, v in zip(rows, base.values(), strict=False):
        row += [v.get("cpu_s"), None, None]
    lines += table(["command", "wall s", "peak RSS MB", "exit code", "CPU s", "wall / floor", "CPU / floor"],
                   rows)
    rows = [[v["command"], v["wall_s"], v.get("import_total_ms"), ", ".join(v["heavy_imports"]) or "none"]
            for k, v in d.items() if k.startswith("startup ")]
    lines += table(["command", "wall s", "top-level import ms (-X importtime)", "heavy imports"], rows)
    pend = verifies.get("pendulum_position.json")
    if pend:
        targets.append(["7: pendulum end to end (report included) < 3 s",
                        f"{pend['wall_s']:.2f} s (import floor {fmt(floor)} s)", pend["wall_s"] < 3])
    for name, bound in (("pendulum_position.json", 1.5), ("quanser_suspension_position.json", 2.0)):
        v = verifies.get(name, {})
        if v.get("ratio_wall_to_floor") is not None:   # judged on the larger: load stretches either
            worst = max(v["ratio_wall_to_floor"], v.get("ratio_cpu_to_floor") or 0.0)
            targets.append([f"7: lmifb-verify {name} (HTML, PDF, simulations) <= {bound:g}x the import floor",
                            f"{v['ratio_wall_to_floor']:.2f}x wall, {fmt(v.get('ratio_cpu_to_floor'))}x CPU "
                            "(median of runs paired with the floor)", worst <= bound])
    rss = max((v.get("peak_rss_mb") or 0) for v in verifies.values()) if verifies else None
    targets.append(["7: peak RSS < 400 MB (every example)", f"max {fmt(rss)} MB", rss is not None and rss < 400])
    heavy = [v for k, v in d.items() if k.startswith("startup ") and v["heavy_imports"]]
    targets.append(["7: `lmifb --help` / `lmifb schema` import no cvxpy/control/matplotlib",
                    "clean" if not heavy else "imports heavy packages", not heavy])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    names = sorted(verifies)
    ax.barh(names, [verifies[n]["wall_s"] for n in names])
    ax.axvline(3, color="k", ls="--", lw=0.8)
    ax.set(xlabel="lmifb-verify wall time [s]")
    return lines + [save_fig(fig, "bench_cli.png"), ""]


def sweep_throughput_section(lines: list[str], targets: list[list[Any]]) -> list[str]:
    """Section 9: lmifb sweep points per second, sequential / local workers / Dask, same run; the
    re-use of one compiled problem per worker against fresh designs."""
    data = load("sweep")
    if not data:
        return lines
    reuse = data.pop("reuse", None)
    base = (data.get("sequential") or {}).get("seconds")
    rows = [[name, d["seconds"], d["points_per_second"], (base / d["seconds"]) if base else None]
            for name, d in data.items()]
    lines += ["## 9. Sweep throughput (`lmifb sweep`, issue 15.3)", "",
              "`benchmarks/test_bench_sweep.py`: 8 points of the pendulum (alpha = 1..4 x position/velocity), "
              "each designed and certified; the three executors give identical rows (asserted). The Dask "
              "row includes starting a 2-worker LocalCluster.", ""]
    lines += table(["executor", "wall s", "points / s", "vs sequential"], rows)
    if reuse:                                  # main() keeps the list it passed, not the return value
        lines += [""] + sweep_reuse_lines(reuse, targets)
    return lines


def sweep_reuse_lines(d: dict[str, Any], targets: list[list[Any]]) -> list[str]:
    """Design time per point of a region sweep re-using one compiled problem per worker."""
    per_design = d["median_fresh_design_s"] / d["median_reuse_design_s"]
    amortized = statistics.median(d["fresh_design_s"]) / d["mean_reuse_design_s"]
    pairs = [(f, r) for f, r in zip(d["gamma_rows_fresh"], d["gamma_rows_reuse"], strict=True)
             if f is not None and r is not None]
    worse = max(((r - f) / f for f, r in pairs), default=None)
    better = max(((f - r) / f for f, r in pairs), default=None)
    lower = sum(1 for f, r in pairs if r <= f * (1 + 1e-6))
    lines = [f"**Re-use in region sweeps** (`lmifb sweep --alpha`, {d['example']}, {len(d['alphas'])} alphas "
             f"in [{d['alphas'][0]:g}, {d['alphas'][-1]:g}], r = 48). `fresh`: `synthesize(spec)` per point "
             "(two builds, two balanced solves and a centring); `re-use`: one `LmiProblem` per worker in the "
             "coordinates of the sweep's middle point (DPP), one solve per point without centring "
             "(`lmifb/cli/_sweep_reuse.py`); a point is kept only if self-checked and certified, else it is "
             "designed fresh. The first re-use pays the reference point's fresh design and the compilation.", ""]
    lines += table(["variant", "median s per design", "speed-up of re-use"],
                   [["fresh synthesize", d["median_fresh_design_s"], None],
                    ["re-use (first point, builds)", d["first_reuse_design_s"], None],
                    ["re-use (other points)", d["median_reuse_design_s"], per_design],
                    ["re-use (mean, first point included)", d["mean_reuse_design_s"], amortized]])
    lines += ["", f"Verdicts identical on {sum(1 for o in d['outcomes'] if o)} of {len(d['outcomes'])} points "
              f"(asserted); gamma of re-use <= fresh (1e-6 relative) on {lower} of {len(pairs)} certified points; "
              f"re-use above fresh by at most {fmt(worse)} relative, below it by up to {fmt(better)} (a fresh "
              "design is centred within 1 % of the optimal mu, i.e. 0.5 % of gamma, and may take another "
              f"path). The whole sweep with certificates, sequentially: {d['sweep_fresh_s']:.1f} s fresh, "
              f"{d['sweep_reuse_s']:.1f} s with re-use (proofs_check's certificate is the rest of each point).", ""]
    targets.append(["sweep re-solve >= 3x faster per design than fresh builds",
                    f"{per_design:.1f}x ({amortized:.1f}x with the first build)", per_design >= 3])
    return lines


PROFILE = Path(__file__).resolve().parent / "PROFILES.md"
NOTES = Path(__file__).resolve().parent / "NOTES.md"


def main() -> int:
    lines = ["# Benchmarks", "", "Generated by `make bench` (`benchmarks/make_report.py` from "
             "`benchmarks/results/*.json`); do not edit by hand. Times are medians where repeated; "
             "every result is stated against a baseline measured in the same run. The machine has 2 "
             "cores and is noisy.", ""]
    lines += machine()
    targets: list[list[Any]] = []
    body: list[str] = []
    synthesis_scaling_section(body)
    compleib_section(body)
    dpp_resolve_section(body, targets)
    hinf_vs_ab13dd_section(body, targets)
    grid_eigenvalues_section(body)
    exact_ldl_section(body)
    command_line_section(body, targets)
    body += __import__("pdlf_examples").section(load("pdlf"))
    sweep_throughput_section(body, targets)
    body += __import__("riccati_campaign").section(load("riccati_campaign"), targets)
    lines += ["## Targets", ""]
    lines += table(["target", "measured", "met"],
                   [[t, m, "yes" if ok else "**no**"] for t, m, ok in targets])
    if NOTES.exists():
        lines += ["", NOTES.read_text().strip(), ""]
    lines += body
    if PROFILE.exists():
        lines += [PROFILE.read_text().strip(), ""]
    DOC.write_text("\n".join(lines) + "\n")
    print(f"wrote {DOC.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
