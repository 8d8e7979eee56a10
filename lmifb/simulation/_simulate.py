"""Closed-loop simulation of a results document: realized controller versus design loop.

Equation numbers refer to the paper cited in README.md, Section V:
the pendulum, nonlinear model (55), released at pi/4, and the Quanser suspension, Eqs. (61)-(62), on a
0.02 m square road (open loop until 6 s) and a 1 -> 10 Hz chirp over 25 s.

:func:`simulate` works on the *plain* results document (``docs/results-format.md``) only. For each
selected plant point it integrates the realized controller (``controller``: ``Ac Bc Cc Dc`` on ``y_m``)
and, independently, the full-state design loop on the augmented system (``gain.K``), and reports the
largest difference between them; for linear plants the two coincide up to the solver tolerance (this is
the exact equivalence of Eqs. (27)-(34) and (35)-(41)). How discontinuous road profiles are handled
without differentiating them is derived in :mod:`lmifb.simulation._integrator`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from lmifb.errors import DesignFileError
from lmifb.scenarios import validate_scenarios
from lmifb.spec import Feedback

from . import _integrator as loops
from ._metrics import run_metrics
from ._plant import controller_data, parameter_box, plant_models, u_limits
from ._signals import Signal

SCHEMA = "lmifb/simulation/v1"
DIGITS = 10  # significant digits kept in the JSON output (differences are computed before rounding)

__all__ = ["SCHEMA", "simulate"]


def _defaults(scenario: Mapping[str, Any], e_nonzero: bool) -> dict[str, Any]:
    full = {"plant_parameters": None, "disturbance": {"type": "none"}, "closed_loop_from": 0.0,
            "saturation": False, "plant": "linear", "initialization": "paper", "samples": 2000,
            "disturbance_is": "position" if e_nonzero else "w"}
    full.update(scenario)
    return full


_REQUIRED = {"plant": ("n", "q", "m", "p", "S", "E", "vertices"), "gain": ("K",),
             "controller": ("kind", "Ac", "Bc", "Cc", "Dc")}
_KINDS = tuple(kind.value for kind in Feedback)


def _require(result: Any) -> None:
    """What the simulation reads from the results document must be there."""
    if not isinstance(result, Mapping):
        raise DesignFileError([("$", "the results document must be an object")])
    problems = []
    for block, keys in _REQUIRED.items():
        section = result.get(block)
        if not isinstance(section, Mapping):
            problems.append((f"$.{block}", "required by the simulation"))
            continue
        problems += [(f"$.{block}.{key}", "required by the simulation") for key in keys if key not in section]
    kind = (result.get("controller") or {}).get("kind")
    if "kind" in (result.get("controller") or {}) and kind not in _KINDS:
        problems.append(("$.controller.kind", f"must be one of {', '.join(_KINDS)}, got {kind!r}"))
    if problems:
        raise DesignFileError(problems)


def _check(result: Mapping[str, Any], scenario: Any, path: str) -> None:
    _require(result)
    plant = result["plant"]
    names = list((plant.get("parametric") or {}).get("parameters", {}))
    problems = validate_scenarios([scenario], n=plant["n"], m=plant["m"], p=plant["p"],
                                  parameter_names=names, path="$",
                                  parameter_box=parameter_box(plant),
                                  vertex_count=len(plant["vertices"]),
                                  has_u_max=u_limits(result) is not None)
    if problems:
        raise DesignFileError([(path + where[len("$[0]"):], msg) for where, msg in problems])


def _segments(signal: Signal, duration: float, start: float) -> list[loops.Segment]:
    cuts = sorted({0.0, duration, start, *signal.breakpoints(duration)})
    merged = [cuts[0]]
    for c in cuts[1:]:
        if c - merged[-1] > 1e-12 * max(1.0, duration):
            merged.append(c)
    return [loops.Segment(a, b, signal.on_segment(a, b),
                          signal.value(0.5 * (a + b)) if signal.piecewise_constant else None,
                          signal.waveform())
            for a, b in zip(merged, merged[1:], strict=False)]


def _initial_controller(setup: loops.LoopSetup, x: np.ndarray, omega: np.ndarray, rule: str):
    """Realized state ``xi`` and design state at switch-on (``xi`` held at this value before).

    Position: ``z = u + L (d - E omega)``, ``L = K2 S^-1``; the paper's ``u(0) = -L (d - E omega)``
    (and "zero") give ``z = 0``, Eq. (33). Velocity: ``g = z - K1 d`` (Fig. 5); "paper" takes ``z = 0``,
    "zero" takes ``g = 0``.
    """
    ctrl, q, n = setup.ctrl, setup.ctrl.q, setup.plant.n
    d = x[:q]
    if ctrl.kind is Feedback.STATE:
        return np.zeros(0), np.zeros(0)
    if ctrl.kind is Feedback.POSITION:
        gain_l = np.linalg.solve(ctrl.S.T, ctrl.K[:, q:n].T).T  # L = K2 S^-1
        xi = np.zeros(ctrl.nc)
        return xi, xi - gain_l @ (d - ctrl.E @ omega)
    k3 = -ctrl.K[:, n:]
    k1 = np.linalg.solve(k3, ctrl.K[:, :q])  # Eq. (41): K[:, :q] = K3 K1
    xi = -k1 @ d if rule == "paper" else np.zeros(ctrl.nc)
    return xi, xi + k1 @ d


def _signals_at(setup, segments, owners, t, states) -> tuple[np.ndarray, np.ndarray]:
    signal = loops.signal_samples(segments, owners, t, setup.plant.p)
    if setup.position_mode:
        return signal, np.zeros_like(signal)
    return states[states.shape[0] - setup.plant.p:], signal


def _both_loops(setup, y_real0, y_design0, segments, grid):
    """Samples of the realized and the design loop, integrated together, once, as one system (each
    loop keeps its own equations, so their difference still measures the equivalence). Without
    saturation on a linear plant both are linear, and the system is passed on in its linear form."""
    real_rhs, design_rhs = loops.realized_rhs(setup), loops.design_rhs(setup)
    split = y_real0.size

    def both_rhs(t, y, signal):
        return np.concatenate([real_rhs(t, y[:split], signal), design_rhs(t, y[split:], signal)])

    y0 = np.concatenate([y_real0, y_design0])
    affine = setup.plant.linear and setup.u_max is None
    linear = loops.linear_form(both_rhs, y0.size, setup.plant.p) if affine else None
    both, owners, _ = loops.integrate(both_rhs, y0, segments, grid, True, linear)
    return both[:split], both[split:], owners


def _closed_loop(setup, rule, y_open_end, segments, grid):
    """Integrate both loops from the switch-on instant; returns the physical samples of each."""
    n, ctrl = setup.plant.n, setup.ctrl
    first = segments[0]
    omega0, _ = setup.omega_w(first.a, y_open_end, first.signal)
    x0 = y_open_end[:n] + setup.plant.shift @ omega0
    xi0, c0 = _initial_controller(setup, x0, omega0, rule)
    tail = [y_open_end[n:]] if not setup.position_mode else []
    xi_stored = xi0 - loops.controller_shift(setup) @ omega0
    y_real0 = np.concatenate([y_open_end[:n], xi_stored] + tail)
    y_design0 = np.concatenate([y_open_end[:n], c0] + tail)
    real, design, owners = _both_loops(setup, y_real0, y_design0, segments, grid)
    t = grid[grid >= first.a]
    omega, w = _signals_at(setup, segments, owners, t, real)
    x_real = real[:n] + setup.plant.shift @ omega
    xi = real[n:n + ctrl.nc] + loops.controller_shift(setup) @ omega
    u_real = ctrl.Cc @ xi + ctrl.Dc @ loops.measurements(setup, x_real, omega, w)
    x_design = design[:n] + setup.plant.shift @ omega
    u_design = loops.design_input(ctrl, x_design, design[n:n + ctrl.design_states()])
    return {"t": t, "x": x_real, "xi": xi, "u": u_real, "omega": omega, "w": w,
            "x_design": x_design, "u_design": u_design, "xi0": xi0}


def _open_loop(setup, segments, grid, x0, first):
    """Plant alone with ``u = 0`` on ``[0, t_on)``; returns samples and the state at ``t_on``.

    ``first`` is the very first segment of the run: it fixes ``omega(0)`` for ``x~(0) = x(0) - H omega(0)``
    even when the controller is on from the start (no open-loop segments).
    """
    p = setup.plant.p
    omega0 = first.signal(first.a)
    y0 = np.concatenate([x0 - setup.plant.shift @ omega0] if setup.position_mode else [x0, np.zeros(p)])
    if not segments:
        return None, y0
    rhs = loops.open_loop_rhs(setup)
    linear = loops.linear_form(rhs, y0.size, p) if setup.plant.linear else None   # u = 0: linear
    states, owners, y_end = loops.integrate(rhs, y0, segments, grid, False, linear)
    t = grid[grid < segments[-1].b]
    omega, w = _signals_at(setup, segments, owners, t, states)
    return {"t": t, "x": states[: setup.plant.n] + setup.plant.shift @ omega, "omega": omega, "w": w}, y_end


def _join(setup, open_part, closed) -> dict[str, np.ndarray]:
    """Open-loop samples (``u = 0``, controller held at its switch-on value) followed by closed-loop ones."""
    if open_part is None:
        return closed
    count, m = open_part["t"].size, setup.plant.m
    held = np.repeat(closed["xi0"][:, None], count, axis=1)
    zeros = np.zeros((m, count))
    out = {key: np.hstack([open_part[key], closed[key]]) for key in ("t", "omega", "w")}
    out["x"] = np.hstack([open_part["x"], closed["x"]])
    out["x_design"] = np.hstack([open_part["x"], closed["x_design"]])
    out["xi"] = np.hstack([held, closed["xi"]])
    out["u"] = np.hstack([zeros, closed["u"]])
    out["u_design"] = np.hstack([zeros, closed["u_design"]])
    return out


def _rows(array: np.ndarray) -> list[list[float]]:
    """``float(f"{v:.10g}")`` of every entry, vectorized: ``round(v 10^k) / 10^k`` with ``k`` fixing 10
    significant digits is the same double whenever ``10^|k|`` is exact (``|k| <= 22``); other entries
    (and non-finite ones) are formatted one by one."""
    values = np.atleast_2d(np.asarray(array, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (DIGITS - 1) - np.floor(np.log10(np.abs(values)))
    plain = np.isfinite(k) & (np.abs(k) <= 22)
    k = np.where(plain, k, 0.0)
    scale = 10.0 ** np.abs(k)
    rounded = np.where(k >= 0, np.round(values * np.where(k >= 0, scale, 1.0)) / np.where(k >= 0, scale, 1.0),
                       np.round(values / scale) * scale)
    rounded = np.where(values == 0.0, values, rounded)
    out = rounded.tolist()
    for i, j in zip(*np.nonzero(~plain & (values != 0.0)), strict=True):
        out[i][j] = float(f"{values[i, j]:.{DIGITS}g}")
    return out


def _absolute_positions(setup, data) -> list[list[float]] | None:
    """``S^-1 (d - E omega)``: absolute positions (e.g. ``z_s, z_us`` of Fig. 15) when ``omega`` is known."""
    ctrl = setup.ctrl
    if not np.any(ctrl.E) or not setup.plant.p:
        return None
    return _rows(np.linalg.solve(ctrl.S, data["x"][: ctrl.q] - ctrl.E @ data["omega"]))


def _simulate_point(scenario, setup, point, grid, limits) -> dict[str, Any]:
    """One plant point: open loop until switch-on, then both loops; JSON-ready output."""
    start, duration = float(scenario["closed_loop_from"]), float(scenario["duration"])
    signal = Signal.from_json(scenario["disturbance"], setup.plant.p)
    segments = _segments(signal, duration, start)
    x0 = np.asarray(scenario["initial_state"], dtype=float)
    open_part, y_on = _open_loop(setup, [s for s in segments if s.b <= start], grid, x0, segments[0])
    closed = _closed_loop(setup, scenario["initialization"], y_on,
                          [s for s in segments if s.a >= start], grid)
    data = _join(setup, open_part, closed)
    diff_x = float(np.abs(data["x"] - data["x_design"]).max())
    diff_u = float(np.abs(data["u"] - data["u_design"]).max()) if data["u"].size else 0.0
    reference = max([start] + [b for b in signal.breakpoints(duration) if b >= start])
    metrics = run_metrics(data["t"], data["x"], data["u"], reference, setup.plant.q, limits)
    return {"name": f"{scenario['name']} @ {point['label']}", "plant_point": point["values"],
            "controller_kind": setup.ctrl.kind.value, "plant_model": "linear" if setup.plant.linear else "nonlinear",
            "disturbance_is": "position" if setup.position_mode else "w", "closed_loop_from": start,
            "t": _rows(data["t"])[0], "x": _rows(data["x"]), "u": _rows(setup.clip(data["u"])),
            "u_command": _rows(data["u"]) if setup.u_max is not None else None,
            "xi": _rows(data["xi"]) if data["xi"].size else [],
            "omega": _rows(data["omega"]) if setup.plant.p else None,
            "w": None if setup.position_mode or not setup.plant.p else _rows(data["w"]),
            "absolute_positions": _absolute_positions(setup, data),
            "design_loop": {"x": _rows(data["x_design"]), "u": _rows(setup.clip(data["u_design"]))},
            "max_abs_difference": max(diff_x, diff_u),
            "max_abs_difference_parts": {"x": diff_x, "u": diff_u},
            "metrics": {**metrics, "reference_time_s": reference}}


def simulate(result: dict, scenario: dict, *, path: str = "$.scenario") -> dict:
    """Simulate one scenario on a results document (``docs/results-format.md``).

    Parameters
    ----------
    result : dict
        Plain results document: ``plant`` (dimensions, ``S``, ``E``, vertices, optional parametric
        expressions), ``gain.K``, ``controller`` (``kind``, ``Ac Bc Cc Dc``), ``design.limits``.
    scenario : dict
        One scenario (see :func:`lmifb.scenarios.validate_scenarios` for the keys; defaults: box centre, no disturbance,
        ``closed_loop_from`` 0, no saturation, linear plant, "paper" initialization, 2000 samples).
    path : str
        JSON path used in error messages.

    Returns
    -------
    dict
        ``{"schema", "name", "scenario" (with defaults filled in), "runs": [...]}``; each run holds
        ``name, plant_point, t, x (n x T), u (m x T, applied), u_command, xi, omega, w,
        absolute_positions, design_loop {x, u}, max_abs_difference, metrics``.

    Raises
    ------
    DesignFileError
        If the scenario is invalid for this result, or the result lacks what the simulation needs.
    """
    _check(result, scenario, path)
    ctrl = controller_data(result)
    full = _defaults(scenario, bool(np.any(ctrl.E)))
    grid = np.linspace(0.0, float(full["duration"]), int(full["samples"]))
    u_limit = u_limits(result)
    limits = None if u_limit is None else u_limit.tolist()
    u_max = u_limit if full["saturation"] else None
    position_mode = full["disturbance_is"] == "position" and result["plant"]["p"] > 0
    runs = []
    for point, plant in plant_models(result, full, position_mode, path):
        setup = loops.LoopSetup(plant, ctrl, position_mode, u_max)
        runs.append(_simulate_point(full, setup, point, grid, limits))
    return {"schema": SCHEMA, "name": full["name"], "scenario": full, "runs": runs}

