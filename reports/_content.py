"""What the report says: a plain view model built from a results document.

Both renderers (:mod:`reports._html`, :mod:`reports._pdf`) draw the same view model, so the HTML and
the PDF cannot drift apart. The document format is ``docs/results-format.md``; equation numbers refer
to the paper in ``../shared/paper/``. Nothing here verifies: statuses, margins and the verdict are
copied from the certificate written by ``proofs_check``.
"""

from __future__ import annotations

import datetime
from typing import Any

from reports import _matrices, _plant_point, _runs, _summary, _units
from reports._format import evidence_summary, number, scientific

_VERDICTS = {
    "certified": ("CERTIFIED", "Every check passed: the properties listed below are proved over the "
                  "stated set, within the stated numerical tolerances."),
    "not-certified": ("NOT CERTIFIED", "At least one check failed: the design does not have every "
                      "claimed property. The failing checks are listed first."),
    "inconclusive": ("INCONCLUSIVE", "No check failed, but at least one could not be decided "
                     "within its numerical tolerance: the claims are neither proved nor refuted."),
    None: ("NOT CHECKED", "This document carries no certificate: proofs_check has not examined it."),
}
_STORED = ("STORED CERTIFICATE — NOT RE-VERIFIED",
           "This verdict was read from the file and was not re-derived when the report was rendered; "
           "run `lmifb verify results.json` (or `lmifb report` without --stored) to re-check it.")
_FEEDBACK = {
    "position": "position-only feedback (Section III, Eqs. (18)–(34))",
    "velocity": "velocity-only feedback (Section IV, Eqs. (35)–(41))",
    "state": "full state feedback u = −Kx (baseline, Eq. (5))",
}
_OBJECTIVE = {
    "hinf": "robust H∞ guaranteed cost: minimize μ = γ² (Theorem 1, LMI (12))",
    "min-gain": "smallest feedback gain meeting the constraints",
    "feasible": "feasibility: any gain meeting the constraints",
}
#: Families in reading order, with a sentence for a reader who has never seen the tool.
FAMILIES = {
    "scope": "The set the claims are proved for, derived by the checker from the plant's expressions "
             "(exact multi-affinity analysis, interval lifting, parameter-free kinematic rows, binding "
             "to the design file).",
    "controllability": "(A, B) and the augmented pair are controllable at every vertex (Theorems 3, 4).",
    "theorems": "Assumptions of the theorems hold (kinematic structure d′ = S v + E w; det A ≠ 0 "
                "for velocity feedback, Remark 3).",
    "lmi": "The LMIs of Theorems 1–2 hold at every vertex with the reported X and M.",
    "lmi-exact": "The same LMIs re-checked with rigorous (exact or interval) arithmetic.",
    "poles": "Closed-loop eigenvalues at every vertex lie inside S(α, r, θ).",
    "poles-grid": "Closed-loop eigenvalues on a grid of the simplex (sampled evidence).",
    "poles-box": "Closed-loop eigenvalues on a grid of the physical parameter box (sampled evidence).",
    "hinf": "H∞ norm of w → y at every vertex is below γ.",
    "hinf-grid": "H∞ norm of w → y on a grid of the simplex (sampled evidence).",
    "equivalence": "The realized controller reproduces the design closed loop exactly (similarity T).",
    "lyapunov": "Audit mode: a common Lyapunov matrix exists for the given gain.",
    "limits": "Input limits |u_i(t)| ≤ u_max: proved by the invariant ellipsoid of X over the stated set "
              "of initial states and disturbance energies, and checked against every simulation run "
              "(a run above u_max refutes the limit).",
}
SAMPLED_FAMILIES = ("poles-grid", "poles-box", "hinf-grid")


def build(result: dict[str, Any]) -> dict[str, Any]:
    """The full view model of one report.

    Parameters
    ----------
    result : dict
        A results document (``docs/results-format.md``), certificate included or null.

    Returns
    -------
    dict
        ``header, summary, scope, checks, plant, matrices, controller, simulations`` sections.
    """
    certificate = result.get("certificate") or {}
    return {
        "header": header(result),
        "summary": _summary.summary(result),
        "scope": scope(result),
        "checks": checks(certificate, run_names(result)),
        "plant": _matrices.plant_section(result),
        "matrices": _matrices.matrix_section(result),
        "controller": _matrices.controller_words(result),
        "simulations": simulation_rows(result),
        "simulation_headers": simulation_headers(result),
    }


