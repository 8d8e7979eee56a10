"""Figures of the closed-loop simulations stored in ``result["simulations"]``.

Equation numbers refer to the paper in ``../shared/paper/`` (Implementations of Full State Feedback Robust
Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback). The figures
mirror Section V: states of the pendulum (Figs. 7-8, 10-11), the control input with its limit
(Figs. 9, 12, 16, 18) and, for plants driven by an exogenous position (``E != 0``), the absolute
positions ``z_s``, ``z_us`` and the road ``z_r`` (Figs. 15, 17, 23-24).

Each entry of ``result["simulations"]`` is either one run (the dicts inside ``runs`` of
``lmifb.simulation.simulate``) or a whole scenario with a ``runs`` list; both are accepted. This module
reads plain data only and never imports :mod:`lmifb`; matplotlib is imported lazily with the Agg backend.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

_DESIGN_STYLE = {"linestyle": "--", "linewidth": 1.0, "color": "black", "alpha": 0.7}
_SWITCH_STYLE = {"color": "grey", "linestyle": ":", "linewidth": 1.0}


def _figure(rows: int) -> Figure:
    """A new Agg-backed figure with ``rows`` stacked axes sharing the time axis."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 2.2 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    fig.subplots(rows, 1, sharex=True, squeeze=False)
    return fig


def _runs(result: dict[str, Any]) -> Iterator[dict[str, Any]]:
    for entry in result.get("simulations") or []:
        if isinstance(entry, dict) and "runs" in entry:
            yield from entry["runs"]
        elif isinstance(entry, dict) and "t" in entry:
            yield entry


def _names(result: dict[str, Any], key: str, count: int, stem: str) -> list[str]:
    names = list(((result.get("plant") or {}).get("names") or {}).get(key) or [])
    return names if len(names) == count else [f"{stem}{i + 1}" for i in range(count)]


def _undotted(name: str) -> str:
    """``dzs``/``zs_dot``/``zs'`` -> ``zs``: the position whose rate a velocity state is."""
    for suffix in ("_dot", "dot", "'"):
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)]
    return name[1:] if name.startswith("d") and len(name) > 1 else name


def _absolute_names(rates: list[str], positions: list[str]) -> list[str] | None:
    """Names of the positions whose rates are ``rates``, if each shows up in the position names."""
    names = [_undotted(name) for name in rates]
    if len(set(names)) == len(names) and all(any(x in p for p in positions) for x in names):
        return names
    return None


def _switch_line(ax, run: dict[str, Any]) -> None:
    start = float(run.get("closed_loop_from") or 0.0)
    if start > 0.0:
        ax.axvline(start, label="controller switched on", **_SWITCH_STYLE)


def _states_figure(run: dict[str, Any], names: list[str]) -> tuple[str, Figure]:
    t, x = np.asarray(run["t"]), np.asarray(run["x"])
    design = np.asarray(run["design_loop"]["x"])
    q = x.shape[0] // 2
    fig = _figure(2)
    for ax, rows, title in zip(fig.axes, (range(q), range(q, 2 * q)), ("positions d", "velocities v"),
                               strict=True):
        for i in rows:
            ax.plot(t, x[i], label=f"{names[i]} (realized)")
            ax.plot(t, design[i], **_DESIGN_STYLE)
        ax.plot([], [], label="design loop (full-state K)", **_DESIGN_STYLE)
        _switch_line(ax, run)
        ax.set_ylabel(title)
        ax.legend(fontsize=7, loc="best")
    fig.axes[-1].set_xlabel("time (s)")
    fig.suptitle(run["name"], fontsize=9)
    caption = (f"{run['name']}: plant states of the realized {run.get('controller_kind', '')} feedback "
               f"loop (solid) and of the full-state design loop on the augmented system (dashed; "
               f"largest difference {run['max_abs_difference']:.2e}).")
    return caption + _switch_caption(run), fig


