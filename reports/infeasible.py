"""The report of an infeasible design (results.json schema ``lmifb/infeasible/v1``), HTML and PDF.

Equation numbers refer to the paper in ``../shared/paper/``. Reads plain data only: the document,
its diagnosis (each LMI family and vertex alone, the bisection of alpha and r) and the verdict of
``proofs_check`` in ``certificate``. The header says whether the infeasibility is proved by a dual
certificate or only reported by the solver; the table says, in words, what is infeasible alone and
what to relax.
"""

from __future__ import annotations

from typing import Any

_FAMILY = {"hinf": "H-inf (LMI (12))", "alpha": "alpha (LMI (14))", "radius": "radius r (LMI (15))",
           "theta": "theta (LMI (16))", "input-limits": "input limits"}
_PARAM = {"alpha": "alpha", "radius": "r"}


def _proved(doc: dict[str, Any]) -> bool:
    return (doc.get("certificate") or {}).get("verdict") == "not-certified"


def headline(doc: dict[str, Any]) -> tuple[str, str]:
    """(word, sentence) of the header."""
    cert = doc.get("certificate") or {}
    again = "" if cert.get("reverified", True) else " (stored verdict, not re-verified)"
    exact = (_checks(doc).get("infeasibility.exact-corners") or {}).get("status")
    if _proved(doc):
        where = ("at the design's corner plants (exact binary64 numbers, bound to the design file)"
                 if exact == "pass" else "at the stored plant vertices (a claim about them only: that they "
                 "are the design's exact corners was not checked, see lmifb verify --design)")
        return ("INFEASIBLE — proved by dual certificate",
                f"The LMIs of Theorems 1-2 have no solution for this region {where}: a dual "
                "(Farkas) certificate was verified in exact arithmetic by proofs_check" + again
                + ". No controller can be certified by this method until a constraint is relaxed.")
    if exact not in (None, "pass") and (_checks(doc).get("infeasibility.proof") or {}).get("status") == "pass":
        return ("INCONCLUSIVE — infeasible at the rounded corner plants only",
                "The LMIs at the rounded corner plants are infeasible (dual certificate verified" + again
                + "); the design's corners are not exactly representable, so infeasibility of the design "
                "itself is not proved. The design is inconclusive: neither certified nor proved impossible.")
    return ("NOT CERTIFIED — solver reported infeasibility without proof",
            "The solver reported the LMIs infeasible, but no dual certificate bound to this design was "
            "verified" + again + ". The design is inconclusive: neither certified nor proved impossible.")


def _families_words(families: list[str], region: dict[str, Any]) -> str:
    """``alpha = 10 [LMI (14)] and r = 10.5 [LMI (15)]``."""
    words = []
    for f in families:
        value = {"alpha": region.get("alpha"), "radius": region.get("radius"),
                 "theta": region.get("theta_deg")}.get(f)
        name, lmi = {"alpha": ("alpha", "14"), "radius": ("r", "15"), "theta": ("theta", "16"),
                     "hinf": ("H-inf", "12")}.get(f, (f.replace("-", " "), ""))
        unit = "°" if f == "theta" else ""
        words.append(name + ("" if value is None else f" = {value:.6g}{unit}") + (f" [LMI ({lmi})]" if lmi else ""))
    return " and ".join(words)


def describe(probe: dict[str, Any], n_vertices: int) -> str:
    """A probe in words: ``alpha = 10 [LMI (14)] alone at vertex 2``."""
    fams, v = probe.get("families") or [], probe.get("vertices") or []
    what = _families_words(fams, probe.get("region") or {})
    everywhere = len(v) == n_vertices
    at = ("at all vertices" if n_vertices > 1 else "at the vertex") if everywhere else \
        "at vertex " + ", ".join(str(i) for i in v)
    kind = probe.get("kind")
    if kind == "full":
        return f"the design: {what} {at}"
    if kind == "without":
        return f"all but one: {what} {at}"
    if kind == "alone" and len(fams) == 1:
        return f"{what} alone {at}"
    return f"{what} {at}" + ("" if everywhere else " alone")


