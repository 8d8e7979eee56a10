"""Tables of the PDF report: checks, key/value rows and matrices laid out in a flowing grid.

Equation numbers refer to the paper in ``../shared/paper/``. fpdf2 is imported by the caller;
these helpers only draw on the :class:`fpdf.FPDF` document they are given.
"""

from __future__ import annotations

from typing import Any

#: Status colours (text, background) shared with the HTML stylesheet.
STATUS_COLOURS = {"pass": ((27, 122, 61), (232, 244, 236)), "fail": ((179, 38, 30), (251, 234, 234)),
                  "inconclusive": ((154, 91, 0), (253, 243, 225))}
_MONO_PT, _LINE = 7.0, 3.5
_GAP = 6.0


def check_table(pdf: Any, rows: list[dict[str, str]], evidence: bool = False) -> None:
    """Draw checks as a table: id, title (optionally with evidence), status, margin / tolerance,
    and the raw margin and tolerance."""
    from fpdf.fonts import FontFace

    pdf.set_fill_color(255, 255, 255)  # cells without a style must not inherit a colour
    pdf.set_font(pdf.sans, size=7.5)
    heading = FontFace(emphasis="BOLD", color=(91, 101, 112), fill_color=(245, 247, 249))
    with pdf.table(col_widths=(38, 70, 20, 20, 16, 16),
                   text_align=("LEFT", "LEFT", "CENTER", "RIGHT", "RIGHT", "RIGHT"),
                   borders_layout="HORIZONTAL_LINES", line_height=3.8, headings_style=heading,
                   padding=(0.8, 1.2)) as table:
        header = table.row()
        for title in ("id", "check", "status", "margin / tol", "margin", "tol."):
            header.cell(title)
        for check in rows:
            text, fill = STATUS_COLOURS.get(check["status"], STATUS_COLOURS["inconclusive"])
            row = table.row()
            row.cell(check["id"], style=FontFace(family=pdf.mono, size_pt=6.8))
            title = check["title"] + (f"\n{check['evidence']}" if evidence and check["evidence"] else "")
            row.cell(pdf.clean(title))
            row.cell(check["status_word"], style=FontFace(emphasis="BOLD", color=text, fill_color=fill))
            row.cell(pdf.clean(check["ratio"]), style=FontFace(family=pdf.mono, size_pt=6.8))
            row.cell(pdf.clean(check["margin"]), style=FontFace(family=pdf.mono, size_pt=6.8))
            row.cell(pdf.clean(check["tolerance"]), style=FontFace(family=pdf.mono, size_pt=6.8))
    pdf.ln(1.5)


def grid_table(pdf: Any, headings: list[str], rows: list[list[str]], widths: tuple[float, ...],
               align: tuple[str, ...]) -> None:
    """A table with a heading row and wrapped cells (a cell's lines are separated by newlines)."""
    from fpdf.fonts import FontFace

    pdf.set_fill_color(255, 255, 255)
    pdf.set_font(pdf.sans, size=7.5)
    heading = FontFace(emphasis="BOLD", color=(91, 101, 112), fill_color=(245, 247, 249))
    with pdf.table(col_widths=widths, text_align=align, borders_layout="HORIZONTAL_LINES",
                   line_height=3.8, headings_style=heading, padding=(0.8, 1.2)) as table:
        header = table.row()
        for title in headings:
            header.cell(pdf.clean(title))
        for values in rows:
            row = table.row()
            for value in values:
                row.cell(pdf.clean(value))
    pdf.ln(1.5)


def key_value_table(pdf: Any, pairs: list[tuple[str, str]], key_width: float = 34) -> None:
    """Two-column table of labels (grey) and values."""
    for key, value in pairs:
        pdf.set_font(pdf.sans, size=8.5)
        pdf.set_text_color(91, 101, 112)
        pdf.cell(key_width, 4.6, pdf.clean(key))
        pdf.set_text_color(29, 35, 43)
        pdf.multi_cell(pdf.epw - key_width, 4.6, pdf.clean(value), new_x="LMARGIN", new_y="NEXT",
                       align="L")


def _column_widths(pdf: Any, table: dict[str, Any]) -> tuple[float, list[float]]:
    """Width of the row-label column and of each data column of a matrix (mm)."""
    pdf.set_font(pdf.mono, size=_MONO_PT)
    label_w = max((pdf.get_string_width(pdf.clean(n)) for n in table["row_names"] or []), default=0)
    widths = []
    for j in range(len(table["cells"][0]) if table["cells"] else 0):
        column = [row[j] for row in table["cells"]]
        if table["col_names"]:
            column.append(table["col_names"][j])
        widths.append(max(pdf.get_string_width(pdf.clean(c)) for c in column) + 2.4)
    return (label_w + 2.4 if label_w else 0.0), widths


