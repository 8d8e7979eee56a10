"""PNG figures of the reproduction, one per figure of Section V of the paper (Figs. 7-12, 15-18, 23-24).

Equation numbers refer to the paper cited in README.md. Every curve is simulation data produced by
:mod:`lmifb.simulation` inside :mod:`lmifb.reproduce`: our design (solid) beside the paper's published
gain (audit example, orange), the realized position-only / velocity-only controller in the loop. The
pendulum runs use the nonlinear model (55); the suspension runs Eqs. (61)-(62) at both vertices of
``M_s``. matplotlib is imported lazily, with the Agg canvas (no display needed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

OURS, PAPER, OPEN, ROAD = "tab:blue", "tab:orange", "0.55", "0.3"
SUSPENSION_LIMIT = 39.2


def _figure(rows: int, low_res: bool):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 2.3 * rows + 0.5), dpi=60 if low_res else 110, layout="constrained")
    FigureCanvasAgg(fig)
    fig.subplots(rows, 1, sharex=True, squeeze=False)
    return fig


def runs_of(doc: dict[str, Any] | None, scenario: str, key: str = "simulations") -> list[dict[str, Any]]:
    """Runs of one scenario (run names are ``"<scenario> @ <plant point>"``)."""
    if doc is None:
        return []
    return [r for r in doc.get(key) or [] if r["name"].split(" @ ")[0] == scenario]


def _label_point(run: dict[str, Any]) -> str:
    point = run["plant_point"]
    for name in ("Ms", "m"):
        if name in point:
            return f"{name} = {point[name]:g}"
    return run["name"].split(" @ ")[-1]


def _pendulum(docs, ours: str, paper: str, signal: tuple[str, int], ylabel: str, title: str, low_res: bool):
    fig = _figure(1, low_res)
    ax = fig.axes[0]
    for file, colour, who in ((ours, OURS, "our design"), (paper, PAPER, "paper's K")):
        for run in runs_of(docs.get(file), "nonlinear-release-pi/4-nominal"):
            ax.plot(run["t"], run[signal[0]][signal[1]], color=colour, label=f"{who}, m = 0.1 kg")
        for run in runs_of(docs.get(file), "nonlinear-release-pi/4"):
            ax.plot(run["t"], run[signal[0]][signal[1]], color=colour, linewidth=0.7, linestyle=":")
    ax.plot([], [], color="k", linewidth=0.7, linestyle=":", label="vertices m = 0.09, 0.11 kg")
    ax.axhline(0.0, color="k", linewidth=0.5)
    ax.set(xlabel="time (s)", ylabel=ylabel, title=title)
    ax.legend(fontsize=7)
    return fig


def _switch(ax, run: dict[str, Any]) -> None:
    start = float(run.get("closed_loop_from") or 0.0)
    if start > 0:
        ax.axvline(start, color="grey", linestyle=":", linewidth=1.0)


def _suspension_positions(docs, ours: str, paper: str, title: str, low_res: bool):
    fig = _figure(2, low_res)
    for ax, file, who in zip(fig.axes, (ours, paper), ("our design", "paper's K"), strict=True):
        for run, style in zip(runs_of(docs.get(file), "square-road-0.02m"), ("-", "--"), strict=False):
            zs, zus = np.asarray(run["absolute_positions"])
            ax.plot(run["t"], zs, color="tab:blue", linestyle=style, label=f"zs, {_label_point(run)}")
            ax.plot(run["t"], zus, color="tab:green", linestyle=style, label=f"zus, {_label_point(run)}")
            _switch(ax, run)
        runs = runs_of(docs.get(file), "square-road-0.02m")
        if runs:
            ax.plot(runs[0]["t"], runs[0]["omega"][0], color=ROAD, linewidth=1.0, label="road zr")
        ax.set(ylabel="position (m)", title=f"{title}: {who}")
        ax.legend(fontsize=6, ncol=3)
    fig.axes[-1].set_xlabel("time (s)  (open loop until the dotted line)")
    return fig


def _suspension_input(docs, ours: str, paper: str, title: str, low_res: bool):
    fig = _figure(1, low_res)
    ax = fig.axes[0]
    for file, colour, who in ((ours, OURS, "our design"), (paper, PAPER, "paper's K")):
        for run, style in zip(runs_of(docs.get(file), "square-road-0.02m"), ("-", "--"), strict=False):
            ax.plot(run["t"], run["u"][0], color=colour, linestyle=style, linewidth=0.9,
                    label=f"{who}, {_label_point(run)}")
            _switch(ax, run)
    for sign in (1, -1):
        ax.axhline(sign * SUSPENSION_LIMIT, color="tab:red", linewidth=0.8,
                   label="±39.2 N limit" if sign > 0 else None)
    ax.set(xlabel="time (s)", ylabel="Fc (N)", title=title)
    ax.legend(fontsize=7, ncol=2)
    return fig


def _chirp(docs, ours: str, paper: str, title: str, low_res: bool):
    fig = _figure(2, low_res)
    closed = runs_of(docs.get(ours), "chirp-1-10Hz-25s")
    opened = runs_of(docs.get(ours), "open-loop chirp-1-10Hz-25s", key="open_loop_runs")
    paper_runs = runs_of(docs.get(paper), "chirp-1-10Hz-25s")
    for row, (ax, name) in enumerate(zip(fig.axes, ("zs (body)", "zus (tire set)"), strict=True)):
        for runs, colour, label, width in ((opened, OPEN, "open loop", 1.0), (closed, OURS, "our design", 0.8),
                                           (paper_runs, PAPER, "paper's K", 0.8)):
            for run in runs[:1]:
                ax.plot(run["t"], np.asarray(run["absolute_positions"])[row], color=colour,
                        linewidth=width, label=label)
        ax.set(ylabel=f"{name} (m)")
        ax.legend(fontsize=7, loc="upper left")
    fig.axes[0].set_title(f"{title}: 2 mm chirp road, 1 -> 10 Hz, box centre")
    fig.axes[-1].set_xlabel("time (s)")
    return fig


def _upright(docs, low_res: bool):
    fig = _figure(2, low_res)
    for run in runs_of(docs.get("pendulum_upright_position.json"), "nonlinear-release-pi/4"):
        fig.axes[0].plot(run["t"], run["x"][0], label=_label_point(run))
        fig.axes[1].plot(run["t"], run["u"][0], label=_label_point(run))
    fig.axes[0].set(ylabel="phi (rad)", title="upright pendulum (+g/l), position feedback, nonlinear model")
    fig.axes[1].set(ylabel="tau (N m)", xlabel="time (s)")
    for ax in fig.axes:
        ax.legend(fontsize=7)
    return fig


def _mimo(docs, low_res: bool):
    fig = _figure(2, low_res)
    for ax, kind in zip(fig.axes, ("position", "velocity"), strict=True):
        runs = runs_of(docs.get(f"mimo_building_{kind}.json"), "resonant-ground-shaking")
        for run, style in zip(runs, ("-", "--", "-.", ":"), strict=False):
            x = np.asarray(run["x"])
            drift3 = x[2] - x[1]
            ax.plot(run["t"], x[0], color="tab:blue", linestyle=style, linewidth=0.8,
                    label=f"d1, {run['name'].split(' @ ')[-1]}")
            ax.plot(run["t"], drift3, color="tab:green", linestyle=style, linewidth=0.8)
        ax.plot([], [], color="tab:green", label="drift d3 - d2")
        ax.set(ylabel="m", title=f"3-storey building, {kind} feedback, 1 m/s² ground shaking at 2.1 Hz")
        ax.legend(fontsize=6, ncol=3)
    fig.axes[-1].set_xlabel("time (s)")
    return fig


def _specs(low_res: bool):
    pp, pv = "pendulum_position.json", "pendulum_velocity.json"
    ppa, pva = "pendulum_position_paper_gain.json", "pendulum_velocity_paper_gain.json"
    sp, sv = "quanser_suspension_position.json", "quanser_suspension_velocity.json"
    spa, sva = "quanser_suspension_position_paper_gain.json", "quanser_suspension_velocity_paper_gain.json"
    return {
        "fig07": ("fig07_pendulum_position_angle.png",
                  lambda d: _pendulum(d, pp, ppa, ("x", 0), "phi (rad)", "Fig. 7: angle, position feedback", low_res)),
        "fig08": ("fig08_pendulum_position_rate.png",
                  lambda d: _pendulum(d, pp, ppa, ("x", 1), "dphi (rad/s)", "Fig. 8: angular velocity, position feedback",
                                      low_res)),
        "fig09": ("fig09_pendulum_position_input.png",
                  lambda d: _pendulum(d, pp, ppa, ("u", 0), "tau (N m)", "Fig. 9: input, position feedback", low_res)),
        "fig10": ("fig10_pendulum_velocity_angle.png",
                  lambda d: _pendulum(d, pv, pva, ("x", 0), "phi (rad)", "Fig. 10: angle, velocity feedback", low_res)),
        "fig11": ("fig11_pendulum_velocity_rate.png",
                  lambda d: _pendulum(d, pv, pva, ("x", 1), "dphi (rad/s)", "Fig. 11: angular velocity, velocity feedback",
                                      low_res)),
        "fig12": ("fig12_pendulum_velocity_input.png",
                  lambda d: _pendulum(d, pv, pva, ("u", 0), "tau (N m)", "Fig. 12: input, velocity feedback", low_res)),
        "fig15": ("fig15_suspension_position_square.png",
                  lambda d: _suspension_positions(d, sp, spa, "Fig. 15 (position feedback)", low_res)),
        "fig16": ("fig16_suspension_position_input.png",
                  lambda d: _suspension_input(d, sp, spa, "Fig. 16: input, position feedback", low_res)),
        "fig17": ("fig17_suspension_velocity_square.png",
                  lambda d: _suspension_positions(d, sv, sva, "Fig. 17 (velocity feedback)", low_res)),
        "fig18": ("fig18_suspension_velocity_input.png",
                  lambda d: _suspension_input(d, sv, sva, "Fig. 18: input, velocity feedback", low_res)),
        "fig23": ("fig23_suspension_position_chirp.png",
                  lambda d: _chirp(d, sp, spa, "Fig. 23 (position feedback)", low_res)),
        "fig24": ("fig24_suspension_velocity_chirp.png",
                  lambda d: _chirp(d, sv, sva, "Fig. 24 (velocity feedback)", low_res)),
        "upright": ("extra_upright_pendulum.png", lambda d: _upright(d, low_res)),
        "mimo": ("extra_mimo_building.png", lambda d: _mimo(d, low_res)),
    }


def write_figures(docs: dict[str, dict[str, Any]], summary: dict[str, Any], out: Path) -> dict[str, str]:
    """Write every figure as PNG into ``out``; returns ``key -> file name``."""
    written = {}
    for key, (name, build) in _specs(bool(summary.get("low_res"))).items():
        fig = build(docs)
        fig.savefig(out / name)
        written[key] = name
    return written