def header(result: dict[str, Any]) -> dict[str, Any]:
    """Verdict, identity of the design, solver and provenance."""
    certificate = result.get("certificate") or {}
    verdict = certificate.get("verdict")
    words, sentence = _VERDICTS.get(verdict, _VERDICTS[None])
    if certificate and certificate.get("reverified") is False:
        words, sentence, verdict = _STORED[0], f"Stored verdict: {words}. {_STORED[1]}", None
    design, lmi, solver = result.get("design", {}), result.get("lmi") or {}, result.get("solver")
    versions = result.get("versions") or {}
    return {
        "verdict": words, "verdict_class": (verdict or "unchecked"), "verdict_sentence": sentence,
        "name": str(result.get("name", "(unnamed design)")),
        "feedback": _FEEDBACK.get(design.get("feedback"), str(design.get("feedback"))),
        "objective": _OBJECTIVE.get(design.get("objective"), str(design.get("objective"))),
        "mode": design.get("mode", "synthesis"),
        "region": region_words(design.get("region") or {}),
        "limits": _limits_words(result),
        "gamma": number(lmi.get("gamma")), "mu": number(lmi.get("mu")),
        "gamma_words": _summary.gamma_words(result),
        "solver": _solver_words(solver),
        "checker": str(certificate.get("checker", "—")),
        "date": str(result.get("created") or result.get("date") or "not recorded"),
        "rendered": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "versions": " · ".join(f"{k} {v}" for k, v in versions.items()) or "not recorded",
        "schema": str(result.get("schema", "—")),
    }


def region_words(region: dict[str, Any]) -> str:
    """The region S(alpha, r, theta) of Eq. (13) in words."""
    parts = []
    alpha = region.get("alpha")
    parts.append(f"decay rate Re s < −{number(alpha)}" if alpha else "stability Re s < 0")
    if region.get("radius") is not None:
        parts.append(f"disk |s| < {number(region['radius'])}")
    if region.get("theta_deg") is not None:
        parts.append(f"sector |Im s| < −Re s·tan {number(region['theta_deg'])}°")
    return "; ".join(parts)


def _limits_words(result: dict[str, Any]) -> str:
    """Input limits ``u_max`` and what the certificate says about them (family ``limits``): PROVED only
    when the invariant-ellipsoid check passed and the whole certificate is green; otherwise "NOT
    proved" with the reason, and always the simulation peak (sampled evidence)."""
    limits = (result.get("design") or {}).get("limits") or {}
    if not limits.get("u_max"):
        return "none"
    certificate = result.get("certificate") or {}
    found = {c.get("id"): c for c in certificate.get("checks", []) if c.get("family") == "limits"}
    parts = []
    for i, u in enumerate(limits["u_max"], start=1):
        proof, sim = found.get(f"limits.u{i}.proof"), found.get(f"limits.u{i}.simulations")
        unit = _input_unit(result, i - 1)
        parts.append(f"|u{i}| ≤ {number(u)}{unit}: " + _proof_words(proof, certificate.get("verdict"), unit)
                     + "; " + _peak_words(sim, unit))
    return "; ".join(parts)


def _input_unit(result: dict[str, Any], i: int) -> str:
    """`` N`` when results.json names the unit of input ``i`` (``plant.units.inputs``), else empty."""
    units = ((result.get("plant") or {}).get("units") or {}).get("inputs") or []
    return f" {units[i]}" if i < len(units) and units[i] else ""


def _proof_words(check: dict[str, Any] | None, verdict: str | None, unit: str = "") -> str:
    """The invariant-ellipsoid part of :func:`_limits_words`."""
    if check is None:
        return "not proved (no initial-state set stated: u_max is used by the simulations only)"
    evidence = check.get("evidence") or {}
    where = str(evidence.get("statement", "the stated set")).replace("<=", "≤")
    bound = evidence.get("bound")
    bound_words = f"invariant-ellipsoid bound {number(bound, 4)}{unit}" if bound is not None else ""
    if check.get("status") == "pass":
        if verdict == "certified":
            return f"PROVED for {where} ({bound_words})"
        return (f"NOT proved: the {bound_words} is below u_max for {where}, but it rests on the other "
                f"checks and the verdict is {verdict or 'missing'}")
    if check.get("status") == "fail":
        reason = evidence.get("reason") or f"the {bound_words} exceeds u_max"
        return f"NOT PROVED for {where} ({reason})"
    return f"not decided for {where} ({bound_words or evidence.get('reason', '')} within its tolerance)"


