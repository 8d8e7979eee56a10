"""Figures of the report: pole map over the region S(alpha, r, theta) and the sigma plot.

Equation numbers refer to the paper in ``../shared/paper/``. The region of Eq. (13) is the
intersection of the half-plane ``Re s < -alpha``, the disk ``|s| < r`` and the sector
``|Im s| < -Re s tan(theta)``; every one of them is optional in the design, and all three are convex,
so their intersection is drawn exactly as one clipped polygon.

matplotlib is imported lazily, with the Agg backend, so that importing :mod:`reports` stays cheap.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from reports import _closed_loop

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
_REGION_COLOUR = "#2e7d32"


#: Pixel width of a raster figure: the PDF prints figures 165 mm wide, ~130 px per inch there.
RASTER_WIDTH_PX = 840


def _style() -> None:
    """The report's matplotlib style (fonts, spines), set once on the global rcParams."""
    import matplotlib

    matplotlib.rcParams.update({"font.family": "DejaVu Sans", "font.size": 9, "svg.fonttype": "none",
                                "axes.spines.top": False, "axes.spines.right": False,
                                "svg.hashsalt": "lmifb-report"})


def _pyplot():
    """Import pyplot with the non-interactive Agg backend and the report's style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _style()
    return plt


def new_figure(width: float, height: float, margins: tuple[float, float, float, float]
               ) -> tuple[Figure, Any]:
    """An Agg figure (no pyplot, no layout engine) with one axes placed at fixed margins.

    ``margins`` are ``(left, right, bottom, top)`` in inches; fixed margins avoid the cost of a
    layout solver, and the legends are placed outside the axes so they never cover the data.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    _style()
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    left, right, bottom, top = margins
    ax = fig.add_axes((left / width, bottom / height, 1.0 - (left + right) / width,
                       1.0 - (bottom + top) / height))
    return fig, ax


def stacked_figure(rows: int, row_height: float = 1.6, width: float = 7.0,
                   margins: tuple[float, float, float, float] = (0.8, 2.15, 0.5, 0.35)
                   ) -> tuple[Figure, list[Any]]:
    """An Agg figure with ``rows`` stacked axes sharing the time axis, at fixed margins (inches)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    _style()
    left, right, bottom, top = margins
    gap = 0.22
    height = bottom + top + rows * row_height + (rows - 1) * gap
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    axes: list[Any] = []
    for k in range(rows):
        y = bottom + (rows - 1 - k) * (row_height + gap)
        axes.append(fig.add_axes((left / width, y / height, 1.0 - (left + right) / width,
                                  row_height / height), sharex=axes[0] if axes else None))
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    return fig, axes


def outside_legend(ax, **kwargs: Any) -> None:
    """A legend to the right of the axes (never over the data); nothing when there is no label."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                  frameon=False, fontsize=7.5, **kwargs)


def _clip(polygon: list[tuple[float, float]], a: float, b: float, c: float):
    """Sutherland-Hodgman clip of a convex polygon to the half-plane ``a x + b y <= c``."""
    out: list[tuple[float, float]] = []
    for k, current in enumerate(polygon):
        previous = polygon[k - 1]
        inside_now = a * current[0] + b * current[1] <= c
        inside_before = a * previous[0] + b * previous[1] <= c
        if inside_now != inside_before:
            dp = a * previous[0] + b * previous[1] - c
            dc = a * current[0] + b * current[1] - c
            t = dp / (dp - dc)
            out.append((previous[0] + t * (current[0] - previous[0]),
                        previous[1] + t * (current[1] - previous[1])))
        if inside_now:
            out.append(current)
    return out


def region_polygon(region: dict[str, Any], box: tuple[float, float, float, float]):
    """Vertices of S(alpha, r, theta) intersected with the plot box ``(x0, x1, y0, y1)``.

    ``alpha`` null is drawn as plain stability ``Re s < 0`` (always required, see the format).
    """
    x0, x1, y0, y1 = box
    polygon = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    alpha = region.get("alpha") or 0.0
    polygon = _clip(polygon, 1.0, 0.0, -float(alpha))
    if region.get("radius") is not None:
        # inscribed 256-gon: the shading never claims points outside the disk
        inner = float(region["radius"]) * math.cos(math.pi / 256)
        for phi in np.linspace(0.0, 2.0 * math.pi, 256, endpoint=False):
            polygon = _clip(polygon, math.cos(phi), math.sin(phi), inner)
    if region.get("theta_deg") is not None:
        theta = math.radians(float(region["theta_deg"]))
        # |y| < -x tan(theta)  <=>  +-y cos(theta) + x sin(theta) < 0
        polygon = _clip(polygon, math.sin(theta), math.cos(theta), 0.0)
        polygon = _clip(polygon, math.sin(theta), -math.cos(theta), 0.0)
    return polygon


