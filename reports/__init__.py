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


def render_reports(result: dict[str, Any], html: bool = True, pdf: bool = True,
                   early: dict[str, list[dict[str, Any]]] | None = None) -> dict[str, bytes]:
    """``{"report.html": ..., "report.pdf": ...}`` (those asked for), drawing every figure once
    (``early``: figure groups drawn before, :func:`reports._gallery.draw_group`)."""
    from reports._gallery import rendered_figures

    rendered = rendered_figures(result, svg=html, png=pdf, early=early)
    out: dict[str, bytes] = {}
    if html:
        out["report.html"] = render_html(result, rendered).encode("utf-8")
    if pdf:
        out["report.pdf"] = render_pdf(result, rendered)
    return out


def draw_figure_group(result: dict[str, Any], name: str) -> list[dict[str, Any]]:
    """One figure group drawn ahead of :func:`render_reports` (its ``early``): ``"pole_map"`` once the
    design exists, ``"simulations"`` once ``result["simulations"]`` does; ValueError for any other."""
    from reports._gallery import draw_group

    return draw_group(result, name)


def build_figure_group(result: dict[str, Any], name: str) -> list[tuple[str, Any]]:
    """The figures of :func:`draw_figure_group` built but not drawn, ``[(caption, figure)]``; draw
    them with :func:`draw_figures` (all at once, or in parts, e.g. by two processes)."""
    from reports._gallery import build_group

    return build_group(result, name)


def draw_figures(found: list[tuple[str, Any]]) -> list[dict[str, Any]]:
    """Draw built figures as :func:`draw_figure_group` does, in order, and close them."""
    from reports._gallery import _draw

    return _draw(found)


def import_renderers() -> None:
    """Import now what :func:`render_reports` would import on first use (matplotlib's Agg backend,
    fpdf2, the figure modules): for a process that renders later and has time now."""
    import fpdf  # noqa: F401
    from matplotlib.backends import backend_agg  # noqa: F401

    from reports import _gallery, _pdf, figures, sim_figures  # noqa: F401

    # One small figure drawn and thrown away: the fonts, the text layout and the tick machinery are
    # set up now rather than by the first figure of the report (style and pixels unaffected).
    fig, ax = figures.new_figure(2.0, 1.5, (0.5, 0.1, 0.4, 0.1))
    ax.plot([0.0, 1.0], [0.0, 1.0], label="α ≤ 1")
    ax.set(xlabel="t [s]", ylabel="x", yscale="log")
    ax.legend()
    figures.figure_to_png(fig, dpi=40)
    figures.close(fig)


__all__ = ["build_figure_group", "draw_figure_group", "draw_figures", "import_renderers", "render_html", "render_pdf", "render_reports",
           "render_sweep_html", "structural_floor"]
