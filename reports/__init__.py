"""Render an lmifb results document and its certificate as a self-contained HTML or a PDF report.

``reports`` reads plain data only (the ``results.json`` format of ``docs/results-format.md``); it never
imports ``lmifb`` or ``proofs_check``. Equation numbers in this package refer to the paper in
``../shared/paper/``. Figures live in :mod:`reports.figures`.
"""

from typing import Any

from reports._closed_loop import structural_floor
from reports._html import render_html
from reports._pdf import render_pdf
from reports.sweep import render_sweep_html


def render_reports(result: dict[str, Any], html: bool = True, pdf: bool = True) -> dict[str, bytes]:
    """``{"report.html": ..., "report.pdf": ...}`` (those asked for), drawing every figure once."""
    from reports._gallery import rendered_figures

    rendered = rendered_figures(result, svg=html, png=pdf)
    out: dict[str, bytes] = {}
    if html:
        out["report.html"] = render_html(result, rendered).encode("utf-8")
    if pdf:
        out["report.pdf"] = render_pdf(result, rendered)
    return out


__all__ = ["render_html", "render_pdf", "render_reports", "render_sweep_html", "structural_floor"]