def _peak_words(check: dict[str, Any] | None, unit: str = "") -> str:
    """The simulation part of :func:`_limits_words` (sampled evidence, never a proof)."""
    if check is None:
        return "no simulation run"
    peak = number((check.get("evidence") or {}).get("peak"), 4) + unit
    if check.get("status") == "fail":
        return f"simulation peak {peak} EXCEEDS the limit (check failed)"
    if check.get("status") == "pass":
        return f"simulation peak {peak} (within; sampled evidence)"
    return f"simulation peak {peak} (at the limit within rounding)"


def _solver_words(solver: dict[str, Any] | None) -> str:
    """``name version — status — time`` of the SDP solver, or a note for audit mode."""
    if not solver:
        return "none (audit mode: the gain was given, not synthesized)"
    timing = solver.get("total_time_s", solver.get("solve_time_s"))
    return (f"{solver.get('name', '?')} {solver.get('version', '')} — status "
            f"{solver.get('status', '?')} — {number(timing, 3)} s").replace("  ", " ")


def scope(result: dict[str, Any]) -> dict[str, Any]:
    """What was proved and over which set: the certificate's scope plus the reading rule."""
    certificate = result.get("certificate") or {}
    n_vertices = len(result.get("plant", {}).get("vertices", []))
    audit = (result.get("design") or {}).get("mode") == "audit" or not result.get("lmi")
    enclosure = next((c for c in certificate.get("checks", []) if c.get("id") == "scope.enclosure"), None)
    if enclosure:
        n_vertices = (enclosure.get("evidence") or {}).get("n_vertices", n_vertices)
    if audit:
        rule = (f"Audit mode: the gain K was given and no Lyapunov matrix X was supplied. The checker "
                f"examined K directly at the {n_vertices} {'vertex' if n_vertices == 1 else 'vertices'} of the scope's polytope. Without one "
                f"common X, a property at the vertices does not by itself extend to the polytope "
                f"between them: that extension rests on the lyapunov checks (a common Lyapunov matrix "
                f"found by the checker) when they pass, and otherwise only on sampled evidence.")
    else:
        rule = (f"The LMIs were checked at the {n_vertices} {'vertex' if n_vertices == 1 else 'vertices'} of the polytope that the checker "
                f"derived for the scope (every plant of the scope lies in its convex hull). They are "
                f"affine in the plant matrices and share one common matrix X, so where they hold at "
                f"every vertex they hold on the whole hull, not only at the vertices"
                + ("." if certificate.get("verdict") == "certified" else
                   " (here they were not all proved: see the checks below)."))
    sampled = ("Grid checks (a sample of the simplex, and a grid of the physical parameter box) "
               "are sampled evidence: they test finitely many points and prove nothing between them.")
    rule = " ".join([rule, *_affinity_notes(result)])
    text = str(certificate.get("scope") or "No scope stated (no certificate).")
    notes = ["The polytope that was proved does not contain every plant of the physical parameter "
             "box (scope 'polytope' was requested): outside it the box is only sampled."] \
        if "does NOT contain" in text else []
    return {"text": text, "rule": rule, "sampled": sampled, "notes": notes}


def _affinity_notes(result: dict[str, Any]) -> list[str]:
    """The lifted coordinates the checker introduced (from its own scope check, not from the design)."""
    certificate = result.get("certificate") or {}
    enclosure = next((c for c in certificate.get("checks", []) if c.get("id") == "scope.enclosure"), None)
    coords = ((enclosure or {}).get("evidence") or {}).get("coordinates") or []
    lifted = [c for c in coords if c.get("kind") == "lifted"]
    if not lifted:
        return []
    words = ", ".join(f"{c['expression']} ∈ [{number(c['min'])}, {number(c['max'])}]" for c in lifted[:8])
    return [f"Entries that are not multi-affine in the physical parameters were lifted into polytope "
            f"coordinates with rigorous interval enclosures: {words}. The polytope over these "
            f"coordinates contains every plant of the physical box, so the proof covers the box; it "
            f"may be conservative where an enclosure is wider than the true range."]


def run_names(result: dict[str, Any]) -> dict[str, str]:
    """Stored run name -> the name the report prints (vertices numbered from 1), where they differ."""
    out = {}
    for run in _runs.runs_with_metrics(result):
        shown = _plant_point.display_name(result, run)
        if shown != str(run.get("name")):
            out[str(run.get("name"))] = shown
    return out


