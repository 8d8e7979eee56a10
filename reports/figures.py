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


def _pyplot():
    """Import pyplot with the non-interactive Agg backend and the report's style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.family": "DejaVu Sans", "font.size": 9, "svg.fonttype": "none",
                         "axes.spines.top": False, "axes.spines.right": False,
                         "svg.hashsalt": "lmifb-report"})
    return plt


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
        Region shaded in green, ~500-point polytope eigenvalue cloud in grey, one marker per vertex.
    """
    plt = _pyplot()
    loops = _closed_loop.closed_loops(result)
    vertex_eigs = _closed_loop.vertex_eigenvalues(loops)
    cloud = _closed_loop.polytope_eigenvalues(loops)
    region = result["design"].get("region") or {}
    box = _plot_box(np.concatenate([cloud, *vertex_eigs]), region)
    fig, ax = plt.subplots(figsize=(6.8, 4.6), layout="constrained")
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
    fig.legend(loc="outside right upper", fontsize=7.5, frameon=False)
    return fig


def sigma_plot(result: dict[str, Any]) -> Figure | None:
    """Largest singular value of the design closed loop ``w -> y`` per vertex versus frequency.

    Parameters
    ----------
    result : dict
        A results document; the gamma line comes from ``lmi.gamma`` (or ``sqrt(lmi.mu)``).

    Returns
    -------
    matplotlib.figure.Figure or None
        ``None`` when the plant has no disturbance (``p = 0``) or no performance output (``ny = 0``).
    """
    plant = result["plant"]
    if int(plant["p"]) == 0 or int(plant["ny"]) == 0:
        return None
    plt = _pyplot()
    loops = _closed_loop.closed_loops(result)
    omega = _closed_loop.frequency_grid(loops)
    fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
    peaks = []
    for i, loop in enumerate(loops):
        sigma = _closed_loop.sigma_max(loop, omega)
        peaks.append(float(np.max(sigma)))
        stable = bool(np.all(np.linalg.eigvals(loop["A"]).real < 0)) if loop["A"].size else True
        note = "" if stable else " (unstable: not an H∞ norm)"
        ax.loglog(omega, sigma, lw=1.4, label=f"vertex {i + 1}: peak {peaks[-1]:.4g}{note}")
    gamma = _gamma(result)
    if gamma is not None:
        ax.axhline(gamma, color="#b3261e", ls="--", lw=1.2, label=f"γ = {gamma:.4g} (design bound)")
    top = max([p for p in peaks if np.isfinite(p)] + [gamma or 0.0])
    if top > 0:
        ax.set_ylim(bottom=top * 1e-4, top=top * 3.0)
    ax.set(xlabel="frequency ω (rad/s)", ylabel="σ_max of w → y",
           title="Disturbance to performance output, design closed loop")
    ax.grid(True, which="both", color="#e5e5e5", lw=0.5)
    ax.legend(fontsize=7.5, framealpha=0.9)
    return fig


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


def figure_to_png(fig: Figure, dpi: int = 150) -> bytes:
    """Serialize a figure as PNG bytes at ``dpi``."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white")
    return buffer.getvalue()


def close(fig: Figure) -> None:
    """Release a pyplot-managed figure once it has been serialized."""
    import matplotlib.pyplot as plt

    plt.close(fig)
