"""PDF rendering of a results document with fpdf2 (pure Python), figures as PNG images.

Text is drawn with the DejaVu fonts shipped in matplotlib's data directory (they cover γ, μ, ∞, ≤, →
and subscripts), so it stays extractable; without them the core fonts are used and non-latin-1
symbols are spelled out in ASCII. Equation numbers refer to the paper in ``../shared/paper/``.
"""

from __future__ import annotations

import io
import os
from typing import Any

from reports import _content, _gallery, _pdf_tables
from reports._format import ascii_text

_VERDICT_COLOURS = {"certified": ((27, 122, 61), (232, 244, 236)),
                    "not-certified": ((179, 38, 30), (251, 234, 234)),
                    "inconclusive": ((154, 91, 0), (253, 243, 225)),
                    "unchecked": ((91, 101, 112), (238, 240, 242))}
_ACCENT, _INK, _MUTED = (35, 65, 94), (29, 35, 43), (91, 101, 112)


def _font_paths() -> dict[str, str] | None:
    """DejaVu font files from matplotlib's data directory, or None when any is missing."""
    import matplotlib

    root = os.path.join(matplotlib.get_data_path(), "fonts", "ttf")
    files = {"": "DejaVuSans.ttf", "B": "DejaVuSans-Bold.ttf", "mono": "DejaVuSansMono.ttf"}
    paths = {k: os.path.join(root, f) for k, f in files.items()}
    return paths if all(os.path.exists(p) for p in paths.values()) else None


def _document(title: str, footer: str):
    """An A4 fpdf2 document with Unicode fonts (or the core-font fallback) and a page footer."""
    from fpdf import FPDF

    class _Report(FPDF):
        #: Whether the Unicode (DejaVu) fonts are loaded, and the families in use.
        unicode: bool = False
        sans: str = "Helvetica"
        mono: str = "Courier"

        def footer(self) -> None:
            """Design name and verdict on the left, page number on the right of every page."""
            self.set_y(-11)
            self.set_font(self.sans, size=7)
            self.set_text_color(*_MUTED)
            self.cell(0, 4, self.clean(footer), align="L")
            self.cell(0, 4, f"page {self.page_no()}/{{nb}}", align="R")

        def clean(self, text: str) -> str:
            """``text`` as this document's fonts can draw it."""
            return text if self.unicode else ascii_text(text)

    pdf = _Report(format="A4", unit="mm")
    pdf.set_margins(15, 14, 15)
    pdf.set_auto_page_break(True, margin=16)
    pdf.set_title(title)
    pdf.set_creator("lmifb reports")
    paths = _font_paths()
    pdf.unicode = paths is not None
    if paths:
        for style in ("", "B"):
            pdf.add_font("DejaVu", style, paths[style])
        pdf.add_font("DejaVuMono", "", paths["mono"])
    pdf.sans, pdf.mono = ("DejaVu", "DejaVuMono") if paths else ("Helvetica", "Courier")
    return pdf


def _heading(pdf: Any, text: str) -> None:
    """Section heading with a rule; starts a new page if fewer than 30 mm remain."""
    if pdf.get_y() > pdf.page_break_trigger - 30:
        pdf.add_page()
    pdf.ln(3)
    pdf.set_font(pdf.sans, "B", 12)
    pdf.set_text_color(*_ACCENT)
    pdf.cell(0, 7, pdf.clean(text), new_x="LMARGIN", new_y="NEXT")
    pdf.set_draw_color(217, 222, 228)
    pdf.line(pdf.l_margin, pdf.get_y(), pdf.l_margin + pdf.epw, pdf.get_y())
    pdf.ln(2)
    pdf.set_text_color(*_INK)


def _paragraph(pdf: Any, text: str, size: float = 9, colour=_INK, style: str = "") -> None:
    """A wrapped paragraph."""
    pdf.set_font(pdf.sans, style, size)
    pdf.set_text_color(*colour)
    _pdf_tables.paragraph_lines(pdf, size * 0.5, pdf.clean(text))
    pdf.ln(1.2)
    pdf.set_text_color(*_INK)


