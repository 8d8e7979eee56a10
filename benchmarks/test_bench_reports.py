"""Report rendering (issue 14): ``reports.render_reports`` on shipped examples, and where its time goes.

Each example is designed, simulated and certified once through the public APIs (not timed); then the
HTML + PDF rendering is timed (best of three rounds) together with its parts: building the figures,
drawing them (one Agg PNG each, shared by both renderers), the HTML template and the PDF layout.
Records go to ``results/reports.json``. Equation numbers refer to the paper cited in README.md (none
are used here). Nothing is asserted about time: this is a benchmark, not a test.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from conftest import save

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CASES = ["pendulum_position", "quanser_suspension_position", "quanser_suspension_velocity_paper_gain"]


def _document(stem: str) -> dict[str, Any]:
    """The certified results document of one example, with its simulation runs inline."""
    import lmifb
    import proofs_check
    from lmifb.simulation import simulate

    spec = lmifb.load_design(str(EXAMPLES / f"{stem}.json"))
    doc = lmifb.design(spec).to_json()
    runs = []
    for scenario in doc["design"].get("scenarios") or []:
        runs += simulate(doc, scenario)["runs"]
    doc["simulations"] = runs or None
    doc["certificate"] = proofs_check.verify(doc).to_json()
    return doc


def _parts(doc: dict[str, Any]) -> dict[str, float]:
    """Seconds spent building the figures, drawing them, and in each renderer's layout."""
    from reports import _gallery, figures, render_html, render_pdf

    t0 = time.perf_counter()
    found, notes = _gallery.report_figures(doc)
    t1 = time.perf_counter()
    rendered = []
    for caption, fig in found:
        dpi = figures.raster_dpi(fig)
        rendered.append({"caption": caption, "png": figures.figure_to_png(fig, dpi),
                         "aspect": fig.get_figheight() / fig.get_figwidth(),
                         "width_px": round(fig.get_figwidth() * dpi)})
    _gallery.close_all(found)
    t2 = time.perf_counter()
    render_html(doc, (rendered, notes))
    t3 = time.perf_counter()
    render_pdf(doc, (rendered, notes))
    t4 = time.perf_counter()
    return {"figures_build_s": t1 - t0, "figures_draw_s": t2 - t1, "html_s": t3 - t2,
            "pdf_s": t4 - t3, "figures": len(found)}


@pytest.mark.parametrize("stem", CASES)
def test_render_reports(benchmark, stem):
    import reports

    doc = _document(stem)
    reports.render_reports(doc)  # warm-up: imports, fonts, matplotlib caches
    benchmark.pedantic(reports.render_reports, args=(doc,), rounds=3, iterations=1)
    record = {"render_reports_s": benchmark.stats.stats.min, "rounds": 3, **_parts(doc)}
    save("reports", stem, record)