def _plot_box(eigs: np.ndarray, region: dict[str, Any]) -> tuple[float, float, float, float]:
    """Axis limits that show every eigenvalue and the finite edges of the region."""
    reach = max(np.abs(eigs).max() if eigs.size else 1.0, float(region.get("radius") or 0.0))
    reach = max(reach, 2.0 * float(region.get("alpha") or 0.0), 1e-6)
    x_min = min(eigs.real.min() if eigs.size else -reach, -reach) * 1.12
    x_max = max(eigs.real.max() * 1.12 if eigs.size else 0.0, 0.12 * reach)
    y_max = max(np.abs(eigs.imag).max() if eigs.size else 0.0, reach) * 1.12
    widen = 2.0 * y_max - (x_max - x_min)
    if 0.0 < widen < 3.0 * (x_max - x_min):  # make the box square so disks can be drawn round
        x_min, x_max = x_min - widen / 2.0, x_max + widen / 2.0
    return x_min, x_max, -y_max, y_max


def _region_label(region: dict[str, Any]) -> str:
    """Legend text of the shaded region."""
    parts = [f"Re s < −{region['alpha']:g}" if region.get("alpha") else "Re s < 0"]
    if region.get("radius") is not None:
        parts.append(f"|s| < {region['radius']:g}")
    if region.get("theta_deg") is not None:
        parts.append(f"|Im s| < −Re s·tan {region['theta_deg']:g}°")
    return "region S(α, r, θ):\n" + "\n".join(parts)


def _draw_eigenvalues(ax, cloud: np.ndarray, vertex_eigs: list[np.ndarray]) -> None:
    """Grey dots for the polytope sample (when there is more than one vertex), a marker per vertex."""
    if len(vertex_eigs) > 1 and vertex_eigs[0].size:
        ax.plot(cloud.real, cloud.imag, ".", ms=2.2, color="#7a7a7a", alpha=0.5,
                label=f"polytope sample\n({cloud.size // vertex_eigs[0].size} points of the simplex)")
    if len(vertex_eigs) > len(_MARKERS):  # too many for a readable legend: one style for all
        every = np.concatenate(vertex_eigs)
        ax.plot(every.real, every.imag, "o", ms=5, mfc="none", mew=1.1, color="#23415e",
                label=f"vertices ({len(vertex_eigs)})")
        return
    for i, eigs in enumerate(vertex_eigs):
        ax.plot(eigs.real, eigs.imag, _MARKERS[i], ms=6, mfc="none", mew=1.3,
                label=f"vertex {i + 1}")


def pole_map(result: dict[str, Any]) -> Figure:
    """Closed-loop eigenvalues at the vertices and over the polytope, on the region S(alpha, r, theta).

    Parameters
    ----------
    result : dict
        A results document; ``design.region``, ``augmented`` and ``gain.K`` are used.

    Returns
    -------
    matplotlib.figure.Figure
        Region shaded in green, ~500-point polytope eigenvalue cloud in grey, one marker per vertex,
        the legend to the right of the axes.
    """
    loops = _closed_loop.closed_loops(result)
    vertex_eigs = _closed_loop.vertex_eigenvalues(loops)
    cloud = _closed_loop.polytope_eigenvalues(loops)
    region = result["design"].get("region") or {}
    box = _plot_box(np.concatenate([cloud, *vertex_eigs]), region)
    fig, ax = new_figure(7.0, 4.6, (0.75, 1.95, 0.55, 0.35))
    polygon = region_polygon(region, box)
    if polygon:
        xs, ys = zip(*polygon, strict=True)
        ax.fill(xs, ys, color=_REGION_COLOUR, alpha=0.13, lw=1.2, ec=_REGION_COLOUR,
                label=_region_label(region))
    _draw_eigenvalues(ax, cloud, vertex_eigs)
    ax.axhline(0.0, color="#999", lw=0.6)
    ax.axvline(0.0, color="#999", lw=0.6)
    ax.set(xlim=box[:2], ylim=box[2:], xlabel="Re s  (1/s)", ylabel="Im s  (rad/s)",
           title="Closed-loop eigenvalues and the region S(α, r, θ)")
    if abs((box[3] - box[2]) / (box[1] - box[0]) - 1.0) < 1e-9:
        ax.set_aspect("equal", adjustable="box")  # disks look like disks
    outside_legend(ax)
    return fig