def _keep_together(pdf: Any, height: float) -> None:
    """Start a new page when ``height`` mm do not fit on this one but would fit on a fresh page."""
    fresh = pdf.page_break_trigger - pdf.t_margin
    if pdf.get_y() + height > pdf.page_break_trigger and height < fresh:
        pdf.add_page()


def _title_block(pdf: Any, h: dict[str, Any]) -> None:
    """Kicker, design name, coloured verdict box and the key facts."""
    _paragraph(pdf, "LMIFB · ROBUST LMI CONTROLLER · DESIGN CERTIFICATE", 7.5, _MUTED)
    _paragraph(pdf, h["name"], 17, _INK, "B")
    text, fill = _VERDICT_COLOURS.get(h["verdict_class"], _VERDICT_COLOURS["unchecked"])
    pdf.set_fill_color(*fill)
    pdf.set_draw_color(*text)
    pdf.set_line_width(0.5)
    top = pdf.get_y()
    pdf.set_font(pdf.sans, "B", 15)
    pdf.set_text_color(*text)
    pdf.cell(0, 9, "  " + h["verdict"], border="LTR", fill=True, new_x="LMARGIN", new_y="NEXT")
    pdf.set_font(pdf.sans, size=8.5)
    pdf.set_text_color(*_INK)
    pdf.multi_cell(0, 4.4, pdf.clean(h["verdict_sentence"]), border="LBR", fill=True,
                   new_x="LMARGIN", new_y="NEXT", padding=(0, 2.5, 2, 2.5), align="L")
    pdf.set_line_width(0.2)
    pdf.set_y(max(pdf.get_y(), top + 18) + 3)
    _pdf_tables.key_value_table(pdf, [
        ("Feedback", h["feedback"]), ("Objective", h["objective"]), ("Mode", h["mode"]),
        ("H∞ bound γ", h["gamma_words"]), ("Pole region", h["region"]),
        ("Input limits", h["limits"]),
        ("Solver", h["solver"]), ("Checker", h["checker"]),
        ("Design date", h["date"]), ("Report rendered", h["rendered"]),
        ("Versions", f"{h['versions']} · schema {h['schema']}")])


def _summary_section(pdf: Any, summary: dict[str, Any]) -> None:
    """The plain-language summary: gain, γ, worst pole per vertex, peak input per simulation."""
    _heading(pdf, "In short")
    pairs = [("Gain", summary["gain"]), ("H∞ bound", summary["gamma"])]
    pairs += [(p["vertex"], f"{p['text']} — {p['inside']}, {p['proof']}") for p in summary["poles"]]
    if summary["inputs"]:
        pairs += [("Peak input" if k == 0 else "", line) for k, line in enumerate(summary["inputs"])]
    else:
        pairs.append(("Peak input", "the design file has no simulation; see the default responses "
                                    "in section 5"))
    _pdf_tables.key_value_table(pdf, pairs, 26)


def _scope_section(pdf: Any, scope: dict[str, Any]) -> None:
    """Section 1: what was proved and over what set."""
    _heading(pdf, "1. What was proved, and over what set")
    _paragraph(pdf, scope["text"], 9, _INK, "B")
    for text in (scope["rule"], scope["sampled"], *scope["notes"]):
        _paragraph(pdf, text)


