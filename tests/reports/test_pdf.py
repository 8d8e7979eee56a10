"""PDF report: extractable text with the verdict, the design name and the check ids."""

from __future__ import annotations

import copy
import io

import pypdf
from hypothesis import given, settings
from hypothesis import strategies as st

import reports


def _text(pdf: bytes) -> str:
    reader = pypdf.PdfReader(io.BytesIO(pdf))
    return "\n".join(page.extract_text() for page in reader.pages)


def test_pdf_text_has_verdict_name_and_checks(pendulum_result):
    pdf = reports.render_pdf(pendulum_result)
    assert pdf.startswith(b"%PDF")
    text = _text(pdf)
    assert "NOT CERTIFIED" in text
    assert "inverted-pendulum-position" in text
    assert "poles-box.mass" in text and "FAIL" in text


def test_pdf_keeps_greek_and_odd_names(mimo_result):
    result = copy.deepcopy(mimo_result)
    result["name"] = "<script>alert(1)</script>"
    text = _text(reports.render_pdf(result))
    assert "<script>alert(1)</script>" in text
    assert "CERTIFIED" in text and "γ = 0.1428" in text


def test_pdf_has_one_image_per_figure(mimo_result, pendulum_result):
    def images(result):
        reader = pypdf.PdfReader(io.BytesIO(reports.render_pdf(result)))
        return sum(len(page.images) for page in reader.pages)

    assert images(mimo_result) == 4      # pole map, sigma plot, default initial-condition and step responses
    assert images(pendulum_result) == 2  # p = 0: no sigma plot, no step response


def _pdf_with_fonts(fresh: bool = False):
    from reports._pdf import _document

    if fresh or not _PDF:
        pdf = _document("t", "f")
        pdf.add_page()
        if fresh:
            return pdf
        _PDF.append(pdf)
    return _PDF[0]


_PDF: list = []        # one document (its fonts parsed once) for the property test


WORDS = st.text(alphabet=st.sampled_from(list("abcXYZ0123.,:-_()γα≤∞ ")), min_size=0, max_size=40)


@settings(max_examples=150, deadline=None)
@given(text=st.lists(WORDS, min_size=1, max_size=4).map("\n".join),
       width=st.floats(3.0, 120.0), size=st.sampled_from([6.8, 7.5, 9.0]), mono=st.booleans())
def test_wrapped_lines_fit_and_keep_every_word(text, width, size, mono):
    """Every line is within the width (a single character wider than the column stands alone), the
    words come back in order, and the text's own newlines are line breaks."""
    from reports._pdf_tables import wrap_lines

    pdf = _pdf_with_fonts()
    pdf.set_font(pdf.mono if mono else pdf.sans, size=size)
    lines = wrap_lines(pdf, pdf.clean(text), width)
    for line in lines:
        assert pdf.get_string_width(line) <= width + 1e-9 or len(line) == 1
    clean = pdf.clean(text)
    assert "".join("".join(line.split()) for line in lines) == "".join(clean.split())
    assert len(lines) >= clean.count("\n") + 1
    if "\n" not in clean and clean.strip() == clean and pdf.get_string_width(clean) <= width:
        assert lines == [clean]                  # what fits stays on one line


def test_a_long_table_repeats_its_heading_on_the_next_page():
    """The table drawn with cells breaks pages like fpdf's: the heading again at the top of the
    next page, the rows in order, nothing past the bottom margin."""
    from reports._pdf_tables import grid_table

    pdf = _pdf_with_fonts(fresh=True)
    grid_table(pdf, ["name", "value"], [[f"row {i}", "x " * (i % 40)] for i in range(120)],
               (30, 150), ("LEFT", "LEFT"))
    assert pdf.page_no() > 1
    text = pypdf.PdfReader(io.BytesIO(bytes(pdf.output()))).pages[1].extract_text()
    assert text.lstrip().startswith("name")
    rows = [int(t.split()[1]) for t in text.splitlines() if t.startswith("row ")]
    assert rows == sorted(rows) and rows[0] > 0


def test_a_row_taller_than_a_page_is_drawn_in_slices():
    """A check whose evidence runs longer than a page: its lines continue on the next pages (under a
    repeated heading), every line once and in order, none below the bottom margin."""
    from reports._pdf_tables import grid_table

    pdf = _pdf_with_fonts(fresh=True)
    long_cell = "\n".join(f"line {i}" for i in range(160))
    grid_table(pdf, ["name", "evidence"], [["first", "short"], ["tall", long_cell], ["last", "x"]],
               (30, 150), ("LEFT", "LEFT"))
    assert pdf.get_y() <= pdf.page_break_trigger
    pages = pypdf.PdfReader(io.BytesIO(bytes(pdf.output()))).pages
    assert len(pages) >= 3
    found = [int(t.split()[1]) for p in pages for t in p.extract_text().splitlines()
             if t.startswith("line ")]
    assert found == list(range(160))
    assert all(p.extract_text().lstrip().startswith("name") for p in pages[1:])