def _peak_evidence(result: dict[str, Any], count: int) -> list[dict[str, Any] | None]:
    """Per vertex, the exact H-infinity norm and its frequency from the certificate's ``hinf.v*``."""
    checks = {c.get("id"): c for c in ((result.get("certificate") or {}).get("checks") or [])}
    found: list[dict[str, Any] | None] = []
    for i in range(count):
        evidence = (checks.get(f"hinf.v{i + 1}") or {}).get("evidence") or {}
        try:
            found.append({"norm": float(evidence["norm"]), "frequency": float(evidence["frequency"])})
        except (KeyError, TypeError, ValueError):
            found.append(None)
    return found


def sigma_plot(result: dict[str, Any]) -> Figure | None:
    """Largest singular value of the design closed loop ``w -> y`` per vertex versus frequency.

    The frequency axis is linear from DC (ω = 0, marked) to its lowest decade and logarithmic above
    (symlog), and it contains the exact peak frequency of every vertex taken from the certificate's
    ``hinf.v*`` checks, so each legend's peak is the exact norm.

    Parameters
    ----------
    result : dict
        A results document; the horizontal lines are :func:`gamma_lines` (the γ that was designed or
        certified, and the velocity-feedback floor).

    Returns
    -------
    matplotlib.figure.Figure or None
        ``None`` when the plant has no disturbance (``p = 0``) or no performance output (``ny = 0``).
    """
    plant = result["plant"]
    if int(plant["p"]) == 0 or int(plant["ny"]) == 0:
        return None
    loops = _closed_loop.closed_loops(result)
    evidence = _peak_evidence(result, len(loops))
    extra = [e["frequency"] for e in evidence if e is not None]
    omega = _closed_loop.frequency_grid(loops, extra=extra)
    fig, ax = new_figure(7.0, 3.9, (0.75, 2.25, 0.55, 0.35))
    peaks = []
    for i, loop in enumerate(loops):
        sigma = _closed_loop.sigma_max(loop, omega)
        k = int(np.argmax(np.where(np.isfinite(sigma), sigma, -np.inf)))
        peaks.append(float(sigma[k]))
        stable = bool(np.all(np.linalg.eigvals(loop["A"]).real < 0)) if loop["A"].size else True
        label = f"vertex {i + 1}: peak {peaks[-1]:.4g}\nat ω = {omega[k]:.4g} rad/s"
        if evidence[i] is not None:
            label += " (exact)"
        if not stable:
            label += "\n(unstable: not an H∞ norm)"
        line = ax.plot(omega, sigma, lw=1.3, label=label)[0]
        ax.plot([0.0], [sigma[0]], "o", ms=4.5, color=line.get_color(), clip_on=False, zorder=5)
    for value, words, style in gamma_lines(result):
        ax.axhline(value, lw=1.1, label=f"{words}:\n{value:.4g}", **style)
    finite = [p for p in peaks if np.isfinite(p)] + [v for v, _, _ in gamma_lines(result)]
    top = max(finite + [0.0])
    ax.set_yscale("log")
    if top > 0:
        ax.set_ylim(bottom=top * 1e-3, top=top * 2.5)
    ax.set_xscale("symlog", linthresh=float(omega[1]), linscale=0.35)
    ax.minorticks_off()  # the major decades are enough, and every tick costs a draw
    ax.set_xlim(0.0, float(omega[-1]))
    ax.set(xlabel="frequency ω (rad/s); 0 = DC (dots)", ylabel=_sigma_label(result),
           title="Disturbance to performance output, design closed loop")
    ax.grid(True, which="major", color="#e5e5e5", lw=0.5)
    outside_legend(ax)
    return fig


def sigma_caption(result: dict[str, Any]) -> str:
    """The caption of :func:`sigma_plot`, naming exactly the lines that are drawn."""
    words = ("Largest singular value of the design closed loop w → y at each vertex versus "
             "frequency (symlog axis: linear from ω = 0, the dots at DC, logarithmic above); the "
             "legend's peak is taken on a grid that contains each vertex's exact peak frequency "
             "from the certificate (hinf.v* checks) when there is one.")
    lines = [f"{words_.replace(chr(10), ' ')} = {value:.4g}" for value, words_, _ in gamma_lines(result)]
    if not lines:
        return words + " No γ line: this design has no H∞ constraint."
    return words + " Horizontal lines: " + "; ".join(lines) + "."