def _switch_caption(run: dict[str, Any]) -> str:
    start = float(run.get("closed_loop_from") or 0.0)
    return f" Open loop (u = 0) until {start:g} s (dotted line)." if start > 0.0 else ""


def _input_figure(run: dict[str, Any], names: list[str]) -> tuple[str, Figure]:
    t, u = np.asarray(run["t"]), np.asarray(run["u"])
    design = np.asarray(run["design_loop"]["u"])
    fig = _figure(1)
    ax = fig.axes[0]
    for i in range(u.shape[0]):
        ax.plot(t, u[i], label=f"{names[i]} (applied)")
        ax.plot(t, design[i], **_DESIGN_STYLE)
        if run.get("u_command") is not None:
            ax.plot(t, np.asarray(run["u_command"])[i], linewidth=0.8, label=f"{names[i]} commanded")
    u_max = (run.get("metrics") or {}).get("u_max")
    for k, limit in enumerate(u_max or []):
        label = "±u_max" if k == 0 else None
        ax.axhline(limit, color="tab:red", linewidth=0.8, label=label)
        ax.axhline(-limit, color="tab:red", linewidth=0.8)
    _switch_line(ax, run)
    ax.set(xlabel="time (s)", ylabel="input u")
    ax.legend(fontsize=7, loc="best")
    peaks = ", ".join(f"{v:.4g}" for v in run["metrics"]["peak_u"])
    limits = f" against ±u_max = {', '.join(f'{v:g}' for v in u_max)} (red)" if u_max else ""
    caption = (f"{run['name']}: control input of the realized controller (solid) and of the design loop "
               f"(dashed); peak |u| = {peaks}{limits}.")
    return caption + _switch_caption(run), fig


def _absolute_figure(run: dict[str, Any], names: list[str], road: str) -> tuple[str, Figure]:
    t, positions = np.asarray(run["t"]), np.asarray(run["absolute_positions"])
    omega = np.asarray(run["omega"])
    fig = _figure(1)
    ax = fig.axes[0]
    for i, row in enumerate(positions):
        ax.plot(t, row, label=names[i])
    for j, row in enumerate(omega):
        ax.plot(t, row, color="grey", linewidth=1.0, label=road if j == 0 else None)
    _switch_line(ax, run)
    ax.set(xlabel="time (s)", ylabel="absolute position")
    ax.legend(fontsize=7, loc="best")
    caption = (f"{run['name']}: absolute positions {', '.join(names)} recovered as S^-1 (d - E omega), "
               f"and the exogenous position {road} (grey), as in the paper's Fig. 15.")
    return caption + _switch_caption(run), fig


def simulation_figures(result: dict[str, Any]) -> list[tuple[str, Figure]]:
    """Caption and figure for every simulated run in ``result["simulations"]``.

    Parameters
    ----------
    result : dict
        Results document whose ``simulations`` holds the output of ``lmifb.simulation.simulate``
        (scenario dicts with ``runs``, or the runs themselves). ``plant.names`` labels the curves.

    Returns
    -------
    list of (str, matplotlib.figure.Figure)
        Per run: states (realized solid, design dashed, switch-on line), control input with
        ``±u_max``, and, when the run has absolute positions (``E != 0``), positions and road.
    """
    found = []
    for run in _runs(result):
        n, m = len(run["x"]), len(run["u"])
        states = _names(result, "states", n, "x")
        found.append(_states_figure(run, states))
        found.append(_input_figure(run, _names(result, "inputs", m, "u")))
        if run.get("absolute_positions") is not None and run.get("omega") is not None:
            q = n // 2
            absolute = (_absolute_names(states[q:], states[:q])
                        or [f"position {i + 1}" for i in range(q)])
            roads = _names(result, "disturbances", len(run["omega"]), "omega")
            road = (_absolute_names(roads[:1], states[:q]) or ["exogenous position ω"])[0]
            found.append(_absolute_figure(run, absolute, road))
    return found
