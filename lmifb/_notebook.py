"""HTML summary of a :class:`~lmifb.result.Design` for Jupyter (``Design._repr_html_``).

Equation numbers refer to the paper in ``../shared/paper/``: the gain ``K = [K1 K2 K3]`` of Eq. (21)
(position) or Eq. (41) (velocity), the region S(alpha, r, theta) of Eq. (13), gamma of Theorem 1. Every
text that comes from the user (names, description) is escaped.
"""

from __future__ import annotations

from html import escape
from typing import Any

import numpy as np


def _number(value: Any) -> str:
    return "—" if value is None else escape(f"{float(value):.6g}")


def matrix_html(a: np.ndarray | None) -> str:
    """A small matrix as a nested HTML table (``—`` when absent)."""
    if a is None:
        return "—"
    rows = "".join("<tr>" + "".join(f"<td>{_number(v)}</td>" for v in row) + "</tr>"
                   for row in np.atleast_2d(a))
    return f"<table>{rows}</table>"


def design_html(design: Any) -> str:
    """The designed (or audited) controller (a :class:`~lmifb.result.Design`; not imported here, which
    would be a cycle) as an HTML table: what, against which region, the gain."""
    spec, plant = design.spec, design.spec.plant
    region = spec.region
    rows = [
        ("name", escape(spec.name)),
        ("mode", escape(spec.mode)),
        ("feedback", escape(f"{spec.feedback.value} (realized: {', '.join(design.controller.measurements)})")),
        ("objective", escape(spec.objective.value)),
        ("region S(α, r, θ)", f"α = {_number(region.alpha)}, r = {_number(region.radius)}, "
                              f"θ = {_number(region.theta_deg)}°"),
        ("plant", escape(f"n = {plant.n}, q = {plant.q}, m = {plant.m}, p = {plant.p}, ny = {plant.ny}; "
                         f"{len(plant.vertices)} {'vertex' if len(plant.vertices) == 1 else 'vertices'}")),
        ("states", escape(", ".join(plant.state_names))),
        ("γ (Theorem 1)", _number(design.gamma)),
        ("K", matrix_html(design.K)),
        ("K1, K2, K3", " ".join(matrix_html(k) for k in (design.K1, design.K2, design.K3))),
        ("solver", escape("—" if design.solver is None else f"{design.solver.name} {design.solver.status}")),
    ]
    body = "".join(f"<tr><th style='text-align:left'>{key}</th><td>{value}</td></tr>" for key, value in rows)
    return (f"<div><p><b>lmifb design</b> (not certified until proofs_check has checked it)</p>"
            f"<table>{body}</table></div>")