def gamma_lines(result: dict[str, Any]) -> list[tuple[float, str, dict[str, Any]]]:
    """``(value, words, style)`` of the horizontal lines of the σ plot."""
    out = []
    gamma = _gamma(result)
    if gamma is not None:
        out.append((gamma, "γ, design bound (Theorem 1)", {"color": "#b3261e", "ls": "--"}))
    else:
        audit = audit_gamma(result)
        if audit is not None:
            out.append((audit, "γ certified for the given K\n(lyapunov.hinf)",
                        {"color": "#b3261e", "ls": "--"}))
    floor = _closed_loop.structural_floor(result)
    if floor is not None:
        out.append((floor, "structural floor (velocity\nfeedback) σ̄(G − C A⁻¹ H)",
                    {"color": "#555555", "ls": ":"}))
    return out


def audit_gamma(result: dict[str, Any]) -> float | None:
    """The γ that the certificate's ``lyapunov.hinf`` check proved for a given gain, if it passed."""
    for check in (result.get("certificate") or {}).get("checks") or []:
        if check.get("id") == "lyapunov.hinf" and check.get("status") == "pass":
            value = (check.get("evidence") or {}).get("gamma_certified")
            return float(value) if isinstance(value, (int, float)) else None
    return None


def _sigma_label(result: dict[str, Any]) -> str:
    """``σ_max of w → y`` with its unit when every output and every disturbance share one."""
    units = (result["plant"].get("units") or {})
    outs = {u for u in (units.get("outputs") or []) if u}
    dists = {u for u in (units.get("disturbances") or []) if u}
    if len(outs) == 1 and len(dists) == 1 and len(units.get("outputs") or []) == int(
            result["plant"]["ny"]) and len(units.get("disturbances") or []) == int(result["plant"]["p"]):
        return f"σ_max of w → y  ({next(iter(outs))} per {next(iter(dists))})"
    return "σ_max of w → y"


def _gamma(result: dict[str, Any]) -> float | None:
    """The design's H-infinity bound: ``lmi.gamma``, else ``sqrt(lmi.mu)`` (Theorem 1), else None."""
    lmi = result.get("lmi") or {}
    if lmi.get("gamma") is not None:
        return float(lmi["gamma"])
    if lmi.get("mu") is not None and float(lmi["mu"]) > 0:
        return math.sqrt(float(lmi["mu"]))
    return None


def figure_to_svg(fig: Figure) -> str:
    """Serialize a figure as SVG text (no XML prolog, no DOCTYPE, no metadata)."""
    buffer = io.StringIO()
    fig.savefig(buffer, format="svg", metadata={"Creator": None, "Date": None, "Format": None,
                                                 "Type": None})
    text = buffer.getvalue()
    return text[text.index("<svg"):]


def raster_dpi(fig: Figure) -> float:
    """The dpi that gives :data:`RASTER_WIDTH_PX` pixels across ``fig`` (the PDF's printed width)."""
    return RASTER_WIDTH_PX / float(fig.get_figwidth())


def figure_to_png(fig: Figure, dpi: float | None = None) -> bytes:
    """Serialize a figure as PNG bytes at ``dpi`` (default :func:`raster_dpi`)."""
    return image_to_png(figure_to_image(fig, dpi))


def figure_to_image(fig: Figure, dpi: float | None = None) -> Any:
    """Draw a figure once with Agg at ``dpi`` and return it as an RGB :class:`PIL.Image.Image`.

    RGB (no alpha channel) so that the PDF embeds it without splitting out a soft mask, and the
    same pixels serve the HTML's PNG.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    previous = fig.get_dpi()
    fig.set_dpi(dpi or raster_dpi(fig))
    fig.set_facecolor("white")
    try:
        fig.canvas.draw()
        canvas: Any = fig.canvas
        rgba = canvas.buffer_rgba()
        image = Image.frombuffer("RGBA", (int(rgba.shape[1]), int(rgba.shape[0])), rgba.tobytes(),
                                 "raw", "RGBA", 0, 1).convert("RGB")
    finally:
        fig.set_dpi(previous)
    return image


def image_to_png(image: Any) -> bytes:
    """PNG bytes of a PIL image, lightly compressed (the encoder's time matters more than bytes)."""
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", compress_level=1)
    return buffer.getvalue()


def close(fig: Figure) -> None:
    """Release a figure once it has been serialized (pyplot only tracks the figures it made)."""
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close(fig)