def _split_columns(pdf: Any, table: dict[str, Any]) -> list[dict[str, Any]]:
    """Split a matrix too wide for the page into column chunks, each labelled with its columns."""
    label_w, widths = _column_widths(pdf, table)
    chunks, start, used = [], 0, label_w
    for j, w in enumerate(widths):
        if used + w > pdf.epw and j > start:
            chunks.append((start, j))
            start, used = j, label_w
        used += w
    chunks.append((start, len(widths)))
    if len(chunks) == 1:
        return [table]
    parts = []
    for a, b in chunks:
        part = dict(table, cells=[row[a:b] for row in table["cells"]],
                    col_names=table["col_names"][a:b] if table["col_names"] else None)
        part["label"] = f"{table['label']} (columns {a + 1}–{b})"
        parts.append(part)
    return parts


def _block_size(pdf: Any, table: dict[str, Any]) -> tuple[float, float]:
    """Width and height (mm) of one matrix block, caption included."""
    label_w, widths = _column_widths(pdf, table)
    pdf.set_font(pdf.sans, "B", 8)
    caption_w = pdf.get_string_width(pdf.clean(_caption(table)))
    rows = len(table["cells"]) + (1 if table["col_names"] else 0) + 1
    body_w = label_w + sum(widths) if not table["empty"] else 25.0
    return max(body_w, min(caption_w, pdf.epw)) + 1, rows * _LINE + 2.5


def _caption(table: dict[str, Any]) -> str:
    """``label (shape)`` of a matrix block."""
    return f"{table['label']} ({table['shape']})"


def _draw_block(pdf: Any, table: dict[str, Any], x: float, y: float) -> None:
    """Draw one matrix block with its top-left corner at ``(x, y)``."""
    pdf.set_xy(x, y)
    pdf.set_font(pdf.sans, "B", 8)
    pdf.set_text_color(29, 35, 43)
    pdf.cell(0, _LINE, pdf.clean(_caption(table)))
    if table["empty"]:
        pdf.set_xy(x, y + _LINE)
        pdf.set_font(pdf.sans, size=7)
        pdf.cell(0, _LINE, "empty matrix")
        return
    label_w, widths = _column_widths(pdf, table)
    lines = ([[""] + list(table["col_names"])] if table["col_names"] else [])
    lines += [[(table["row_names"] or [""] * len(table["cells"]))[i]] + row
              for i, row in enumerate(table["cells"])]
    for r, line in enumerate(lines):
        pdf.set_xy(x, y + (r + 1) * _LINE)
        header = bool(table["col_names"]) and r == 0
        pdf.set_text_color(*((91, 101, 112) if header else (29, 35, 43)))
        pdf.set_font(pdf.mono, size=_MONO_PT - (0.6 if header else 0))
        for c, text in enumerate(line):
            width = label_w if c == 0 else widths[c - 1]
            if c == 0:
                pdf.set_text_color(91, 101, 112)
            pdf.cell(width, _LINE, pdf.clean(text), align="L" if c == 0 else "R")
            pdf.set_text_color(*((91, 101, 112) if header else (29, 35, 43)))
    top, bottom = y + _LINE + (_LINE if table["col_names"] else 0), y + len(lines) * _LINE + _LINE
    left, right = x + label_w, x + label_w + sum(widths)
    for edge, tick in ((left, 1.0), (right, -1.0)):
        pdf.line(edge, top, edge, bottom)
        pdf.line(edge, top, edge + tick, top)
        pdf.line(edge, bottom, edge + tick, bottom)


def _layout(pdf: Any, blocks: list[dict[str, Any]]) -> list[list[tuple[dict[str, Any], float, float]]]:
    """Group matrix blocks into lines that fit the page width: ``[(block, width, height), ...]``."""
    lines: list[list[tuple[dict[str, Any], float, float]]] = [[]]
    used = 0.0
    for block in blocks:
        w, h = _block_size(pdf, block)
        if lines[-1] and used + w > pdf.epw:
            lines.append([])
            used = 0.0
        lines[-1].append((block, w, h))
        used += w + _GAP
    return [line for line in lines if line]


def matrix_flow(pdf: Any, tables: list[dict[str, Any]]) -> None:
    """Lay matrices out left to right, wrapping lines and pages, wide ones split by columns.

    Parameters
    ----------
    pdf : FPDF
        The document (its cursor is the top-left corner of the flow).
    tables : list of dict
        Matrix tables from :func:`reports._format.matrix_table`.
    """
    lines = _layout(pdf, [part for t in tables for part in _split_columns(pdf, t)])
    y = pdf.get_y()
    pdf.set_draw_color(29, 35, 43)
    for line in lines:
        height = max(h for _, _, h in line)
        if y + height > pdf.page_break_trigger:
            pdf.add_page()
            y = pdf.get_y()
        x = pdf.l_margin
        for block, w, _ in line:
            _draw_block(pdf, block, x, y)
            x += w + _GAP
        y += height + 1.5
    pdf.set_draw_color(217, 222, 228)
    pdf.set_xy(pdf.l_margin, y)


def flow_height(pdf: Any, tables: list[dict[str, Any]]) -> float:
    """Total height (mm) that :func:`matrix_flow` needs for ``tables`` (without page breaks)."""
    lines = _layout(pdf, [part for t in tables for part in _split_columns(pdf, t)])
    return sum(max(h for _, _, h in line) + 1.5 for line in lines)
