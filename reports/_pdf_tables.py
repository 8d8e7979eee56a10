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


_HEADING_STYLE = ("sans", "B", None, (91, 101, 112), (245, 247, 249))
_PAD_X, _PAD_Y, _ROW_LINE = 1.2, 0.8, 3.8


def wrap_lines(pdf: Any, text: str, width: float) -> list[str]:
    """``text`` broken into lines no wider than ``width`` mm in the current font: at spaces, at its
    newlines, and inside a word only when the word alone is wider (what fpdf's ``multi_cell`` does,
    measured with ``get_string_width`` on whole words instead of character by character)."""
    measure = _measure(pdf)
    space = measure(" ")
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line, used = "", 0.0          # widths add up: no kerning, no text shaping in these reports
        for word in paragraph.split(" "):
            word_w = measure(word)
            candidate_w = used + space + word_w if line else word_w
            if candidate_w <= width or not (line or word):
                line, used = (f"{line} {word}" if line else word), candidate_w
                continue
            if line:
                lines.append(line)
            while word_w > width and len(word) > 1:      # a word wider than the column
                cut = _longest_prefix(measure, word, width)
                lines.append(word[:cut])
                word = word[cut:]
                word_w = measure(word)
            line, used = word, word_w
        lines.append(line)
    return lines


def _measure(pdf: Any) -> Any:
    """``pdf.get_string_width`` in the current font, remembered per document, font and string (fpdf
    copies its graphics state on every call, about 20 us; a report measures a few thousand words)."""
    cache = pdf.__dict__.setdefault("_lmifb_widths", {})
    key = (pdf.font_family, pdf.font_style, pdf.font_size_pt)
    known = cache.setdefault(key, {})

    def measure(text: str) -> float:
        width = known.get(text)
        if width is None:
            width = known[text] = pdf.get_string_width(text)
        return width

    return measure


def _longest_prefix(measure: Any, word: str, width: float) -> int:
    """Length of the longest prefix of ``word`` that fits ``width`` (at least one character)."""
    lo, hi = 1, len(word)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if measure(word[:mid]) <= width:
            lo = mid
        else:
            hi = mid - 1
    return lo


def paragraph_lines(pdf: Any, height: float, text: str, indent: float = 0.0) -> None:
    """A left-aligned paragraph from the cursor to the right margin, one ``cell`` per wrapped line
    (the page breaks where a line does not fit); each line after the first starts at ``indent`` mm
    from the left margin, and the cursor ends at the left margin below the last line."""
    left = pdf.get_x()
    for k, line in enumerate(wrap_lines(pdf, text, pdf.w - pdf.r_margin - left - 2 * pdf.c_margin)):
        if k:
            pdf.set_x(pdf.l_margin + indent)
        pdf.cell(0, height, line, new_x="LMARGIN", new_y="NEXT", align="L")


def _set_style(pdf: Any, style: tuple) -> None:
    family, emphasis, size, colour, _ = style
    pdf.set_font(pdf.sans if family == "sans" else pdf.mono, emphasis, size or 7.5)
    pdf.set_text_color(*colour)


