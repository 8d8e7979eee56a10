"""Tests of reports.sim_figures on hand-built simulation runs (no lmifb import).

Equation numbers refer to the paper in ``../shared/paper/``; the suspension run imitates Fig. 15
(states ``x = [zs - zus, zus - zr, dzs, dzus]``, road ``zr``).
"""

from __future__ import annotations

import io

import numpy as np

from reports.sim_figures import simulation_figures


def _run(n, m, *, absolute=False, start=0.0, u_max=None):
    t = np.linspace(0.0, 4.0, 81)
    x = np.vstack([np.exp(-t) * (i + 1) for i in range(n)])
    u = np.vstack([np.sin(t) * 3 for _ in range(m)])
    run = {"name": "demo @ box centre", "t": t.tolist(), "x": x.tolist(), "u": u.tolist(),
           "u_command": None, "xi": [], "omega": None, "w": None, "absolute_positions": None,
           "closed_loop_from": start, "controller_kind": "position",
           "design_loop": {"x": x.tolist(), "u": u.tolist()}, "max_abs_difference": 1.5e-9,
           "metrics": {"peak_u": [3.0] * m, "u_max": u_max, "peak_u_within_limit": None}}
    if absolute:
        road = np.where(t < 2.0, 0.0, 0.02)
        run["omega"] = [road.tolist()]
        run["absolute_positions"] = [(x[0] + x[1] + road).tolist(), (x[1] + road).tolist()]
    return run


def test_pendulum_like_run_gives_states_and_input_figures():
    result = {"plant": {"names": {"states": ["phi", "dphi"], "inputs": ["tau"]}},
              "simulations": [{"name": "pendulum", "runs": [_run(2, 1, u_max=[5.0])]}]}
    found = simulation_figures(result)
    assert len(found) == 2
    (states_caption, states_fig), (input_caption, input_fig) = found
    assert "dashed" in states_caption and "1.50e-09" in states_caption
    assert "±u_max = 5" in input_caption
    labels = [line.get_label() for line in states_fig.axes[0].get_lines()]
    assert "phi (realized)" in labels and "design loop (full-state K)" in labels
    limits = sorted(line.get_ydata()[0] for line in input_fig.axes[0].get_lines()
                    if line.get_color() == "tab:red")
    assert limits == [-5.0, 5.0]
    buffer = io.BytesIO()
    states_fig.savefig(buffer, format="png")
    assert buffer.getvalue().startswith(b"\x89PNG")


def test_suspension_like_run_adds_absolute_positions_and_switch_line():
    names = {"states": ["zs-zus", "zus-zr", "dzs", "dzus"], "inputs": ["Fc"], "disturbances": ["dzr"]}
    result = {"plant": {"names": names}, "simulations": [_run(4, 1, absolute=True, start=1.0)]}
    found = simulation_figures(result)
    assert len(found) == 3
    caption, fig = found[2]
    assert "zs, zus" in caption and "zr" in caption and "Open loop (u = 0) until 1 s" in caption
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    assert {"zs", "zus", "zr", "controller switched on"} <= set(labels)


def test_no_simulations_no_figures():
    assert simulation_figures({"simulations": None}) == []