def checks(certificate: dict[str, Any], names: dict[str, str] | None = None) -> dict[str, Any]:
    """Checks grouped by family (reading order), the problem summary and the status counts.

    Margins are shown relative to their tolerance (``margin / tolerance``; margins of different
    families are in different units and are never compared); ``families`` holds each family's
    smallest relative margin. ``names`` renames simulation runs quoted in the evidence.
    """
    rows = [_check_row(c, names or {}) for c in certificate.get("checks", [])]
    order = list(FAMILIES) + sorted({r["family"] for r in rows} - set(FAMILIES))
    groups = []
    for family in order:
        members = [r for r in rows if r["family"] == family]
        if members:
            groups.append({"family": family, "description": FAMILIES.get(family, ""),
                           "sampled": family in SAMPLED_FAMILIES, "checks": members})
    problems = ([r for r in rows if r["status"] == "fail"]
                + [r for r in rows if r["status"] == "inconclusive"])
    counts = {s: sum(r["status"] == s for r in rows) for s in ("pass", "fail", "inconclusive")}
    families = _summary.family_margins(certificate.get("checks", []))
    order_of = {family: k for k, family in enumerate(order)}
    families.sort(key=lambda row: order_of.get(row["family"], len(order_of)))
    return {"groups": groups, "problems": problems, "counts": counts, "total": len(rows),
            "families": families}


def _check_row(check: dict[str, Any], names: dict[str, str]) -> dict[str, Any]:
    """One check as display strings (``ratio`` is the margin relative to the tolerance)."""
    status = str(check.get("status", "inconclusive"))
    evidence = evidence_summary(check.get("evidence"))
    for stored, shown in names.items():
        evidence = evidence.replace(stored, shown)
    return {"id": str(check.get("id", "?")), "family": str(check.get("family", "other")),
            "title": str(check.get("title", "")), "status": status,
            "status_word": {"pass": "PASS", "fail": "FAIL"}.get(status, "INCONCLUSIVE"),
            "ratio": _summary.ratio_words(_summary.relative_margin(check)),
            "margin": scientific(check.get("margin")),
            "tolerance": scientific(check.get("tolerance")),
            "evidence": evidence}


def simulation_rows(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Metrics of every simulation run as display strings (empty when there are none).

    ``settling`` (2 % band, per state) and ``overshoot`` (per position) are lists of
    ``{"signal", "value"}`` so that every number says which signal it is about.
    """
    plant = result.get("plant") or {}
    n, q = int(plant.get("n") or 0), int(plant.get("q") or 0)
    rows = []
    for sim in _runs.runs_with_metrics(result):
        metrics = sim.get("metrics") or {}
        within = metrics.get("peak_u_within_limit")
        settling = _per_signal(metrics.get("settling_time_s"), _units.names(result, "states", n, "x"))
        overshoot = _per_signal(metrics.get("overshoot"), _units.names(result, "states", n, "x")[:q])
        rows.append({"name": _plant_point.display_name(result, sim),
                     "peak_u": _numbers(metrics.get("peak_u")),
                     "u_max": _numbers(metrics.get("u_max")),
                     "within": ("yes" if within else "NO") if isinstance(within, bool) else "—",
                     "settling": settling, "overshoot": overshoot})
    return rows


def simulation_headers(result: dict[str, Any]) -> dict[str, str]:
    """Column headings of the simulation metrics, with the input's unit when it is stated."""
    m = int((result.get("plant") or {}).get("m") or 0)
    unit = _units.shared_unit(result, "inputs", m)
    return {"peak_u": _units.with_unit("peak |u|", unit), "u_max": _units.with_unit("u_max", unit),
            "settling": "settling time (s), per state (2 % band)",
            "overshoot": "overshoot (fraction of the initial deviation), per position"}


def _per_signal(values: Any, names: list[str]) -> list[dict[str, str]]:
    """``[{"signal", "value"}]`` for a per-signal metric list (a scalar is about the first signal)."""
    if values is None:
        return []
    values = values if isinstance(values, (list, tuple)) else [values]
    return [{"signal": names[i] if i < len(names) else f"signal {i + 1}", "value": number(v, 4)}
            for i, v in enumerate(values)]


def _numbers(values: Any) -> str:
    """A scalar or list of numbers as comma-separated text (``—`` when missing)."""
    if values is None:
        return "—"
    if isinstance(values, (list, tuple)):
        return ", ".join(number(v, 4) for v in values) or "—"
    return number(values, 4)
