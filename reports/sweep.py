"""``sweep.html``: the trade-off plots of an ``lmifb sweep`` (document schema ``lmifb/sweep/v1``).

Reads the plain sweep document only. Plots: the certified γ against the swept region parameter for
each feedback kind (the price of measuring only positions or only velocities), the gain size ‖K‖₂
and the peak input against the same axis, and a table of every point with its outcome; with
``--bisect-uncertainty``, the largest certified uncertainty scale per combination. Only certified
points carry a γ: a refused point is drawn as a cross on the axis, never as a value.
"""

from __future__ import annotations

import html
from typing import Any

from reports import figures

_KINDS = ("position", "velocity", "state")


def _x_axis(doc: dict[str, Any]) -> str | None:
    for key in ("alpha", "radius", "theta_deg", "scale_uncertainty"):
        if len(doc["axes"].get(key) or []) > 1:
            return key
    return None


def _series(doc: dict[str, Any], x: str, field: str) -> dict[str, tuple[list, list, list]]:
    """Per feedback kind: x of certified points, their values, x of refused points."""
    out: dict[str, tuple[list, list, list]] = {}
    for row in doc["points"]:
        kind = row["point"].get("feedback", "design")
        xs, ys, refused = out.setdefault(kind, ([], [], []))
        value = row.get(field)
        if row["outcome"] == "certified" and isinstance(value, (int, float)):
            xs.append(row["point"][x])
            ys.append(value)
        else:
            refused.append(row["point"][x])
    return out


def _plot(doc: dict[str, Any], x: str, field: str, ylabel: str, log: bool) -> str | None:
    series = _series(doc, x, field)
    if not any(ys for _, ys, _ in series.values()):
        return None
    plt = figures._pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.4), layout="constrained")
    for k, (kind, (xs, ys, refused)) in enumerate(sorted(series.items())):
        line = ax.plot(xs, ys, marker=figures._MARKERS[k % len(figures._MARKERS)], label=kind)[0]
        if refused:
            ax.plot(refused, [min(ys) if ys else 1.0] * len(refused), "x", color=line.get_color(),
                    label=f"{kind}: refused / not certified")
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(x.replace("_deg", " (deg)").replace("_", " "))
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    svg = figures.figure_to_svg(fig)
    figures.close(fig)
    return svg


def _table(doc: dict[str, Any]) -> str:
    names = [a for a in ("alpha", "radius", "theta_deg", "feedback", "scale_uncertainty") if a in doc["axes"]]
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    rows = []
    for r in doc["points"]:
        cells = "".join(f"<td>{html.escape(str(r['point'].get(n)))}</td>" for n in names)
        gamma = r.get("gamma")
        rows.append(f"<tr class='{html.escape(r['outcome'])}'>{cells}<td>{html.escape(r['outcome'])}</td>"
                    f"<td>{'' if gamma is None else f'{gamma:.6g}'}</td>"
                    f"<td>{'' if r.get('K_norm') is None else format(r['K_norm'], '.4g')}</td>"
                    f"<td>{html.escape(', '.join(r.get('failed') or []) or r.get('reason', ''))}</td></tr>")
    return (f"<table><tr>{head}<th>outcome</th><th>γ (certified)</th><th>‖K‖₂</th>"
            f"<th>failed checks / reason</th></tr>{''.join(rows)}</table>")


def _bisections(doc: dict[str, Any]) -> str:
    if not doc.get("bisections"):
        return ""
    rows = []
    for b in doc["bisections"]:
        point = ", ".join(f"{k} = {v}" for k, v in b["point"].items()) or "the design as given"
        best = b["largest_certified_scale"]
        intervals = "; ".join(f"{k} ∈ [{lo:.6g}, {hi:.6g}]" for k, (lo, hi) in (b.get("intervals") or {}).items())
        rows.append(f"<tr><td>{html.escape(point)}</td><td>{'none' if best is None else f'{best:.4g}'}</td>"
                    f"<td>{'' if b.get('refused_scale') is None else format(b['refused_scale'], '.4g')}</td>"
                    f"<td>{html.escape(intervals)}</td></tr>")
    return ("<h2>Largest certified uncertainty</h2><p>Bisection on the scale s of every parameter interval "
            "about its centre. Certification need not be monotone in s: the value is the largest tested "
            "certified scale, next to the smallest tested refused one.</p><table><tr><th>point</th>"
            "<th>largest certified s</th><th>refused s</th><th>certified intervals</th></tr>"
            + "".join(rows) + "</table>")


_CSS = ("body{font-family:DejaVu Sans,Arial,sans-serif;max-width:980px;margin:24px auto;color:#222}"
        "table{border-collapse:collapse;font-size:12px;margin:8px 0}td,th{border:1px solid #ccc;"
        "padding:3px 6px}tr.certified td{background:#eef7ee}tr.not-certified td{background:#fbeaea}"
        "tr.inconclusive td,tr.lost td{background:#fff6e0}figure{margin:12px 0}")


def render_sweep_html(doc: dict[str, Any]) -> bytes:
    """The self-contained ``sweep.html`` of a sweep document."""
    x = _x_axis(doc)
    plots = []
    if x is not None:
        for field, label, log in (("gamma", "certified γ (Theorem 1)", True), ("K_norm", "‖K‖₂", True),
                                  ("peak_abs_u", "peak |u| in the simulations", False)):
            svg = _plot(doc, x, field, label, log)
            if svg:
                plots.append(f"<figure>{svg}<figcaption>{html.escape(label)} against {html.escape(x)}; "
                             f"only certified points are drawn as values.</figcaption></figure>")
    counts = ", ".join(f"{k}: {v}" for k, v in sorted(doc.get("counts", {}).items()))
    body = (f"<h1>Sweep — {html.escape(str(doc.get('name', '')))}</h1><p>{len(doc['points'])} points ({counts}). "
            f"Every point is a design certified (or refused) by proofs_check over its own scope.</p>"
            + "".join(plots) + "<h2>Points</h2>" + _table(doc) + _bisections(doc))
    page = (f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>lmifb sweep — "
            f"{html.escape(str(doc.get('name', '')))}</title><style>{_CSS}</style></head><body>{body}</body></html>")
    return page.encode("utf-8")


__all__ = ["render_sweep_html"]
