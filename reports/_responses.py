"""Default time responses of the design closed loop, for designs that carry no simulation.

Equation numbers refer to the paper cited in the README. At vertex ``i`` the design closed loop is
``x_aug' = (A_aug,i - B_aug,i K) x_aug + H_aug,i w`` (Eq. (6); the augmented matrices of
``docs/results-format.md``, built by :mod:`reports._closed_loop`). Two responses are drawn at every
vertex, computed exactly on a uniform time grid (zero-order hold of a constant input is exact for a
step):

* initial condition: the first position ``d_1(0) = 1`` (its unit), every other state zero, the
  controller state at its default (position feedback: ``z(0) = 0``, so ``u(0) = -K2 S^-1 d(0)``,
  Eq. (28); velocity feedback: ``g(0) = 0``, so ``z(0) = K1 d(0)``, Fig. 5);
* disturbance step: ``w_1(t) = 1`` (its unit) from rest, when the plant has a disturbance.

The physical input is ``u`` = the last ``m`` augmented states (position feedback, ``x_tp = [x; u]``)
or ``-K x_aug`` (velocity and state feedback). This is rendering, not evidence; the loops are linear,
so every number scales with the size of the initial condition or of the step.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from reports import _closed_loop, _units, figures

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

_SAMPLES = 401
_MAX_ROWS = 3


def horizon(loops: list[dict[str, np.ndarray]]) -> float:
    """Duration (s) of the default responses: eight time constants of the slowest vertex pole.

    A loop with a pole in the closed right half-plane is shown for three time constants of its
    fastest pole only (long enough to see it diverge, short enough to stay finite).
    """
    eigs = [e for e in _closed_loop.vertex_eigenvalues(loops) if e.size]
    slowest = max((float(np.max(e.real)) for e in eigs), default=-1.0)
    if slowest >= 0.0:
        fastest = max(float(np.max(np.abs(e))) for e in eigs)
        return float(np.clip(3.0 / max(fastest, 1e-3), 0.05, 1e4))
    return float(np.clip(8.0 / max(-slowest, 1e-3), 0.05, 1e4))


def _transition(A: np.ndarray, H: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)``: ``x_{k+1} = Phi x_k + Gamma w`` for a constant ``w`` over one step."""
    import scipy.linalg

    n, p = A.shape[0], H.shape[1]
    block = np.zeros((n + p, n + p))
    block[:n, :n], block[:n, n:] = A * dt, H * dt
    E = scipy.linalg.expm(block)
    return E[:n, :n], E[:n, n:]