def _checks_section(pdf: Any, checks: dict[str, Any]) -> None:
    """Section 2: problem summary first, then every check grouped by family."""
    _heading(pdf, "2. Checks")
    counts = checks["counts"]
    _paragraph(pdf, f"{checks['total']} checks: {counts['pass']} passed, {counts['fail']} failed, "
                    f"{counts['inconclusive']} inconclusive. A check passes when its margin exceeds "
                    f"its tolerance, fails below minus the tolerance, and is inconclusive between.",
               8.5, _MUTED)
    if checks["families"]:
        _paragraph(pdf, "Smallest margin of each family, relative to its tolerance (margins of "
                        "different families are in different units and are not compared; ∞× tol: "
                        "the tolerance is zero)", 8.5, _MUTED)
        _pdf_tables.grid_table(
            pdf, ["family", "checks", "margin / tol", "margin", "tolerance", "at check"],
            [[f["family"], str(f["count"]), f["ratio"], f["margin"], f["tolerance"], f["id"]]
             for f in checks["families"]],
            (30, 14, 24, 22, 22, 68), ("LEFT", "RIGHT", "RIGHT", "RIGHT", "RIGHT", "LEFT"))
    if checks["problems"]:
        _paragraph(pdf, f"{len(checks['problems'])} check(s) did not pass:", 9.5,
                   _pdf_tables.STATUS_COLOURS["fail"][0], "B")
        _pdf_tables.check_table(pdf, checks["problems"], evidence=True)
    elif checks["total"]:
        _paragraph(pdf, f"All {checks['total']} checks passed.", 9.5,
                   _pdf_tables.STATUS_COLOURS["pass"][0], "B")
    for group in checks["groups"]:
        _keep_together(pdf, 18.0 + 4.6 * min(len(group["checks"]), 6))
        pdf.ln(1.5)
        tag = "   [sampled evidence]" if group["sampled"] else ""
        _paragraph(pdf, group["family"] + tag, 9.5, _INK, "B")
        if group["description"]:
            _paragraph(pdf, group["description"], 8, _MUTED)
        _pdf_tables.check_table(pdf, group["checks"])


def _plant_section(pdf: Any, plant: dict[str, Any]) -> None:
    """Section 3: dimensions, names, parameters, S and E, vertex matrices."""
    _heading(pdf, "3. The plant")
    d = plant["dims"]
    _paragraph(pdf, f"n = {d['n']} states (q = {d['q']} positions d, then {d['q']} velocity-like "
                    f"states v), m = {d['m']} inputs, p = {d['p']} disturbances, ny = {d['ny']} "
                    f"outputs; {plant['n_vertices']} polytope {'vertex' if plant['n_vertices'] == 1 else 'vertices'} "
                    "(Eqs. (1)–(4)).")
    _pdf_tables.key_value_table(pdf, [(k, v) for k, v in plant["names"].items()], 26)
    if plant["parameters"]:
        _paragraph(pdf, "Physical parameters", 9.5, _INK, "B")
        _pdf_tables.key_value_table(pdf, [(r["name"], f"{r['span']}   ({r['kind']}; matrices "
                                           f"affine in it: {r['affine']})") for r in plant["parameters"]], 26)
    canonical = "canonical: S = I, E = 0" if plant["canonical"] else "not canonical"
    _paragraph(pdf, f"Kinematic structure d′ = S v + E w ({canonical})", 9.5, _INK, "B")
    _pdf_tables.matrix_flow(pdf, [plant["S"], plant["E"]])
    for vertex in plant["vertices"]:
        _keep_together(pdf, 6.0 + _pdf_tables.flow_height(pdf, vertex["tables"]))
        corner = f" — {vertex['corner']}" if vertex["corner"] else ""
        _paragraph(pdf, vertex["title"] + corner, 9, _INK, "B")
        _pdf_tables.matrix_flow(pdf, vertex["tables"])
    if plant["hidden_vertices"]:
        _paragraph(pdf, f"… and {plant['hidden_vertices']} more vertices (see the results document).")


