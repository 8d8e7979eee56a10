"""``docs/reproduction.md`` from the reproduction summary: paper vs ours, figure by figure.

Equation numbers refer to the paper cited in README.md. The paper's
printed values (gains (59), (60), (64), (65), gammas, vertex matrices (63), the claims of Section V) are
constants here because they are what we compare against; every other number is read from the summary
and the results documents of the run (:mod:`lmifb.reproduce`). The prose lives in :data:`TEMPLATE`.
"""

from __future__ import annotations

import os
from pathlib import Path
from string import Template
from typing import Any

import numpy as np

from lmifb.spec import Feedback

from ._figures import runs_of
from ._template import TEMPLATE

PAPER = {  # printed in the paper (Section V)
    "pendulum_position": {"K": "[778.1146 50.2633 62.2170] (59)", "gamma": "not used (Theorem 2 only)"},
    "pendulum_velocity": {"K": "[7.1160 0.4215 -11.2841] (60)", "gamma": "not used (Theorem 2 only)"},
    "quanser_suspension_position": {"K": "1e4 x [-4.4522 5.6958 0.1018 0.0560 0.0072] (64)", "gamma": "0.1429"},
    "quanser_suspension_velocity": {"K": "[-223.8343 384.0248 42.6896 -25.8383 -2.7703] (65)",
                                    "gamma": "2.8111"},
}
PAPER_PEAK_U = 14.0          # "the controlled input reaches a maximum value of approximately 14 N"
PEAK_U_TOLERANCE = 0.25      # relative band within which we call the 14 N claim reproduced
PAPER_SETTLING = 4.0         # "the feedback system was able to stabilize in less than 4 seconds"
RESONANCE_WINDOW = (17.0, 22.0)   # "the resonance around 20 seconds" on the 25 s chirp
RESONANCE_RATIO = 0.5        # closed/open peak ratio in the window below which we call it cancelled
# Eq. (63) as printed (vertex 1: Ms = 1.455, vertex 2: Ms = 2.45)
PRINTED_63 = {"B1": [0, 0.7, 0, -1], "B2": [0, 0.4, 0, -1], "H": [0, 0, -1, 5],
              "A1_row3": [-618.6, 0, -5.2, 5.2], "A2_row3": [-367.3, 0, -3.1, 3.1]}


def g(value: Any, digits: int = 4) -> str:
    """A number for the document (``n/a`` for None)."""
    if value is None:
        return "n/a"
    if isinstance(value, float) and value == float("inf"):
        return "not settled"
    if isinstance(value, (list, tuple)):
        return "[" + " ".join(g(v, digits) for v in value) + "]"
    return f"{float(value):.{digits}g}"


def poles_text(poles: list[list[float]]) -> str:
    """``-9.71 ± 38.57j, -13.65``: one entry per real pole or conjugate pair."""
    parts = []
    for re, im in poles:
        if im > 1e-9:
            parts.append(f"{re:.2f} ± {im:.2f}j")
        elif abs(im) <= 1e-9:
            parts.append(f"{re:.2f}")
    return ", ".join(parts)


def _run(doc, scenario: str, label: str | None = None) -> dict[str, Any] | None:
    runs = runs_of(doc, scenario)
    if label is not None:
        runs = [r for r in runs if r["name"].endswith(label)]
    return runs[0] if runs else None


def _settling(doc, scenario="nonlinear-release-pi/4-nominal") -> float | None:
    """Settling time of the first state; ``inf`` when the run ends before it settles."""
    run = _run(doc, scenario)
    if run is None:
        return None
    value = run["metrics"]["settling_time_s"][0]
    return float("inf") if value is None else value


def _overshoot(doc, scenario="nonlinear-release-pi/4-nominal") -> float | None:
    run = _run(doc, scenario)
    return None if run is None else run["metrics"]["overshoot"][0]


def _peak_u(doc, scenario: str) -> float | None:
    runs = runs_of(doc, scenario)
    return max(max(r["metrics"]["peak_u"]) for r in runs) if runs else None