def _simulate(A: np.ndarray, H: np.ndarray, x0: np.ndarray, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """States (``n x len(t)``) of ``x' = A x + H w`` from ``x0`` with the constant input ``w``."""
    Phi, Gamma = _transition(A, H, float(t[1] - t[0]))
    drive = Gamma @ w
    out = np.empty((A.shape[0], t.size))
    out[:, 0] = x0
    for k in range(1, t.size):
        out[:, k] = Phi @ out[:, k - 1] + drive
    return out


def _input(result: dict[str, Any], x_aug: np.ndarray) -> np.ndarray:
    """The physical input ``u`` (``m x T``) along an augmented trajectory."""
    plant = result["plant"]
    n, m, n_aug = int(plant["n"]), int(plant["m"]), int(result["augmented"]["n"])
    if (result.get("augmented") or {}).get("kind") == "position":
        return x_aug[n:n + m]
    K = _closed_loop._matrix(result["gain"]["K"], m, n_aug)
    return -K @ x_aug


def initial_state(result: dict[str, Any]) -> np.ndarray:
    """Augmented initial state: ``d_1(0) = 1`` and the controller state at its default rule."""
    plant, gain = result["plant"], result.get("gain") or {}
    n, q, m = int(plant["n"]), int(plant["q"]), int(plant["m"])
    n_aug = int(result["augmented"]["n"])
    x0 = np.zeros(n_aug)
    x0[0] = 1.0
    d0 = x0[:q]
    kind = (result.get("augmented") or {}).get("kind")
    if kind == "position" and gain.get("K2") is not None:
        S = _closed_loop._matrix(plant["S"], q, q)
        x0[n:n + m] = -_closed_loop._matrix(gain["K2"], m, q) @ np.linalg.solve(S, d0)
    elif kind == "velocity" and gain.get("K1") is not None:
        x0[n:n + m] = _closed_loop._matrix(gain["K1"], m, q) @ d0
    return x0


def responses(result: dict[str, Any]) -> dict[str, Any]:
    """Initial-condition and disturbance-step responses at every vertex.

    Returns
    -------
    dict
        ``{"t", "initial": [x_aug per vertex], "step": [x_aug per vertex] or None,
        "u_initial", "u_step"}`` (arrays ``states x len(t)``).
    """
    loops = _closed_loop.closed_loops(result)
    t = np.linspace(0.0, horizon(loops), _SAMPLES)
    p = int(result["plant"]["p"])
    x0 = initial_state(result)
    initial = [_simulate(loop["A"], loop["H"], x0, np.zeros(p), t) for loop in loops]
    step = None
    if p > 0:
        w = np.zeros(p)
        w[0] = 1.0
        step = [_simulate(loop["A"], loop["H"], np.zeros_like(x0), w, t) for loop in loops]
    return {"t": t, "initial": initial, "step": step, "loops": loops,
            "u_initial": [_input(result, x) for x in initial],
            "u_step": None if step is None else [_input(result, x) for x in step]}


def _colour(i: int, count: int) -> str | None:
    return None if count <= 10 else "#23415e"


def _figure(t: np.ndarray, signals: list[tuple[str, list[np.ndarray], float | None]],
            title: str) -> Figure:
    """Stacked axes, one per signal, one curve per vertex; ``±u_max`` on an input's axes.

    ``signals`` holds ``(label, traces, limit)``; a limit far above the traces (less than a quarter
    used) is written on the axes instead of drawn, so that it does not flatten the curves.
    """
    fig, axes = figures.stacked_figure(len(signals), 1.45)
    count = len(signals[0][1])
    for ax, (label, traces, limit) in zip(axes, signals, strict=True):
        for i, trace in enumerate(traces):
            ax.plot(t, trace, lw=1.2, color=_colour(i, count),
                    label=f"vertex {i + 1}" if count <= 10 or i == 0 else None)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, color="#eeeeee", lw=0.5)
        if limit is None:
            continue
        peak = max((float(np.max(np.abs(trace))) for trace in traces), default=0.0)
        if peak >= 0.25 * limit:
            ax.axhline(limit, color="tab:red", lw=0.8, label="±u_max")
            ax.axhline(-limit, color="tab:red", lw=0.8)
            if ax is not axes[0]:
                figures.outside_legend(ax)
        else:
            ax.text(0.99, 0.94, f"±u_max = ±{limit:g} is off scale ({100 * peak / limit:.1f} % used)",
                    transform=ax.transAxes, ha="right", va="top", fontsize=7, color="tab:red")
    axes[-1].set_xlabel("time t (s)")
    axes[0].set_title(title, fontsize=9)
    figures.outside_legend(axes[0])
    return fig


def _u_max(result: dict[str, Any]) -> list[float]:
    limits = (result.get("design") or {}).get("limits") or {}
    return [float(v) for v in limits.get("u_max") or []]


def _peaks(u: list[np.ndarray]) -> list[float]:
    """Largest ``|u|`` over time and inputs, per vertex."""
    return [float(np.max(np.abs(trace))) if trace.size else 0.0 for trace in u]


def _limit(u_max: list[float], j: int) -> float | None:
    return u_max[j] if j < len(u_max) else None


