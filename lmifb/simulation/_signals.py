"""Disturbance signals for closed-loop simulations (road profiles, chirps, steps).

Equation numbers refer to the paper cited in README.md. Section V
drives the Quanser suspension, Eqs. (61)-(62), with a 0.02 m square road and a 1 -> 10 Hz chirp over 25 s.

A signal is a vector of ``p`` channels; a ``disturbance`` object is validated by
:func:`lmifb.scenarios.validate_disturbance` before it gets here. Scalars given for ``amplitude``/``offset``/step values apply to
every channel; a list gives one value per channel. Signals with jumps (``square``, ``steps``) expose their
jump times as :meth:`Signal.breakpoints` so the integrator can put them on segment boundaries; between two
breakpoints such a signal is constant and :meth:`Signal.on_segment` returns that constant.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np


def _vector(value: Any, p: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (p,)).copy()


@dataclass(frozen=True)
class Signal:
    r"""A validated disturbance signal with ``p`` channels.

    Definitions, per channel, with amplitude ``a`` and offset ``c``:

    .. math::

        \text{square: } c + a \text{ for } \mathrm{frac}(f t) < \tfrac12, \; c - a \text{ otherwise};
        \quad \text{sine: } a \sin(2\pi f t);
        \quad \text{chirp: } a \sin\phi(t),\;
        \phi(t) = 2\pi\Big(f_0 t + \frac{(f_1 - f_0)\, t^2}{2T}\Big) \ (t \le T).

    After ``T`` the chirp keeps frequency ``f1`` with a continuous phase. ``steps`` is 0 before
    ``times[0]`` and ``values[k]`` from ``times[k]`` on (right-continuous).
    """

    kind: str
    p: int
    spec: Mapping[str, Any]

    @classmethod
    def from_json(cls, raw: Mapping[str, Any] | None, p: int) -> Signal:
        """Build from a validated ``disturbance`` object (None means no disturbance)."""
        raw = raw or {"type": "none"}
        return cls(kind=raw["type"], p=p, spec=dict(raw))

    @property
    def piecewise_constant(self) -> bool:
        """True when the signal is constant between breakpoints."""
        return self.kind in ("none", "square", "steps")

    def breakpoints(self, duration: float) -> list[float]:
        """Jump times strictly inside ``(0, duration)``."""
        if self.kind == "square":
            half = 0.5 / float(self.spec["frequency"])
            count = int(math.floor(duration / half))
            return [k * half for k in range(1, count + 1) if k * half < duration]
        if self.kind == "steps":
            return [float(t) for t in self.spec["times"] if 0.0 < t < duration]
        return []

    def value(self, t: Any) -> np.ndarray:
        """Signal at time(s) ``t``: shape ``(p,)`` for a scalar, ``(p, len(t))`` for an array."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        out = self._evaluate(times)
        return out[:, 0] if np.ndim(t) == 0 else out

    def on_segment(self, a: float, b: float) -> Callable[[Any], np.ndarray]:
        """The signal restricted to ``[a, b]``; jumps are taken from the segment's interior."""
        if not self.piecewise_constant:
            return self._smooth()
        constant = self.value(0.5 * (a + b))

        def segment_value(t: Any) -> np.ndarray:
            if np.ndim(t) == 0:
                return constant
            return np.repeat(constant[:, None], np.size(t), axis=1)

        return segment_value

    def waveform(self) -> tuple[np.ndarray, Callable[[float], float]] | None:
        """``(amplitude, s)`` with ``value(t) = amplitude * s(t)`` for one time ``t``, ``s`` a plain
        float function (sine and chirp; None for the others): a linear loop's right-hand side then
        needs one product with ``G @ amplitude``, formed once."""
        if self.kind not in ("sine", "chirp"):
            return None
        amplitude = _vector(self.spec["amplitude"], self.p)
        sin = math.sin
        if self.kind == "sine":
            omega = 2.0 * math.pi * float(self.spec["frequency"])

            def wave(t: float) -> float:
                return sin(omega * t)
        else:
            f0, f1, span = (float(self.spec[k]) for k in ("f0", "f1", "duration"))
            two_pi = 2.0 * math.pi

            def wave(t: float) -> float:     # as _chirp_phase, for one time
                inside = t if t < span else span
                late = t - span if t > span else 0.0
                return sin(two_pi * (f0 * inside + 0.5 * (f1 - f0) * inside * inside / span + f1 * late))
        return amplitude, wave

    def _smooth(self) -> Callable[[Any], np.ndarray]:
        """:meth:`value` with a scalar fast path (an ODE solver asks for one time at a time, tens of
        thousands of times per run); arrays of times go through :meth:`value` itself."""
        form = self.waveform()
        if form is None:
            return self.value
        amplitude, wave = form
        value = self.value

        def smooth_value(t: Any) -> np.ndarray:
            if isinstance(t, float):
                return amplitude * wave(t)
            return value(t)

        return smooth_value

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        p, spec = self.p, self.spec
        if self.kind == "none":
            return np.zeros((p, t.size))
        if self.kind == "steps":
            return self._steps(t)
        amplitude = _vector(spec["amplitude"], p)[:, None]
        if self.kind == "square":
            offset = _vector(spec.get("offset", 0.0), p)[:, None]
            sign = np.where(np.mod(t * float(spec["frequency"]), 1.0) < 0.5, 1.0, -1.0)
            return offset + amplitude * sign[None, :]
        if self.kind == "sine":
            return amplitude * np.sin(2.0 * math.pi * float(spec["frequency"]) * t)[None, :]
        return amplitude * np.sin(self._chirp_phase(t))[None, :]

    def _chirp_phase(self, t: np.ndarray) -> np.ndarray:
        f0, f1, span = (float(self.spec[k]) for k in ("f0", "f1", "duration"))
        inside = np.minimum(t, span)
        phase = 2.0 * math.pi * (f0 * inside + 0.5 * (f1 - f0) * inside**2 / span)
        return phase + 2.0 * math.pi * f1 * np.maximum(t - span, 0.0)

    def _steps(self, t: np.ndarray) -> np.ndarray:
        times = np.asarray(self.spec["times"], dtype=float)
        table = np.vstack([np.zeros(self.p)] + [_vector(v, self.p) for v in self.spec["values"]])
        index = np.searchsorted(times, t, side="right")
        return table[index].T