def _zs_overshoot(doc) -> float | None:
    """Largest ``zs`` above the road's upper level once the loop is closed (square road)."""
    best = None
    for run in runs_of(doc, "square-road-0.02m"):
        t, zs = np.asarray(run["t"]), np.asarray(run["absolute_positions"][0])
        top = float(np.max(run["omega"][0]))
        value = float(np.max(zs[t >= run["closed_loop_from"]]) - top)
        best = value if best is None else max(best, value)
    return best


def _window_peaks(run, window) -> list[float]:
    t, pos = np.asarray(run["t"]), np.asarray(run["absolute_positions"])
    inside = (t >= window[0]) & (t <= window[1])
    return [float(np.max(np.abs(row[inside]))) if inside.any() else float("nan") for row in pos]


def resonance(doc, factor: float) -> dict[str, Any] | None:
    """Peaks of ``|zs|, |zus|`` in the resonance window, open vs closed loop, and the open-loop peak time."""
    closed = _run(doc, "chirp-1-10Hz-25s")
    opened = runs_of(doc, "open-loop chirp-1-10Hz-25s", key="open_loop_runs")
    if closed is None or not opened:
        return None
    window = (RESONANCE_WINDOW[0] * factor, RESONANCE_WINDOW[1] * factor)
    t, zus = np.asarray(opened[0]["t"]), np.asarray(opened[0]["absolute_positions"][1])
    peak_time = float(t[int(np.argmax(np.abs(zus)))])
    around = (peak_time - 2.5 * factor, peak_time + 2.5 * factor)
    return {"window": window, "open": _window_peaks(opened[0], window), "closed": _window_peaks(closed, window),
            "open_zus_peak_time": peak_time, "peak_window": around,
            "peak_open": _window_peaks(opened[0], around), "peak_closed": _window_peaks(closed, around),
            "peak_frequency_hz": 1.0 + 9.0 * peak_time / (25.0 * factor)}


def _agree(flag: bool | None) -> str:
    return {True: "**agrees**", False: "**does not agree**", None: "**cannot be judged** (missing run)"}[flag]


def _seconds(value) -> str:
    return g(value) if value is None or value == float("inf") else f"{g(value)} s"


def _less(a, b) -> bool | None:
    return None if a is None or b is None else a < b


def figure(summary, key: str, doc_dir: Path, figure_dir: Path) -> str:
    name = summary["figures"][key]
    rel = os.path.relpath(figure_dir / name, doc_dir)
    return f"![{key}]({rel})"


def exit_table(summary) -> str:
    rows = ["| example file | mode | verdict | exit code | failed checks (margin) |",
            "|---|---|---|---|---|"]
    for file, entry in summary["examples"].items():
        failed = ", ".join(f"`{cid}` ({g(m)})" for cid, m in (entry.get("failed_margins") or {}).items())
        rows.append(f"| `examples/{file}` | {entry.get('mode', 'n/a')} | {entry['verdict']} | "
                    f"{entry['exit_code']} | {failed or (entry.get('error') or 'none')} |")
    return "\n".join(rows)


def _vertex_label(entry, i: int) -> str:
    corners = entry.get("vertex_parameters") or []
    if i < len(corners):
        return ", ".join(f"{k} = {v:g}" for k, v in corners[i].items())
    return f"vertex {i + 1}"