def _figures_section(pdf: Any, pngs: list[tuple[str, Any, float]], notes: list[str],
                     simulations: list[dict[str, Any]], headers: dict[str, str]) -> None:
    """Section 5: figures (PNG), absent-figure notes and the simulation metrics."""
    _heading(pdf, "5. Figures")
    for note in notes:
        _paragraph(pdf, note, 8.5, _MUTED)
    for k, (caption, png, aspect) in enumerate(pngs, start=1):
        width = min(pdf.epw, 165.0)
        if pdf.get_y() + width * aspect + 14 > pdf.page_break_trigger:
            pdf.add_page()
        source = io.BytesIO(png) if isinstance(png, bytes) else png  # PNG bytes or a PIL image
        pdf.image(source, x=pdf.l_margin + (pdf.epw - width) / 2, w=width)
        _paragraph(pdf, f"Figure {k}. {caption}", 8, _MUTED)
    if simulations:
        _keep_together(pdf, 30.0)
        _paragraph(pdf, "Simulation metrics", 9.5, _INK, "B")

        def pairs(values: list[dict[str, str]]) -> str:
            return "\n".join(f"{v['signal']}: {v['value']}" for v in values) or "—"

        _pdf_tables.grid_table(
            pdf, ["simulation", headers["peak_u"], headers["u_max"], "within limit",
                  headers["settling"], headers["overshoot"]],
            [[s["name"], s["peak_u"], s["u_max"], s["within"], pairs(s["settling"]),
              pairs(s["overshoot"])] for s in simulations],
            (46, 20, 18, 16, 42, 38), ("LEFT", "RIGHT", "RIGHT", "CENTER", "LEFT", "LEFT"))


def _controller_section(pdf: Any, c: dict[str, Any]) -> None:
    """Section 6: the realized controller in words."""
    _heading(pdf, "6. The realized controller in words")
    measured = "; ".join(f"{m['name']} ({m['kind']})" for m in c["measured"]) or "the full state x"
    _paragraph(pdf, f"It measures: {measured}.")
    _paragraph(pdf, f"It integrates: {c['integrators']}")
    _paragraph(pdf, "Its equations:")
    pdf.set_fill_color(245, 247, 249)
    pdf.set_font(pdf.mono, size=9)
    for line in c["equations"]:
        pdf.cell(0, 5.2, "   " + pdf.clean(line), fill=True, new_x="LMARGIN", new_y="NEXT")
    pdf.ln(2)
    _paragraph(pdf, f"Initialization: {c['init_rule']}")
    _paragraph(pdf, f"Default: {c['init_default']}", 8.5, _MUTED)


def render_pdf(result: dict[str, Any], rendered: tuple[list[dict[str, Any]], list[str]] | None = None
               ) -> bytes:
    """Render a results document as a PDF report.

    Parameters
    ----------
    result : dict
        A results document (``docs/results-format.md``) with its ``certificate`` (or null).
    rendered : tuple, optional
        Figures already serialized by :func:`reports._gallery.rendered_figures`.

    Returns
    -------
    bytes
        The PDF file: the same sections as :func:`reports.render_html`, figures as PNG.
    """
    view = _content.build(result)
    found, notes = rendered or _gallery.rendered_figures(result)
    pngs = [(f["caption"], f["image"] if f.get("image") is not None else f["png"], f["aspect"]) for f in found]
    h = view["header"]
    pdf = _document(f"{h['verdict']} — {h['name']}", f"lmifb design report · {h['name']} · {h['verdict']}")
    pdf.add_page()
    _title_block(pdf, h)
    _summary_section(pdf, view["summary"])
    _scope_section(pdf, view["scope"])
    _checks_section(pdf, view["checks"])
    _plant_section(pdf, view["plant"])
    _keep_together(pdf, 14.0 + _pdf_tables.flow_height(pdf, view["matrices"]))
    _heading(pdf, "4. Gains and controller matrices")
    _pdf_tables.matrix_flow(pdf, view["matrices"])
    _figures_section(pdf, pngs, notes, view["simulations"], view["simulation_headers"])
    _controller_section(pdf, view["controller"])
    return bytes(pdf.output())
