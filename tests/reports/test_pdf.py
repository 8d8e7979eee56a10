"""PDF report: extractable text with the verdict, the design name and the check ids."""

from __future__ import annotations

import copy
import io

import pypdf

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