def default_response_figures(result: dict[str, Any]) -> list[tuple[str, Figure]]:
    """Caption and figure of the default initial-condition and disturbance-step responses."""
    plant = result["plant"]
    n, q, m, p, ny = (int(plant[k]) for k in ("n", "q", "m", "p", "ny"))
    if n == 0 or not (result.get("augmented") or {}).get("vertices"):
        return []
    data = responses(result)
    t, u_max = data["t"], _u_max(result)
    states = _units.labels(result, "states", n, "x")
    inputs = [f"input {label}" for label in _units.labels(result, "inputs", m, "u")]
    first = _units.names(result, "states", n, "x")[0]
    first_unit = _units.units(result, "states", n)[0]
    one = f"1 {first_unit}" if first_unit else "1"
    signals: list[tuple[str, list[np.ndarray], float | None]] = [
        (states[j], [x[j] for x in data["initial"]], None) for j in range(min(q, _MAX_ROWS))]
    signals += [(inputs[j], [u[j] for u in data["u_initial"]], _limit(u_max, j)) for j in range(min(m, 2))]
    found = [(_initial_caption(f"{first}(0) = {one}", _peaks(data["u_initial"]), u_max, first_unit),
              _figure(t, signals, f"Initial condition {first}(0) = {one}, design closed loop"))]
    if data["step"] is not None:
        disturbance = _units.names(result, "disturbances", p, "w")[0]
        unit = _units.units(result, "disturbances", p)[0]
        step = f"{disturbance} = {'1 ' + unit if unit else '1'}"
        if ny > 0:
            outputs = _units.labels(result, "outputs", ny, "y")
            loops = data["loops"]
            signals = [(outputs[j], [loops[i]["C"][j] @ x + loops[i]["G"][j, 0]
                                     for i, x in enumerate(data["step"])], None)
                       for j in range(min(ny, _MAX_ROWS))]
        else:
            signals = [(states[j], [x[j] for x in data["step"]], None) for j in range(min(q, _MAX_ROWS))]
        signals += [(inputs[j], [u[j] for u in data["u_step"]], _limit(u_max, j)) for j in range(min(m, 2))]
        found.append((_step_caption(step, _peaks(data["u_step"]), u_max, ny > 0, unit),
                      _figure(t, signals, f"Disturbance step {step} from rest")))
    return found


def _scale_words(peaks: list[float], u_max: list[float], what: str, unit: str | None) -> str:
    """Peak ``|u|`` (all inputs) per vertex and, with limits, how large ``what`` may be."""
    text = "largest |u| " + ", ".join(f"{p:.4g} (vertex {i + 1})" for i, p in enumerate(peaks))
    worst = max(peaks, default=0.0)
    if u_max and worst > 0:
        scale = f"{min(u_max) / worst:.4g}{' ' + unit if unit else ''}"
        text += (f"; the loop is linear, so |u| ≤ min u_max = {min(u_max):g} holds for {what} up to "
                 f"{scale}")
    return text


def _initial_caption(start: str, peaks: list[float], u_max: list[float], unit: str | None) -> str:
    first = start.split("(0)")[0]
    return (f"Default initial-condition response of the design closed loop at every vertex (no "
            f"simulation run to draw): {start}, every other plant state 0, the controller state at "
            f"its default (z(0) = 0 for position feedback, g(0) = 0 for velocity feedback). Computed "
            f"in the report from the stored matrices (exact discretization). "
            f"{_scale_words(peaks, u_max, 'an initial ' + first, unit)}.")


def _step_caption(step: str, peaks: list[float], u_max: list[float], outputs: bool,
                  unit: str | None) -> str:
    shown = "performance outputs y" if outputs else "positions"
    name = step.split(" = ")[0]
    return (f"Default disturbance-step response of the design closed loop at every vertex: "
            f"{step} for t ≥ 0 from rest; {shown} and inputs. "
            f"{_scale_words(peaks, u_max, 'a step of ' + name, unit)}.")
