"""The plain-language summary at the top of the report, and margins relative to their tolerance.

Equation numbers refer to the paper cited in the README. The summary restates numbers: the gain's
size, the worst closed-loop pole of each vertex against the region S(α, r, θ) of Eq. (13) (recomputed
from the stored matrices; the ``poles.v*`` checks are the proof), the H∞ bound γ that was designed or
certified with its structural floor, and the peak input of each simulation against ``u_max``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from reports import _closed_loop, _plant_point, _runs, _units, figures
from reports._format import number, to_float


def relative_margin(check: dict[str, Any]) -> float | None:
    """``margin / tolerance`` of a check: ``±inf`` when the tolerance is 0, None without a margin."""
    margin, tolerance = to_float(check.get("margin")), to_float(check.get("tolerance"))
    if margin is None:
        return None
    if not tolerance:
        return math.copysign(math.inf, margin) if margin else 0.0
    return margin / abs(tolerance)


def ratio_words(ratio: float | None) -> str:
    """``12.4× tol``, ``∞× tol`` or ``—``."""
    if ratio is None:
        return "—"
    return f"{number(ratio, 3)}× tol"


def family_margins(checks: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per family, in first-seen order: the smallest margin relative to its tolerance, and where."""
    worst: dict[str, tuple[float, dict[str, Any]]] = {}
    counts: dict[str, int] = {}
    for check in checks:
        family = str(check.get("family", "other"))
        counts[family] = counts.get(family, 0) + 1
        ratio = relative_margin(check)
        if ratio is not None and (family not in worst or ratio < worst[family][0]):
            worst[family] = (ratio, check)
    rows = []
    for family, count in counts.items():
        ratio, check = worst.get(family, (None, {}))
        rows.append({"family": family, "count": count, "ratio": ratio_words(ratio),
                     "id": str(check.get("id", "—")), "margin": number(check.get("margin"), 3),
                     "tolerance": number(check.get("tolerance"), 3)})
    return rows


def _gain_words(result: dict[str, Any]) -> str:
    gain = result.get("gain") or {}
    K = np.asarray(gain.get("K") or [[]], dtype=float)
    if K.size == 0:
        return "no gain stored"
    parts = [f"‖K‖₂ = {number(np.linalg.norm(K, 2), 4)}, largest |entry| {number(np.abs(K).max(), 4)}"]
    for key in ("K1", "K2", "K3"):
        block = gain.get(key)
        if block:
            values = np.asarray(block, dtype=float)
            if values.size:
                parts.append(f"{key}: largest |entry| {number(np.abs(values).max(), 4)}")
    return "; ".join(parts)


def _conditioning_words(result: dict[str, Any]) -> str:
    """The design's conditioning as lmifb recorded it (informational; results.json ``conditioning``)."""
    c = result.get("conditioning") or {}
    if not c:
        return ""
    bound = c.get("gain_bound")
    return (f"; conditioning: largest closed-loop |λ| {number(c.get('max_abs_pole'), 4)}, eigenvector "
            f"condition {number(c.get('eigenvector_condition'), 3)}, cond(X) {number(c.get('cond_X'), 3)}, "
            + (f"gain bound |λ| < {number(bound, 4)} imposed" if bound is not None else "no gain bound"))


