"""The list of figures of one report, each with its caption, for both renderers.

Equation numbers refer to the paper in ``../shared/paper/``. The simulation figures come from
:mod:`reports.sim_figures`, written separately; it is imported lazily and may be absent.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from reports import figures


def report_figures(result: dict[str, Any]) -> tuple[list[tuple[str, Any]], list[str]]:
    """Build every figure of the report.

    Parameters
    ----------
    result : dict
        A results document.

    Returns
    -------
    figures : list of (str, matplotlib.figure.Figure)
        Caption and figure, in display order: pole map, sigma plot, simulations.
    notes : list of str
        Why an expected figure is absent (no sigma plot for ``p = 0`` or ``ny = 0``).
    """
    n_vertices = len(result["plant"].get("vertices", []))
    found: list[tuple[str, Any]] = [(
        f"Closed-loop eigenvalues at the {n_vertices} {'vertex' if n_vertices == 1 else 'vertices'} (markers) and at about 500 sampled "
        f"points of the polytope (grey), over the region S(α, r, θ) of Eq. (13) (shaded). The "
        f"sample is an illustration; the certificate's checks are the evidence.",
        figures.pole_map(result))]
    notes = []
    sigma = figures.sigma_plot(result)
    if sigma is None:
        notes.append("No σ plot: the plant has no disturbance input (p = 0) or no performance "
                     "output (ny = 0), so there is no w → y transfer.")
    else:
        found.append((figures.sigma_caption(result), sigma))
    simulated = _simulation_figures(result)
    found.extend(simulated)
    if not simulated:
        from reports import _responses

        found.extend(_responses.default_response_figures(result))
    return found, notes


def _simulation_figures(result: dict[str, Any]) -> list[tuple[str, Any]]:
    """Figures of :func:`reports.sim_figures.simulation_figures`, or none if that module is absent."""
    builder = _simulation_builder()
    return list(builder(result)) if builder is not None else []


def _simulation_builder() -> Callable[[dict[str, Any]], Any] | None:
    """The optional simulation figure builder (written separately; may not exist yet)."""
    try:
        from reports.sim_figures import simulation_figures
    except ImportError:
        return None
    return simulation_figures


def close_all(found: list[tuple[str, Any]]) -> None:
    """Close the figures once they are serialized."""
    for _, fig in found:
        figures.close(fig)


def rendered_figures(result: dict[str, Any], svg: bool = False, png: bool = True
                     ) -> tuple[list[dict[str, Any]], list[str]]:
    """Build every figure once and draw it once, as a PNG at the PDF's printed resolution.

    Both renderers use that one raster (the HTML embeds it as a ``data:`` URI), so each figure is
    drawn by Agg exactly once, whichever reports are asked for; ``svg`` and ``png`` are accepted for
    compatibility with callers that name the renderers and change nothing.

    Returns ``([{"caption", "png", "image", "aspect", "width_px"}], notes)`` (``image`` the RGB
    pixels the PDF embeds, ``png`` the same pixels for the HTML); the figures are closed.
    """
    del svg, png
    found, notes = report_figures(result)
    out = []
    try:
        for caption, fig in found:
            image = figures.figure_to_image(fig)
            out.append({"caption": caption, "png": figures.image_to_png(image), "image": image,
                        "aspect": image.height / image.width, "width_px": image.width})
    finally:
        close_all(found)
    return out, notes