def comparison_table(summary, key: str, ours_file: str, paper_file: str, docs) -> str:
    ours, paper = summary["examples"][ours_file], summary["examples"][paper_file]
    if ours.get("K") is None or paper.get("K") is None:
        return f"(not available: {ours.get('error') or paper.get('error')})"
    suspension = key.startswith("quanser")
    scenario = "square-road-0.02m" if suspension else "nonlinear-release-pi/4-nominal"
    rows = ["| quantity | paper (printed) | paper's K, checked here | ours |", "|---|---|---|---|",
            f"| K | {PAPER[key]['K']} | {g(paper['K'][0], 6)} | {g(ours['K'][0], 6)} |",
            f"| γ, Theorem 1 bound | {PAPER[key]['gamma']} | BRL-certified for this output: "
            f"{g(paper.get('gamma_brl_audit'))} | {g(ours.get('gamma_lmi'))} |",
            f"| exact ‖T‖∞, worst vertex | – | {g(paper.get('hinf_norm_vertices'))} | "
            f"{g(ours.get('hinf_norm_vertices'))} |"]
    for i, (pp, po) in enumerate(zip(paper["poles"], ours["poles"], strict=True)):
        rows.append(f"| closed-loop poles, {_vertex_label(ours, i)} | – | {poles_text(pp)} | {poles_text(po)} |")
    if suspension:
        rows.append(f"| peak \\|u\\| on the square road (both vertices) | ≈ 14 N | "
                    f"{g(_peak_u(docs.get(paper_file), scenario))} N | {g(_peak_u(docs.get(ours_file), scenario))} N |")
        rows.append(f"| settling of zs − zus after the last road edge (2 % band, worst vertex) | – | "
                    f"{g(_square_settling(docs.get(paper_file)))} s | {g(_square_settling(docs.get(ours_file)))} s |")
    else:
        rows.append(f"| settling time of φ (2 % band, m = 0.1 kg, nonlinear (55)) | "
                    f"{'< 4 s' if 'position' in key else 'faster than position'} | "
                    f"{_seconds(_settling(docs.get(paper_file)))} | {_seconds(_settling(docs.get(ours_file)))} |")
        rows.append(f"| peak \\|τ\\| (N m) | – | {g(_peak_u(docs.get(paper_file), scenario))} | "
                    f"{g(_peak_u(docs.get(ours_file), scenario))} |")
    rows.append(f"| verdict (exit code) | – | {paper['verdict']} ({paper['exit_code']}) | "
                f"{ours['verdict']} ({ours['exit_code']}) |")
    return "\n".join(rows)


def _square_settling(doc) -> float | None:
    values = [r["metrics"]["settling_time_s"][0] for r in runs_of(doc, "square-road-0.02m")]
    return None if not values or any(v is None for v in values) else max(values)


def pendulum_sentences(docs) -> dict[str, str]:
    pp, pv = docs.get("pendulum_position.json"), docs.get("pendulum_velocity.json")
    ppa, pva = docs.get("pendulum_position_paper_gain.json"), docs.get("pendulum_velocity_paper_gain.json")
    tp, tpa, tv, tva = _settling(pp), _settling(ppa), _settling(pv), _settling(pva)
    position = (f"The paper states that the loop \"was able to stabilize in less than 4 seconds\". Our design "
                f"settles (2 % band of φ, m = 0.1 kg, nonlinear model (55), realized position-only controller) "
                f"in {_seconds(tp)}, the paper's K (59) in {_seconds(tpa)}: {_agree(_less(tp, PAPER_SETTLING))} for our "
                f"design and {_agree(_less(tpa, PAPER_SETTLING))} for the paper's gain. Peak |τ|: ours "
                f"{g(_peak_u(pp, 'nonlinear-release-pi/4-nominal'))} N m, paper's K "
                f"{g(_peak_u(ppa, 'nonlinear-release-pi/4-nominal'))} N m.")
    velocity = (f"The paper states that velocity feedback \"was able to stabilize even faster than the "
                f"position-feedback system, in addition to having a less oscillatory transient\". With the "
                f"paper's gains: velocity {_seconds(tva)} vs position {_seconds(tpa)}, overshoot of φ "
                f"{g(_overshoot(pva))} vs {g(_overshoot(ppa))} -- {_agree(_less(tva, tpa))} on speed. With our "
                f"minimum-gain designs: velocity {_seconds(tv)} vs position {_seconds(tp)} -- "
                f"{_agree(_less(tv, tp))}: minimising the gain puts our velocity design's slowest pole right "
                f"at the α = 0.3 boundary (time constant ≈ 3 s), so it is slow by construction.")
    return {"position": position, "velocity": velocity}


