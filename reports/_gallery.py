"""The list of figures of one report, each with its caption, for both renderers.

Equation numbers refer to the paper in ``../shared/paper/``. The simulation figures come from
:mod:`reports.sim_figures`, written separately; it is imported lazily and may be absent.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from reports import figures

#: The figure groups of a report, in display order.
GROUPS = ("pole_map", "sigma", "simulations")
#: The groups that read neither the certificate nor anything written after them: the pole map reads
#: the design (region, vertices, gain), the simulation figures the design and ``simulations``; each
#: can be drawn as soon as that part of the document exists (:func:`draw_group`).
EARLY_GROUPS = ("pole_map", "simulations")


def _group(result: dict[str, Any], name: str) -> tuple[list[tuple[str, Any]], list[str]]:
    """Captions and figures of one group (built, not drawn), and why an expected figure is absent."""
    if name == "pole_map":
        n_vertices = len(result["plant"].get("vertices", []))
        return [(
            f"Closed-loop eigenvalues at the {n_vertices} {'vertex' if n_vertices == 1 else 'vertices'} (markers) and at about 500 sampled "
            f"points of the polytope (grey), over the region S(α, r, θ) of Eq. (13) (shaded). The "
            f"sample is an illustration; the certificate's checks are the evidence.",
            figures.pole_map(result))], []
    if name == "sigma":
        sigma = figures.sigma_plot(result)
        if sigma is None:
            return [], ["No σ plot: the plant has no disturbance input (p = 0) or no performance "
                        "output (ny = 0), so there is no w → y transfer."]
        return [(figures.sigma_caption(result), sigma)], []
    simulated = _simulation_figures(result)
    if simulated:
        return simulated, []
    from reports import _responses

    return list(_responses.default_response_figures(result)), []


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
    found: list[tuple[str, Any]] = []
    notes: list[str] = []
    for name in GROUPS:
        group, group_notes = _group(result, name)
        found += group
        notes += group_notes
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


def _draw(found: list[tuple[str, Any]]) -> list[dict[str, Any]]:
    """Draw each figure once (Agg, the PDF's printed resolution) and close them all."""
    out = []
    try:
        for caption, fig in found:
            image = figures.figure_to_image(fig)
            out.append({"caption": caption, "png": figures.image_to_png(image), "image": image,
                        "aspect": image.height / image.width, "width_px": image.width})
    finally:
        close_all(found)
    return out


def build_group(result: dict[str, Any], name: str) -> list[tuple[str, Any]]:
    """The figures of one of :data:`EARLY_GROUPS`, built but not drawn."""
    if name not in EARLY_GROUPS:
        raise ValueError(f"figure group {name!r} cannot be drawn early (early groups: {EARLY_GROUPS})")
    return _group(result, name)[0]


def draw_group(result: dict[str, Any], name: str) -> list[dict[str, Any]]:
    """The drawn figures of one of :data:`EARLY_GROUPS`, for :func:`rendered_figures` ``early``."""
    return _draw(build_group(result, name))


def rendered_figures(result: dict[str, Any], svg: bool = False, png: bool = True,
                     early: dict[str, list[dict[str, Any]]] | None = None
                     ) -> tuple[list[dict[str, Any]], list[str]]:
    """Build every figure once and draw it once, as a PNG at the PDF's printed resolution.

    Both renderers use that one raster (the HTML embeds it as a ``data:`` URI), so each figure is
    drawn by Agg exactly once, whichever reports are asked for; ``svg`` and ``png`` are accepted for
    compatibility with callers that name the renderers and change nothing. ``early``: groups already
    drawn by :func:`draw_group` (on this document, or on an earlier state of it that already held
    what the group reads), used as they are.

    Returns ``([{"caption", "png", "image", "aspect", "width_px"}], notes)`` (``image`` the RGB
    pixels the PDF embeds, ``png`` the same pixels for the HTML); the figures are closed.
    """
    del svg, png
    if not early:
        found, notes = report_figures(result)
        return _draw(found), notes
    out: list[dict[str, Any]] = []
    notes = []
    for name in GROUPS:
        if name in early and name in EARLY_GROUPS:
            out += early[name]
            continue
        group, group_notes = _group(result, name)
        out += _draw(group)
        notes += group_notes
    return out, notes
