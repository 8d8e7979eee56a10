"""Render an lmifb results document and its certificate as a self-contained HTML or a PDF report.

``reports`` reads plain data only (the ``results.json`` format of ``docs/results-format.md``); it never
imports ``lmifb`` or ``proofs_check``. Equation numbers in this package refer to the paper in
``../shared/paper/``. Figures live in :mod:`reports.figures`.
"""

from reports._html import render_html
from reports._pdf import render_pdf

__all__ = ["render_html", "render_pdf"]