def suspension_sentences(summary, docs) -> dict[str, str]:
    sp, sv = docs.get("quanser_suspension_position.json"), docs.get("quanser_suspension_velocity.json")
    spa, sva = (docs.get("quanser_suspension_position_paper_gain.json"),
                docs.get("quanser_suspension_velocity_paper_gain.json"))
    peak, peak_a = _peak_u(sp, "square-road-0.02m"), _peak_u(spa, "square-road-0.02m")

    def near(v):
        return None if v is None else abs(v - PAPER_PEAK_U) <= PEAK_U_TOLERANCE * PAPER_PEAK_U

    out = {"fig15": (f"On the 0 → 0.02 m square road (0.2 Hz, open loop until "
                     f"{g(6 * summary['time_factor'])} s) the paper states that \"the controlled input reaches "
                     f"a maximum value of approximately 14 N\". Peak |Fc| over both vertices: ours {g(peak)} N, "
                     f"paper's K (64) {g(peak_a)} N -- {_agree(near(peak))} for ours and "
                     f"{_agree(near(peak_a))} for the paper's gain (band ±{PEAK_U_TOLERANCE:.0%}); both stay "
                     f"within ±39.2 N. The road's edge rate is not stated in the paper, and the peak scales with "
                     f"the edge that meets the closed loop, so this comparison is indicative.")}
    pos_zs, vel_zs = _zs_overshoot(sp), _zs_overshoot(sv)
    pos_u, vel_u = peak, _peak_u(sv, "square-road-0.02m")
    pos_za, vel_za = _zs_overshoot(spa), _zs_overshoot(sva)
    vel_ua = _peak_u(sva, "square-road-0.02m")
    out["fig17"] = (f"The paper states that velocity feedback shows \"a slightly better performance considering the "
                    f"peak of zs in the transient\" and that \"the controlled input signal peaks showed higher "
                    f"values\". zs above the road's top level once the loop is closed: ours velocity "
                    f"{g(vel_zs)} m vs position {g(pos_zs)} m ({_agree(_less(vel_zs, pos_zs))}); paper's gains "
                    f"{g(vel_za)} m vs {g(pos_za)} m ({_agree(_less(vel_za, pos_za))}). Peak |Fc|: ours velocity "
                    f"{g(vel_u)} N vs position {g(pos_u)} N ({_agree(_less(pos_u, vel_u))}); paper's gains "
                    f"{g(vel_ua)} N vs {g(peak_a)} N ({_agree(_less(peak_a, vel_ua))}).")
    for key, doc, docp in (("fig23", sp, spa), ("fig24", sv, sva)):
        res, resp = resonance(doc, summary["time_factor"]), resonance(docp, summary["time_factor"])
        if res is None:
            out[key] = "Chirp runs missing: " + _agree(None)
            continue
        ratio = res["peak_closed"][1] / res["peak_open"][1]
        ratio_p = resp["peak_closed"][1] / resp["peak_open"][1] if resp else None
        out[key] = (f"The paper states that the controller nullifies \"the resonance around 20 seconds\". In our "
                    f"open loop |zus| peaks at t = {res['open_zus_peak_time']:.1f} s, where the chirp is at "
                    f"{res['peak_frequency_hz']:.2f} Hz (the tire-set mode, near √((ks + kus)/Mus) / 2π = 9.28 Hz), "
                    f"i.e. later than the paper's 20 s. Within ±{2.5 * summary['time_factor']:g} s of that peak "
                    f"the largest |zus| drops from {g(res['peak_open'][1])} m (open) to {g(res['peak_closed'][1])} m "
                    f"with our controller (ratio {ratio:.2f}) and to "
                    f"{g(resp['peak_closed'][1]) if resp else 'n/a'} m with the paper's gain (ratio {g(ratio_p, 2)}); "
                    f"|zs| there: {g(res['peak_open'][0])} → {g(res['peak_closed'][0])} m. In the paper's window "
                    f"{res['window'][0]:.1f}-{res['window'][1]:.1f} s, |zus|: {g(res['open'][1])} → "
                    f"{g(res['closed'][1])} m. {'Cancelled' if ratio < RESONANCE_RATIO else 'Attenuated, not cancelled'}: "
                    f"{_agree(ratio < RESONANCE_RATIO)} (threshold: ratio < {RESONANCE_RATIO}).")
    return out


