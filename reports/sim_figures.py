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

from reports import _plant_point, _units, figures
from reports import _runs as _runs_module

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

_DESIGN_STYLE = {"linestyle": "--", "linewidth": 1.0, "color": "black", "alpha": 0.7}
_SWITCH_STYLE = {"color": "grey", "linestyle": ":", "linewidth": 1.0}
_OPEN_STYLE = {"color": "#9a9a9a", "linewidth": 0.8}
#: A trace with more sign changes than this, sustained over the run, is drawn as its envelope (a
#: chirp is otherwise a solid band); ringing that decays between road steps stays a line.
_DENSE = 150
_SUSTAINED = 0.2
_BINS = 100
#: Long traces are drawn from at most twice this many samples (each bucket's min and max).
_BUCKETS = 900


def simulation_runs(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs of ``result["simulations"]`` that can be drawn: the one reader of this module."""
    return _runs_module.runs_with_traces(result)


def _runs(result: dict[str, Any]) -> Iterator[dict[str, Any]]:
    yield from simulation_runs(result)


def _names(result: dict[str, Any], key: str, count: int, stem: str) -> list[str]:
    return _units.names(result, key, count, stem)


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


def is_dense(signal: np.ndarray) -> bool:
    """True when a trace oscillates too often, and for most of the run, to be read as a line.

    Dense: more than ``_DENSE`` sign changes about the median, and the median over time windows of
    the window's range above ``_SUSTAINED`` of the whole range (a sustained oscillation).
    """
    centred = signal - np.median(signal)
    if int(np.count_nonzero(np.diff(np.signbit(centred)))) <= _DENSE:
        return False
    _, lower, upper = envelope(np.arange(signal.size, dtype=float), signal)
    spread = float(np.ptp(signal))
    return spread > 0 and float(np.median(upper - lower)) > _SUSTAINED * spread


def envelope(t: np.ndarray, signal: np.ndarray, bins: int = _BINS
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t_mid, lower, upper)``: the minimum and maximum of ``signal`` over ``bins`` time windows."""
    edges = np.linspace(0, t.size, min(bins, t.size) + 1).astype(int)
    edges = np.unique(edges)
    lower = np.minimum.reduceat(signal, edges[:-1])
    upper = np.maximum.reduceat(signal, edges[:-1])
    middle = t[np.minimum((edges[:-1] + edges[1:]) // 2, t.size - 1)]
    return middle, lower, upper


def thinned(t: np.ndarray, signal: np.ndarray, buckets: int = _BUCKETS
            ) -> tuple[np.ndarray, np.ndarray]:
    """At most ``2 * buckets`` samples of a trace, keeping each bucket's minimum and maximum (in
    time order), so that a line drawn at the report's width shows the same peaks."""
    if signal.size <= 2 * buckets:
        return t, signal
    edges = np.linspace(0, signal.size, buckets + 1).astype(int)
    if not np.all(np.isfinite(signal)):      # argmin/argmax semantics with NaN: bucket by bucket
        keep = []
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            low, high = a + int(np.argmin(signal[a:b])), a + int(np.argmax(signal[a:b]))
            keep.extend(sorted((low, high)))
        index = np.asarray(keep)
        return t[index], signal[index]
    low, high = _first_index_of(signal, edges, np.minimum), _first_index_of(signal, edges, np.maximum)
    index = np.column_stack([np.minimum(low, high), np.maximum(low, high)]).ravel()
    return t[index], signal[index]


def _first_index_of(signal: np.ndarray, edges: np.ndarray, extreme: np.ufunc) -> np.ndarray:
    """Per bucket ``[edges[k], edges[k + 1])``, the first index of its minimum or maximum (what
    ``argmin`` / ``argmax`` return), for all buckets at once."""
    values = extreme.reduceat(signal, edges[:-1])
    bucket = np.repeat(np.arange(edges.size - 1), np.diff(edges))
    hits = np.flatnonzero(signal == values[bucket])
    _, first = np.unique(bucket[hits], return_index=True)
    return hits[first]


def _line(ax, t: np.ndarray, signal: np.ndarray, **style: Any) -> Any:
    """``ax.plot`` of a thinned trace."""
    return ax.plot(*thinned(t, signal), **style)[0]


def _trace(ax, t: np.ndarray, signal: np.ndarray, dense: bool, label: str, **style: Any) -> Any:
    """A line, or for a dense trace its min/max envelope as a filled band."""
    if not dense:
        return _line(ax, t, signal, label=label, **style)
    middle, lower, upper = envelope(t, signal)
    colour = style.get("color")
    label = label + ", envelope" if label else ""
    ax.plot(middle, upper, color=colour, lw=0.9)
    ax.plot(middle, lower, color=colour, lw=0.9)
    return ax.fill_between(middle, lower, upper, alpha=0.3, lw=0.0, color=colour, label=label)


def _open_loop_line(ax, t: np.ndarray, signal: np.ndarray | None, dense: bool, label: str | None
                    ) -> None:
    """The open-loop response (u = 0) in grey, or the outline of its envelope."""
    if signal is None:
        return
    if not dense:
        _line(ax, t, signal, label=label, zorder=1, **_OPEN_STYLE)
        return
    middle, lower, upper = envelope(t, signal)
    ax.plot(middle, upper, label=label, zorder=1, **_OPEN_STYLE)
    ax.plot(middle, lower, zorder=1, **_OPEN_STYLE)


def open_loop(result: dict[str, Any], run: dict[str, Any]) -> np.ndarray | None:
    """States of the plant with u = 0 under the run's disturbance, from its initial state.

    Computed here from the plant at the run's ``plant_point`` (:mod:`reports._plant_point`), the
    drive linearly interpolated between samples (first-order hold, as :func:`scipy.signal.lsim`, without
    importing scipy.signal): ``x' = A x + H w``. A run that stores the exogenous position
    ``omega`` instead of ``w = omega'`` is integrated as ``x = x~ + H omega``,
    ``x~' = A x~ + A H omega`` (the same system, without differentiating the road). None for a run
    without a disturbance, a nonlinear plant model, or a point that cannot be placed.
    """
    if run.get("plant_model", "linear") != "linear" or not isinstance(run.get("plant_point"), dict):
        return None
    signal = run.get("w") if run.get("w") is not None else run.get("omega")
    if signal is None or not np.any(np.asarray(signal)):
        return None
    plant = _plant_point.plant_at(result, run["plant_point"])
    if plant is None:
        return None
    A, H = plant["A"], plant["H"]
    t, x0 = np.asarray(run["t"], dtype=float), np.asarray(run["x"], dtype=float)[:, 0]
    drive = np.asarray(signal, dtype=float)
    shift = run.get("w") is None  # integrate x~ = x - H omega
    B = A @ H if shift else H
    start = x0 - H @ drive[:, 0] if shift else x0
    states = first_order_hold_response(A, B, drive, t, start)
    return states + H @ drive if shift else states


def first_order_hold_response(A: np.ndarray, B: np.ndarray, drive: np.ndarray, t: np.ndarray,
                              x0: np.ndarray) -> np.ndarray:
    r"""States (n x T) of ``x' = A x + B u`` from ``x0`` at the times ``t``, ``u`` (m x T) linear between
    samples: exact per step,

    .. math:: x_{k+1} = \Phi x_k + \Gamma_0 u_k + \Gamma_1 u_{k+1}, \quad
              \exp\begin{bmatrix} A h & B h & 0 \\ 0 & 0 & I \\ 0 & 0 & 0 \end{bmatrix}
              = \begin{bmatrix} \Phi & \Gamma_0 + \Gamma_1 & \Gamma_1 \\ & I & I \\ & & I \end{bmatrix}

    with one matrix exponential per distinct step ``h`` (one on a uniform grid, up to rounding)."""
    from scipy.linalg import expm

    n, m = B.shape
    out = np.empty((n, t.size))
    out[:, 0] = x0
    steps = np.diff(t)
    if steps.size and np.allclose(steps, steps.mean(), rtol=1e-9, atol=0.0):
        M = np.zeros((n + 2 * m, n + 2 * m))
        h = float(steps.mean())
        M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
        E = expm(M)
        gamma1 = E[:n, n + m:]
        forced = (E[:n, n:n + m] - gamma1) @ drive[:, :-1] + gamma1 @ drive[:, 1:]
        return _linear_scan(E[:n, :n], np.column_stack([x0, forced]))
    span = max(float(t[-1] - t[0]), 1e-300) if t.size > 1 else 1.0
    keys = np.round(steps / span * 1e15)
    maps = {}
    for key in np.unique(keys):
        h = float(steps[np.argmax(keys == key)])
        M = np.zeros((n + 2 * m, n + 2 * m))
        M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
        E = expm(M)
        maps[key] = (E[:n, :n], E[:n, n:n + m] - E[:n, n + m:], E[:n, n + m:])
    x = np.asarray(x0, dtype=float)
    for k, key in enumerate(keys):
        phi, gamma0, gamma1 = maps[key]
        x = phi @ x + gamma0 @ drive[:, k] + gamma1 @ drive[:, k + 1]
        out[:, k + 1] = x
    return out


def _linear_scan(phi: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``x_k = sum_{j <= k} phi^(k - j) z_j`` for every column ``k`` (``x_{k+1} = phi x_k + z_{k+1}``,
    ``x_0 = z_0``), by doubling: ``ceil(log2 T)`` vectorized passes instead of ``T`` Python steps."""
    x, power, span = z.copy(), phi, 1
    while True:
        x[:, span:] = x[:, span:] + power @ x[:, :-span]
        span *= 2
        if span >= x.shape[1]:
            return x
        power = power @ power


def _group_label(result: dict[str, Any], rows: range, title: str) -> str:
    """``positions d (m)``: the title with the distinct stated units of the states of ``rows``."""
    count = int((result.get("plant") or {}).get("n") or 2 * len(rows))
    every = _units.units(result, "states", count)
    found = list(dict.fromkeys(str(every[i]) for i in rows if i < count and every[i]))
    return _units.with_unit(title, ", ".join(found) if found else None)


def _states_figure(result: dict[str, Any], run: dict[str, Any], names: list[str],
                   opened: np.ndarray | None) -> tuple[str, Figure]:
    t, x = np.asarray(run["t"]), np.asarray(run["x"])
    design = np.asarray(run["design_loop"]["x"])
    q = x.shape[0] // 2
    fig, axes = figures.stacked_figure(2, 1.9)
    dense_any = False
    for ax, rows, title in zip(axes, (range(q), range(q, 2 * q)), ("positions d", "velocities v"),
                               strict=True):
        for k, i in enumerate(rows):
            dense = is_dense(x[i])
            dense_any |= dense
            colour = f"C{k}"
            _open_loop_line(ax, t, None if opened is None else opened[i], dense,
                            "open loop (u = 0)" if k == 0 and opened is not None else None)
            _trace(ax, t, x[i], dense, f"{names[i]} (realized)", color=colour)
            if not dense:
                _line(ax, t, design[i], **_DESIGN_STYLE)
        if not dense_any:
            ax.plot([], [], label="design loop (full-state K)", **_DESIGN_STYLE)
        _switch_line(ax, run)
        ax.set_ylabel(_group_label(result, rows, title), fontsize=8)
        ax.grid(True, color="#eeeeee", lw=0.5)
        figures.outside_legend(ax)
    axes[-1].set_xlabel("time t (s)")
    axes[0].set_title(_plant_point.display_name(result, run), fontsize=9)
    name = _plant_point.display_name(result, run)
    caption = (f"{name}: plant states of the realized {run.get('controller_kind', '')} feedback "
               f"loop (solid) and of the full-state design loop on the augmented system (dashed; "
               f"largest difference {run['max_abs_difference']:.2e}).")
    if dense_any:
        caption += (" Fast oscillations are drawn as their envelope (minimum and maximum over "
                    f"{_BINS} time windows); the design loop is not drawn where it would hide them.")
    if opened is not None:
        caption += (" Grey: the open-loop plant (u = 0) under the same disturbance, computed in the "
                    "report from the plant at this run's parameters.")
    return caption + _switch_caption(run), fig


def _switch_caption(run: dict[str, Any]) -> str:
    start = float(run.get("closed_loop_from") or 0.0)
    return f" Open loop (u = 0) until {start:g} s (dotted line)." if start > 0.0 else ""


def _input_figure(result: dict[str, Any], run: dict[str, Any], names: list[str]) -> tuple[str, Figure]:
    t, u = np.asarray(run["t"]), np.asarray(run["u"])
    design = np.asarray(run["design_loop"]["u"])
    fig, axes = figures.stacked_figure(1, 2.0)
    ax = axes[0]
    unit = _units.shared_unit(result, "inputs", u.shape[0])
    dense_any = False
    for i in range(u.shape[0]):
        dense = is_dense(u[i])
        dense_any |= dense
        _trace(ax, t, u[i], dense, f"{names[i]} (applied)", color=f"C{i}")
        if not dense:
            _line(ax, t, design[i], **_DESIGN_STYLE)
        if run.get("u_command") is not None:
            _line(ax, t, np.asarray(run["u_command"])[i], linewidth=0.8, label=f"{names[i]} commanded")
    u_max = (run.get("metrics") or {}).get("u_max")
    for k, limit in enumerate(u_max or []):
        label = "±u_max" if k == 0 else None
        ax.axhline(limit, color="tab:red", linewidth=0.8, label=label)
        ax.axhline(-limit, color="tab:red", linewidth=0.8)
    _switch_line(ax, run)
    ax.set(xlabel="time t (s)", ylabel=_units.with_unit("input u", unit))
    ax.grid(True, color="#eeeeee", lw=0.5)
    figures.outside_legend(ax)
    suffix = f" {unit}" if unit else ""
    peaks = ", ".join(f"{v:.4g}{suffix}" for v in run["metrics"]["peak_u"])
    limits = (f" against ±u_max = {', '.join(f'{v:g}' for v in u_max)}{suffix} (red)" if u_max else "")
    drawn = ("(its envelope, the minimum and maximum over time windows; the design loop is not drawn "
             "over it)" if dense_any else "(solid) and of the design loop (dashed)")
    caption = (f"{_plant_point.display_name(result, run)}: control input of the realized controller "
               f"{drawn}; peak |u| = {peaks}{limits}.")
    return caption + _switch_caption(run), fig


def _absolute_figure(result: dict[str, Any], run: dict[str, Any], names: list[str], road: str,
                     opened: np.ndarray | None) -> tuple[str, Figure]:
    t, positions = np.asarray(run["t"]), np.asarray(run["absolute_positions"])
    omega = np.asarray(run["omega"])
    fig, axes = figures.stacked_figure(1, 2.1)
    ax = axes[0]
    absolute_open = None
    if opened is not None:
        plant = result["plant"]
        q = int(plant["q"])
        S = np.asarray(plant["S"], dtype=float).reshape(q, q)
        E = np.asarray(plant["E"], dtype=float).reshape(q, -1)
        absolute_open = np.linalg.solve(S, opened[:q] - E @ omega)
    for i, row in enumerate(positions):
        dense = is_dense(row)
        if absolute_open is not None:
            _open_loop_line(ax, t, absolute_open[i], dense,
                            f"{names[i]} open loop (u = 0)" if i == 0 else None)
        _trace(ax, t, row, dense, names[i], color=f"C{i}")
    for j, row in enumerate(omega):
        label = road if j == 0 else None
        if is_dense(row):  # the road's envelope as two thin lines: a fill would hide the masses
            middle, lower, upper = envelope(t, row)
            ax.plot(middle, upper, color="black", lw=0.7, alpha=0.7,
                    label=None if label is None else label + ", envelope")
            ax.plot(middle, lower, color="black", lw=0.7, alpha=0.7)
        else:
            _line(ax, t, row, color="black", linewidth=0.6, alpha=0.6, label=label)
    _switch_line(ax, run)
    ax.set_title(_plant_point.display_name(result, run), fontsize=9)
    ylabel = _group_label(result, range(positions.shape[0]), "absolute position")
    ax.set(xlabel="time t (s)", ylabel=ylabel)
    ax.grid(True, color="#eeeeee", lw=0.5)
    figures.outside_legend(ax)
    caption = (f"{_plant_point.display_name(result, run)}: absolute positions {', '.join(names)} "
               f"recovered as S^-1 (d - E omega), and the exogenous position {road} (black), as in the "
               f"paper's Fig. 15.")
    if absolute_open is not None:
        caption += " Grey: the same positions of the open-loop plant (u = 0) on the same road."
    return caption + _switch_caption(run), fig


def simulation_figures(result: dict[str, Any]) -> list[tuple[str, Figure]]:
    """Caption and figure for every simulated run in ``result["simulations"]``.

    Parameters
    ----------
    result : dict
        Results document whose ``simulations`` holds the output of ``lmifb.simulation.simulate``
        (scenario dicts with ``runs``, or the runs themselves). ``plant.names`` and ``plant.units``
        label the curves.

    Returns
    -------
    list of (str, matplotlib.figure.Figure)
        Per run: states (realized solid, design dashed, open loop grey when the run has a
        disturbance, switch-on line), control input with ``±u_max``, and, when the run has absolute
        positions (``E != 0``), positions and road.
    """
    found = []
    for run in simulation_runs(result):
        n, m = len(run["x"]), len(run["u"])
        states = _names(result, "states", n, "x")
        opened = open_loop(result, run) if "plant" in result and "n" in result["plant"] else None
        found.append(_states_figure(result, run, states, opened))
        found.append(_input_figure(result, run, _names(result, "inputs", m, "u")))
        if run.get("absolute_positions") is not None and run.get("omega") is not None:
            q = n // 2
            absolute = (_absolute_names(states[q:], states[:q])
                        or [f"position {i + 1}" for i in range(q)])
            roads = _names(result, "disturbances", len(run["omega"]), "omega")
            road = (_absolute_names(roads[:1], states[:q]) or ["exogenous position ω"])[0]
            found.append(_absolute_figure(result, run, absolute, road, opened))
    return found