def draw_table(pdf: Any, headings: list[str], rows: list[list[tuple[str, tuple]]],
               widths: tuple[float, ...], align: tuple[str, ...]) -> None:
    """A table across the page width (``widths`` relative): a shaded heading row, repeated on every
    page the table runs onto; rows of wrapped cells, vertically centred, each cell ``(text, style)``
    with ``style = (family "sans" | "mono", emphasis, size, text colour, fill colour or None)``;
    thin rules between rows (the draw colour in use). Drawn with ``cell``: a table of a hundred rows
    costs what its lines cost, not fpdf's line breaking of every character."""
    scale = pdf.epw / sum(widths)
    cols = [w * scale for w in widths]
    x0 = pdf.l_margin
    heading = [(pdf.clean(h), _HEADING_STYLE) for h in headings]
    margin, pdf.c_margin = pdf.c_margin, _PAD_X
    try:
        _draw_row(pdf, heading, cols, align, x0)
        head_h = _ROW_LINE + 2 * _PAD_Y
        # a row taller than a fresh page (after its heading) is drawn in slices of this many lines
        per_page = max(1, int((pdf.page_break_trigger - pdf.t_margin - head_h - 2 * _PAD_Y)
                              // _ROW_LINE))
        for row in rows:
            lines = _row_lines(pdf, row, cols)
            tallest = max(len(ls) for ls in lines)
            for start in range(0, tallest, per_page):
                part = [ls[start:start + per_page] for ls in lines]
                height = max(len(ls) for ls in part) * _ROW_LINE + 2 * _PAD_Y
                if pdf.get_y() + height > pdf.page_break_trigger:
                    pdf.line(x0, pdf.get_y(), x0 + pdf.epw, pdf.get_y())   # the table's last rule
                    pdf.c_margin = margin               # the footer and header of the page as usual
                    pdf.add_page()
                    pdf.c_margin = _PAD_X
                    _draw_row(pdf, heading, cols, align, x0)
                if start == 0:
                    pdf.line(x0, pdf.get_y(), x0 + pdf.epw, pdf.get_y())
                _draw_row(pdf, row, cols, align, x0, [ls or [""] for ls in part])
    finally:
        pdf.c_margin = margin
        pdf.set_text_color(29, 35, 43)
    pdf.set_xy(x0, pdf.get_y())


def _row_lines(pdf: Any, row: list[tuple[str, tuple]], cols: list[float]) -> list[list[str]]:
    out = []
    for (text, style), width in zip(row, cols, strict=True):
        _set_style(pdf, style)
        out.append(wrap_lines(pdf, text, width - 2 * _PAD_X))
    return out


def _draw_row(pdf: Any, row: list[tuple[str, tuple]], cols: list[float], align: tuple[str, ...],
              x0: float, lines: list[list[str]] | None = None) -> None:
    lines = lines if lines is not None else _row_lines(pdf, row, cols)
    height = max(len(ls) for ls in lines) * _ROW_LINE + 2 * _PAD_Y
    top, x = pdf.get_y(), x0
    for (_, style), width, cell_lines, side in zip(row, cols, lines, align, strict=True):
        if style[4] is not None:
            pdf.set_fill_color(*style[4])
            pdf.rect(x, top, width, height, style="F")
        _set_style(pdf, style)
        y = top + (height - len(cell_lines) * _ROW_LINE) / 2
        for k, line in enumerate(cell_lines):
            pdf.set_xy(x, y + k * _ROW_LINE)
            pdf.cell(width, _ROW_LINE, line, align=side[0])
        x += width
    pdf.set_xy(x0, top + height)


def check_table(pdf: Any, rows: list[dict[str, str]], evidence: bool = False) -> None:
    """Draw checks as a table: id, title (optionally with evidence), status, margin / tolerance,
    and the raw margin and tolerance."""
    mono = ("mono", "", 6.8, (29, 35, 43), None)
    plain = ("sans", "", 7.5, (29, 35, 43), None)
    body = []
    for check in rows:
        text, fill = STATUS_COLOURS.get(check["status"], STATUS_COLOURS["inconclusive"])
        title = check["title"] + (f"\n{check['evidence']}" if evidence and check["evidence"] else "")
        body.append([(pdf.clean(check["id"]), mono), (pdf.clean(title), plain),
                     (pdf.clean(check["status_word"]), ("sans", "B", 7.5, text, fill)),
                     (pdf.clean(check["ratio"]), mono), (pdf.clean(check["margin"]), mono),
                     (pdf.clean(check["tolerance"]), mono)])
    draw_table(pdf, ["id", "check", "status", "margin / tol", "margin", "tol."], body,
               (38, 70, 20, 20, 16, 16), ("LEFT", "LEFT", "CENTER", "RIGHT", "RIGHT", "RIGHT"))
    pdf.ln(1.5)


def grid_table(pdf: Any, headings: list[str], rows: list[list[str]], widths: tuple[float, ...],
               align: tuple[str, ...]) -> None:
    """A table with a heading row and wrapped cells (a cell's lines are separated by newlines)."""
    plain = ("sans", "", 7.5, (29, 35, 43), None)
    draw_table(pdf, headings, [[(pdf.clean(v), plain) for v in values] for values in rows], widths,
               align)
    pdf.ln(1.5)


def key_value_table(pdf: Any, pairs: list[tuple[str, str]], key_width: float = 34) -> None:
    """Two-column table of labels (grey) and values."""
    for key, value in pairs:
        pdf.set_font(pdf.sans, size=8.5)
        pdf.set_text_color(91, 101, 112)
        pdf.cell(key_width, 4.6, pdf.clean(key))
        pdf.set_text_color(29, 35, 43)
        paragraph_lines(pdf, 4.6, pdf.clean(value), indent=key_width)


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