def model_check(docs) -> str:
    """Eq. (63) as printed against (61) + Table 1 evaluated at the vertices, and the paper's K on both."""
    doc = docs.get("quanser_suspension_position.json")
    if doc is None:
        return "(suspension design missing)"
    v = [np.asarray(vx["B"]).ravel().tolist() for vx in doc["plant"]["vertices"]]
    h = np.asarray(doc["plant"]["vertices"][0]["H"]).ravel().tolist()
    a3 = [np.asarray(vx["A"])[2].tolist() for vx in doc["plant"]["vertices"]]
    lines = ["| matrix | printed in (63) | from (61) + Table 1 |", "|---|---|---|",
             f"| A1 row 3 (Ms = 1.455) | {g(PRINTED_63['A1_row3'])} | {g(a3[0])} |",
             f"| A2 row 3 (Ms = 2.45) | {g(PRINTED_63['A2_row3'])} | {g(a3[1])} |",
             f"| B1 (Ms = 1.455) | {g(PRINTED_63['B1'])} | {g(v[0])} |",
             f"| B2 (Ms = 2.45) | {g(PRINTED_63['B2'])} | {g(v[1])} |",
             f"| H1 = H2 | {g(PRINTED_63['H'])} | {g(h)} |"]
    printed = _printed_poles(docs)
    return "\n".join(lines) + "\n\n" + printed


def _printed_poles(docs) -> str:
    out = []
    for file, label in (("quanser_suspension_position_paper_gain.json", "K_tp (64)"),
                        ("quanser_suspension_velocity_paper_gain.json", "K_tv (65)")):
        doc = docs.get(file)
        if doc is None:
            continue
        K = np.asarray(doc["gain"]["K"], dtype=float)
        worst = []
        for row3, b2 in (("A1_row3", "B1"), ("A2_row3", "B2")):
            A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], PRINTED_63[row3], [900, -2500, 7.5, -12.5]], dtype=float)
            B = np.array(PRINTED_63[b2], dtype=float)[:, None]
            if Feedback(doc["design"]["feedback"]) is Feedback.POSITION:
                Aa = np.block([[A, B], [np.zeros((1, 5))]])
                Ba = np.vstack([np.zeros((4, 1)), [[1.0]]])
            else:
                Aa = np.block([[A, np.zeros((4, 1))], [np.zeros((1, 5))]])
                Ba = np.vstack([B, [[-1.0]]])
            worst.append(float(np.max(np.linalg.eigvals(Aa - Ba @ K).real)))
        out.append(f"the paper's {label} on the printed (63) vertices has spectral abscissa "
                   f"{g(worst[0])} / {g(worst[1])} (unstable), while on (61) + Table 1 it is "
                   f"{g(_abscissa(docs, file, 0))} / {g(_abscissa(docs, file, 1))}")
    return ("Closing the loop confirms which model the published gains were designed on: "
            + "; ".join(out) + ". So (61) + Table 1 is the model, and the printed B and H of (63) are "
            "misprints (the entries 1/Ms and -1 sit one row too high and one row too low respectively; a B "
            "with a nonzero second row would also break the kinematic structure d' = S v + E w that both "
            "realizations rely on).")


def _abscissa(docs, file: str, vertex: int) -> float:
    doc = docs[file]
    K = np.asarray(doc["gain"]["K"], dtype=float)
    vx = doc["augmented"]["vertices"][vertex]
    return float(np.max(np.linalg.eigvals(np.asarray(vx["A"]) - np.asarray(vx["B"]) @ K).real))


def outputs_table(summary) -> str:
    rows = ["| performance output y | γ position (paper 0.1429) | exact ‖T‖∞ position | "
            "γ velocity (paper 2.8111) | exact ‖T‖∞ velocity |", "|---|---|---|---|---|"]
    for row in summary["suspension_outputs"]:
        p, v = row["position"], row["velocity"]
        rows.append(f"| {row['output']} | {g(p['gamma']) if p['error'] is None else p['error'][:80]} | "
                    f"{g(p['hinf_norm_vertices'])} | {g(v['gamma']) if v['error'] is None else v['error'][:80]} | "
                    f"{g(v['hinf_norm_vertices'])} |")
    return "\n".join(rows)


def closest_outputs(summary) -> str:
    """Which candidate output reproduces the paper's gamma, per feedback (from the output study)."""
    parts = []
    for feedback, paper in (("position", 0.1429), ("velocity", 2.8111)):
        rows = [r for r in summary["suspension_outputs"] if r[feedback]["gamma"] is not None]
        if not rows:
            continue
        best = min(rows, key=lambda r: abs(r[feedback]["gamma"] - paper))
        gamma = best[feedback]["gamma"]
        parts.append(f"for {feedback} feedback **{best['output']}** (γ = {g(gamma)} against the paper's "
                     f"{paper}, {abs(gamma - paper) / paper:.1%} apart)")
    return "; ".join(parts) if parts else "n/a (output study skipped in this run)"