def pole_rows(result: dict[str, Any]) -> list[dict[str, str]]:
    """Per vertex: the slowest pole, the largest modulus and the widest angle, against the region."""
    region = (result.get("design") or {}).get("region") or {}
    alpha = float(region.get("alpha") or 0.0)
    checks = {c.get("id"): c for c in ((result.get("certificate") or {}).get("checks") or [])}
    rows = []
    for i, eigs in enumerate(_closed_loop.vertex_eigenvalues(_closed_loop.closed_loops(result))):
        if not eigs.size:
            continue
        slowest = eigs[int(np.argmax(eigs.real))]
        parts = [f"slowest Re s = {number(slowest.real, 4)} (region: < −{number(alpha)})"]
        inside = slowest.real < -alpha
        if region.get("radius") is not None:
            radius = float(region["radius"])
            parts.append(f"largest |s| = {number(np.abs(eigs).max(), 4)} (< {number(radius)})")
            inside &= bool(np.abs(eigs).max() < radius)
        if region.get("theta_deg") is not None:
            angle = float(np.degrees(np.max(np.arctan2(np.abs(eigs.imag), -eigs.real))))
            parts.append(f"widest angle {number(angle, 3)}° from the negative real axis "
                         f"(< {number(region['theta_deg'])}°)")
            inside &= angle < float(region["theta_deg"])
        status = (checks.get(f"poles.v{i + 1}") or {}).get("status")
        proof = {"pass": "proved (poles.v{})", "fail": "FAILED (poles.v{})"}.get(
            str(status), "not checked").format(i + 1)
        rows.append({"vertex": f"vertex {i + 1}", "text": "; ".join(parts),
                     "inside": "inside" if inside else "OUTSIDE", "proof": proof})
    return rows


def gamma_words(result: dict[str, Any], explain: bool = False) -> str:
    """γ that was designed (Theorem 1) or certified for a given gain, with the structural floor."""
    lmi = result.get("lmi") or {}
    floor = _closed_loop.structural_floor(result)
    why = (": with velocity feedback the integrator z′ = −u forces u = 0 at DC, so no gain gives "
           "γ below the open-loop DC gain max σ̄(G − C A⁻¹ H) over the vertices" if explain
           else " (velocity feedback: open-loop DC gain)")
    floor_words = f"; structural floor γ ≥ {number(floor, 4)}{why}" if floor is not None else ""
    if lmi.get("gamma") is not None or lmi.get("mu") is not None:
        # a bound only when the checker proved the design (as the console's "guaranteed" / "claimed
        # (NOT proved)"): a refuted or undecided gamma is the designer's claim, and says so
        verdict = (result.get("certificate") or {}).get("verdict")
        kind = ("designed bound, Theorem 1" if verdict == "certified" else
                f"claimed, NOT proved: the verdict is {verdict or 'missing'}")
        return (f"γ = {number(lmi.get('gamma'))}   (μ = γ² = {number(lmi.get('mu'))}; "
                f"{kind}){floor_words}")
    audit = figures.audit_gamma(result)
    if audit is not None:
        return (f"γ = {number(audit)} certified for the given gain (check lyapunov.hinf: bounded "
                f"real lemma, LMI (12) with a common X){floor_words}")
    return "not applicable (no H∞ constraint in this design)" + floor_words


def input_words(result: dict[str, Any]) -> list[str]:
    """Peak ``|u|`` of every simulation run against ``u_max`` (with units)."""
    m = int(result["plant"]["m"])
    units = _units.units(result, "inputs", m)
    out = []
    for run in _runs.runs_with_metrics(result):
        metrics = run.get("metrics") or {}
        peaks, limits = metrics.get("peak_u") or [], metrics.get("u_max") or []
        parts = []
        for j, peak in enumerate(peaks):
            unit = f" {units[j]}" if j < len(units) and units[j] else ""
            text = f"{number(peak, 4)}{unit}"
            if j < len(limits) and limits[j]:
                text += f" of u_max {number(limits[j])}{unit} ({100 * float(peak) / float(limits[j]):.0f} %)"
            parts.append(text)
        out.append(f"{_plant_point.display_name(result, run)}: peak |u| " + ", ".join(parts))
    return out


def summary(result: dict[str, Any]) -> dict[str, Any]:
    """``{"gain", "poles", "gamma", "inputs"}`` display strings for the top of the report."""
    return {"gain": _gain_words(result) + _conditioning_words(result), "poles": pole_rows(result),
            "gamma": gamma_words(result, explain=True),
            "inputs": input_words(result)}