def _checks(doc: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {c["id"]: c for c in (doc.get("certificate") or {}).get("checks") or []}


def _finding(probe: dict[str, Any], checks: dict[str, dict[str, Any]]) -> tuple[str, str]:
    """(words, css class) of what a probe found, with what proves it."""
    found = probe.get("finding")
    if found == "feasible":
        return "feasible per solver (its point passes lmifb's self-check; evidence, not proved)", "pass"
    if found == "infeasible-certificate":
        check = checks.get(f"diagnosis.{probe.get('id')}") or {}
        status = check.get("status")
        if status == "pass":
            return "INFEASIBLE — proved by dual certificate", "fail"
        if status == "fail":
            return "infeasible per solver; its certificate was refused by proofs_check", "inconclusive"
        if "rounded corner plants" in str((check.get("evidence") or {}).get("reason", "")):
            return ("infeasible at the rounded corner plants (certificate verified there); not proved "
                    "for the design, whose corners are not exact"), "inconclusive"
        return "infeasible per solver; certificate found, not verified", "inconclusive"
    if found == "infeasible-unproved":
        return "infeasible per solver, not proved", "inconclusive"
    return f"undecided ({probe.get('status')})", "inconclusive"


def diagnosis_rows(doc: dict[str, Any]) -> list[dict[str, str]]:
    """One row per probe: what was imposed, where, and what was found (plain language)."""
    diag = doc.get("diagnosis") or {}
    checks, nv = _checks(doc), int(diag.get("n_vertices") or 0)
    rows = []
    for p in diag.get("probes") or []:
        words, css = _finding(p, checks)
        rows.append({"what": describe(p, nv), "finding": words, "class": css})
    return rows


def _value(b: dict[str, Any], end: str) -> str:
    v = b.get(f"{end}_value")
    return "—" if v is None else f"{v:.6g}"


def _end_words(b: dict[str, Any], end: str, checks: dict[str, dict[str, Any]]) -> str:
    """What backs one end of a bisection: only what proofs_check proved is called proved, and only
    when it also bound the printed value to that probe (``diagnosis.bracket:<parameter>``)."""
    probe = b.get(end)
    if probe is None:
        return "none found"
    if (checks.get(f"diagnosis.bracket:{b.get('parameter')}") or {}).get("status") != "pass":
        return "not bound: the printed value is not that of the probe behind it (no proof is shown)"
    return _finding(probe, checks)[0]


def bracket_rows(doc: dict[str, Any]) -> list[dict[str, str]]:
    """One row per bisection: the interval, what proves each end, and the advice."""
    checks, rows = _checks(doc), []
    for b in (doc.get("diagnosis") or {}).get("brackets") or []:
        name = _PARAM.get(b["parameter"], b["parameter"])
        largest = b["parameter"] == "alpha"
        rows.append({
            "bound": f"{'largest' if largest else 'smallest'} feasible {name} (given {b['given']:.6g})",
            "interval": (f"[{_value(b, 'feasible')}, {_value(b, 'infeasible')}]" if largest else
                         f"[{_value(b, 'infeasible')}, {_value(b, 'feasible')}]"),
            "feasible": _end_words(b, "feasible", checks),
            "infeasible": _end_words(b, "infeasible", checks)
            + ("" if b.get("undecided_value") is None else
               f"; undecided at {b['undecided_value']:.6g}"),
            "advice": _bracket_advice(b, checks)})
    return rows


def _bracket_advice(b: dict[str, Any], checks: dict[str, dict[str, Any]]) -> str:
    name = _PARAM.get(b["parameter"], b["parameter"])
    ok, bad = b.get("feasible_value"), b.get("infeasible_value")
    if ok is None:
        why = b.get("note") or f"no feasible {name} was found with the other constraints kept"
        return f"{why}: relaxing {name} alone does not help; relax the others"
    cid = f"diagnosis.bracket:{b.get('parameter')}"
    status = (checks.get(cid) or {}).get("status")
    if status != "pass":      # the printed values are not those of the probes behind them
        return (f"no advice on {name}: the bisection's values are not bound to its probes "
                f"({cid} {status or 'missing'})")
    end = b.get("infeasible")
    proved = end is not None and _finding(end, checks)[0].startswith("INFEASIBLE — proved")
    how = "" if proved else ", per solver, not proved"
    if b["parameter"] == "alpha":
        tail = "" if bad is None else f" (infeasible at {bad:.6g}{how})"
        if b.get("undecided_value") is not None:
            tail += f"; the solver could not decide at {b['undecided_value']:.6g}"
        return f"largest feasible alpha in [{ok:.6g}, {_value(b, 'infeasible')}]; relax alpha to ≤ {ok:.6g}{tail}"
    tail = "" if bad is None else f" (infeasible at {bad:.6g}{how})"
    if b.get("undecided_value") is not None:
        tail += f"; the solver could not decide at {b['undecided_value']:.6g}"
    return f"smallest feasible r in [{_value(b, 'infeasible')}, {ok:.6g}]; relax r to ≥ {ok:.6g}{tail}"


def advice(doc: dict[str, Any]) -> list[str]:
    """The sentences that tell the engineer what is infeasible and what to relax."""
    diag = doc.get("diagnosis") or {}
    if not diag:
        return ["no diagnosis was run"]
    probes, nv = diag.get("probes") or [], int(diag.get("n_vertices") or 0)
    bad = [p for p in probes if p.get("kind") == "alone" and str(p.get("finding", "")).startswith("infeasible")]
    out = []
    for p in bad:
        out.append(f"{describe(p, nv)} is infeasible ({_finding(p, _checks(doc))[0]})")
    full: dict[str, Any] = next((p for p in probes if p.get("kind") == "full"), {})
    if full.get("finding") == "feasible":
        out.append("the design problem solved in this diagnosis (one solve in balanced coordinates): the "
                   "failure looks numerical; try another solver (--solver) or scaling")
    alone = [p for p in probes if p.get("kind") == "alone" and len(p.get("vertices") or []) == nv]
    if alone and all(p.get("finding") == "feasible" for p in alone):
        out.append("each constraint alone is feasible at all vertices: it is their combination that is infeasible")
    per_vertex = [p for p in probes if str(p.get("id", "")).startswith("vertex:")]
    if per_vertex and full.get("finding") != "feasible" and all(p.get("finding") == "feasible" for p in per_vertex):
        out.append("each vertex alone is feasible: no common Lyapunov matrix exists over the vertices "
                   "(the uncertainty is too wide for these constraints; narrow it, or relax them)")
    out += [_bracket_advice(b, _checks(doc)) for b in diag.get("brackets") or []]
    if not diag.get("complete", True):
        out.append(f"the diagnosis stopped at its time budget ({diag.get('time_s', 0):.1f} s); some probes are missing")
    return out


def view(doc: dict[str, Any]) -> dict[str, Any]:
    """Everything the templates show."""
    word, sentence = headline(doc)
    design, inf = doc.get("design") or {}, doc.get("infeasibility") or {}
    region = design.get("region") or {}
    cert = doc.get("certificate") or {}
    return {"name": doc.get("name", "?"), "word": word, "sentence": sentence,
            "verdict_class": "not-certified" if _proved(doc) else "inconclusive",
            "facts": [("Feedback", str(design.get("feedback"))), ("Objective", str(design.get("objective"))),
                      ("Region", _families_words([f for f, k in (("alpha", "alpha"), ("radius", "radius"),
                                                               ("theta", "theta_deg")) if region.get(k) is not None],
                                                 region) or "none"),
                      ("Plant vertices", str(len((doc.get("plant") or {}).get("vertices") or []))),
                      ("Solver", f"{(doc.get('diagnosis') or {}).get('solver', '?')} "
                                 f"(status {inf.get('solver_status')})"),
                      ("Created", str(doc.get("created", "—")))],
            "message": inf.get("message", ""), "advice": advice(doc), "rows": diagnosis_rows(doc),
            "brackets": bracket_rows(doc), "scope": cert.get("scope", ""),
            "checks": [{"id": c["id"], "status": c["status"], "title": c["title"],
                        "evidence": _evidence(c.get("evidence"))} for c in cert.get("checks") or []]}


def _evidence(ev: Any) -> str:
    if not isinstance(ev, dict):
        return "" if ev is None else str(ev)[:300]
    return "; ".join(f"{k}: {v:.3g}" if isinstance(v, float) else f"{k}: {v}" for k, v in ev.items())[:300]


def render_infeasible_html(doc: dict[str, Any]) -> str:
    from reports._html import _environment

    return _environment().get_template("infeasible.html.j2").render(view=view(doc))


def render_infeasible_pdf(doc: dict[str, Any]) -> bytes:
    from reports._pdf import _VERDICT_COLOURS, _document, _heading, _paragraph

    v = view(doc)
    pdf = _document(f"{v['name']} — infeasible", f"{v['name']} · {v['word']}")
    pdf.alias_nb_pages()
    pdf.add_page()
    _paragraph(pdf, "LMIFB · ROBUST LMI CONTROLLER · INFEASIBLE DESIGN", 7.5, (91, 101, 112))
    _paragraph(pdf, v["name"], 17, style="B")
    text, fill = _VERDICT_COLOURS[v["verdict_class"]]
    pdf.set_fill_color(*fill)
    _paragraph(pdf, v["word"], 13, text, "B")
    _paragraph(pdf, v["sentence"], 9)
    for key, value in v["facts"]:
        _paragraph(pdf, f"{key}: {value}", 8.5)
    _heading(pdf, "What to relax")
    for line in v["advice"]:
        _paragraph(pdf, "• " + line, 9)
    _heading(pdf, "Bisection (other constraints kept)")
    for b in v["brackets"]:
        _paragraph(pdf, f"{b['bound']}: {b['interval']}", 9, style="B")
        _paragraph(pdf, f"feasible end: {b['feasible']}; infeasible end: {b['infeasible']}", 8.5)
    _heading(pdf, "Each family and vertex alone")
    for r in v["rows"]:
        _paragraph(pdf, f"{r['what']}: {r['finding']}", 8.5)
    _heading(pdf, "proofs_check")
    _paragraph(pdf, v["scope"], 8.5)
    for c in v["checks"]:
        _paragraph(pdf, f"{c['id']} [{c['status']}]: {c['title']}", 8)
    _heading(pdf, "Solver message")
    _paragraph(pdf, v["message"], 8)
    return bytes(pdf.output())


def render_infeasible_reports(doc: dict[str, Any], html: bool = True, pdf: bool = True) -> dict[str, bytes]:
    """``{"report.html": ..., "report.pdf": ...}`` (those asked for) of an infeasible design."""
    out: dict[str, bytes] = {}
    if html:
        out["report.html"] = render_infeasible_html(doc).encode("utf-8")
    if pdf:
        out["report.pdf"] = render_infeasible_pdf(doc)
    return out


__all__ = ["advice", "bracket_rows", "diagnosis_rows", "headline", "render_infeasible_html",
           "render_infeasible_pdf", "render_infeasible_reports", "view"]