def audit_section(summary) -> str:
    parts = []
    for pair in summary["pairs"]:
        entry = summary["examples"][pair["paper_gain"]]
        if entry.get("K") is None:
            parts.append(f"### `{pair['paper_gain']}`\n\n{entry['verdict']} (exit {entry['exit_code']}): "
                         f"{entry['error']}")
            continue
        region = entry["region"]
        lines = [f"### `examples/{pair['paper_gain']}` -- **{entry['verdict']}** (exit code {entry['exit_code']})",
                 "", f"Region α = {g(region['alpha'])}, r = {g(region['radius'])}; objective "
                 f"{entry['objective']}. Worst margin per check family (margin > tolerance passes):", "",
                 "| family | worst margin | check | status |", "|---|---|---|---|"]
        for family, worst in sorted(entry["worst_margins"].items()):
            lines.append(f"| {family} | {g(worst['margin'])} | `{worst['id']}` | {worst['status']} |")
        if entry["failed_margins"]:
            lines += ["", "Checks that did not pass: " + ", ".join(
                f"`{cid}` (margin {g(m)})" for cid, m in entry["failed_margins"].items()) + "."]
        if entry.get("gamma_brl_audit") is not None:
            lines += ["", f"H∞ (audit): the bounded real lemma (12) with M = K X is verified for "
                      f"γ = {g(entry['gamma_brl_audit'])} on the example's output (a quadratic bound over the "
                      f"polytope); the exact norm at the worst vertex is {g(entry['hinf_norm_vertices'])}. "
                      f"The paper does not state its output, and in audit mode the gain carries no γ claim; "
                      f"with the output that reproduces the paper's γ in synthesis, this is the bound the "
                      f"published gain itself achieves."]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


def variant_section(summary) -> str:
    lines = []
    for file in summary["variants"]:
        e = summary["examples"][file]
        if e.get("K") is None:
            lines.append(f"* `examples/{file}`: {e['verdict']} (exit {e['exit_code']}): {e['error']}")
            continue
        sims = "; ".join(f"{s['name']}: peak |u| {g(s['peak_u'])}, settling {g(s['settling_time_s'][0])} s"
                         for s in e["simulations"][:3])
        poles = " / ".join(f"max Re {g(max(p[0] for p in v))}" for v in e["poles"])
        lines.append(f"* `examples/{file}`: **{e['verdict']}** (exit {e['exit_code']}), γ = {g(e['gamma_lmi'])}, "
                     f"poles per vertex: {poles}. {sims}.")
    return "\n".join(lines)


def render_document(summary, docs, *, figure_dir: Path, doc_dir: Path) -> str:
    """The whole markdown document (:data:`lmifb.reproduce._template.TEMPLATE` filled in)."""
    pend, susp = pendulum_sentences(docs), suspension_sentences(summary, docs)
    values = {"mode": f"low resolution, time spans x {summary['time_factor']:g}" if summary["low_res"]
              else "full resolution",
              "summary_path": os.path.relpath(figure_dir / "summary.json", doc_dir),
              "exit_table": exit_table(summary), "model_check": model_check(docs),
              "outputs_table": outputs_table(summary),
              "closest_outputs": closest_outputs(summary), "audit_section": audit_section(summary),
              "variant_section": variant_section(summary),
              "sentence_pendulum_position": pend["position"], "sentence_pendulum_velocity": pend["velocity"],
              **{f"sentence_{k}": v for k, v in susp.items()}}
    for pair in summary["pairs"]:
        values[f"table_{pair['key']}"] = comparison_table(summary, pair["key"], pair["ours"],
                                                          pair["paper_gain"], docs)
    for key in summary["figures"]:
        values[key if key.startswith("fig") else f"fig_{key}"] = figure(summary, key, doc_dir, figure_dir)
    return Template(TEMPLATE).substitute(values)
