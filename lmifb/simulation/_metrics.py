"""Time-response metrics of a simulated run (peak input, settling time, overshoot).

Equation numbers refer to the paper cited in README.md. Section V
reads these off Figs. 7-24: the pendulum "stabilizes in less than 4 seconds", the suspension input
"reaches a maximum value of approximately 14 N" against the +-39.2 N limit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

BAND = 0.02
SETTLED_TAIL = 0.1
MIN_INITIAL_DEVIATION = 0.05


def settling_time(t: np.ndarray, signal: np.ndarray, start: float) -> float | None:
    """Time after ``start`` from which ``signal`` stays in the 2 % band around its final value.

    The band is ``0.02 * max|signal - final|`` over ``t >= start``, with ``final`` the last sample. The
    signal counts as not settled (None) when it leaves the band during the last 10 % of the window,
    which is what a persistent (e.g. periodic) response does.

    Parameters
    ----------
    t : ndarray
        Sample times (increasing).
    signal : ndarray
        One state, same length as ``t``.
    start : float
        Switch-on time; the result is measured from it.
    """
    after = t >= start
    times, values = t[after], signal[after]
    deviation = np.abs(values - values[-1])
    peak = deviation.max()
    if peak == 0.0:
        return 0.0
    outside = np.nonzero(deviation > BAND * peak)[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if times[last] > times[-1] - SETTLED_TAIL * (times[-1] - times[0]):
        return None
    return float(times[last + 1] - start)


def overshoot(t: np.ndarray, signal: np.ndarray, start: float) -> float | None:
    r"""Overshoot past the final value as a fraction of the initial deviation.

    .. math:: \mathrm{OS} = \max\Big(0, \max_{t \ge t_0}
              \frac{-(y(t) - y_f)\,\mathrm{sign}(y(t_0) - y_f)}{|y(t_0) - y_f|}\Big)

    None when the response does not start from a deviation, i.e. ``|y(t0) - y_f|`` is below 5 % of
    the largest excursion ``max|y - y_f|`` (a disturbance-driven response has no meaningful overshoot).
    """
    after = t >= start
    values = signal[after]
    initial, final = values[0], values[-1]
    scale = abs(initial - final)
    if scale == 0.0 or scale < MIN_INITIAL_DEVIATION * np.abs(values - final).max():
        return None
    crossing = -(values - final) * np.sign(initial - final)
    return float(max(0.0, crossing.max()) / scale)


def run_metrics(t: np.ndarray, x: np.ndarray, u_command: np.ndarray, start: float, q: int,
                u_max: Sequence[float] | None) -> dict:
    """The ``metrics`` object of a run.

    Parameters
    ----------
    t : ndarray
        Sample times.
    x : ndarray
        Plant states (n x T) of the realized loop.
    u_command : ndarray
        Commanded input (m x T), before saturation.
    start : float
        Reference time of settling time and overshoot: the switch-on time, or the last disturbance
        jump after it (the response to the last excitation is what can settle).
    q : int
        Number of position states (first ``q`` rows of ``x``).
    u_max : sequence of float or None
        Actuator limits, per input.
    """
    peak = np.abs(u_command).max(axis=1) if u_command.size else np.zeros(u_command.shape[0])
    within = None if u_max is None else bool(np.all(peak <= np.asarray(u_max, dtype=float)))
    return {
        "peak_u": [float(v) for v in peak],
        "u_max": None if u_max is None else [float(v) for v in u_max],
        "peak_u_within_limit": within,
        "settling_time_s": [settling_time(t, row, start) for row in x],
        "overshoot": [overshoot(t, row, start) for row in x[:q]],
        "final_state_norm": float(np.linalg.norm(x[:, -1])),
    }
