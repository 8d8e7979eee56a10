"""Disturbance signals for closed-loop simulations (road profiles, chirps, steps).

Equation numbers refer to the paper in ``../shared/paper/`` (Implementations of Full State Feedback Robust
Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback). Section V
drives the Quanser suspension, Eqs. (61)-(62), with a 0.02 m square road and a 1 -> 10 Hz chirp over 25 s.

A signal is a vector of ``p`` channels. Scalars given for ``amplitude``/``offset``/step values apply to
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

MAX_BREAKPOINTS = 100_000

_KEYS: dict[str, tuple[frozenset[str], frozenset[str]]] = {
    # type: (required keys besides "type", optional keys)
    "none": (frozenset(), frozenset()),
    "square": (frozenset({"amplitude", "frequency"}), frozenset({"offset"})),
    "sine": (frozenset({"amplitude", "frequency"}), frozenset()),
    "chirp": (frozenset({"amplitude", "f0", "f1", "duration"}), frozenset()),
    "steps": (frozenset({"times", "values"}), frozenset()),
}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _channel_problems(value: Any, p: int, path: str) -> list[tuple[str, str]]:
    if _is_number(value):
        return []
    if isinstance(value, list) and len(value) == p and all(_is_number(v) for v in value):
        return []
    return [(path, f"expected a finite number or a list of p = {p} finite numbers, got {value!r}")]


def _positive_problems(spec: Mapping[str, Any], key: str, path: str, *, strict: bool = True):
    value = spec[key]
    if not _is_number(value) or value < 0 or (strict and value == 0):
        bound = "> 0" if strict else ">= 0"
        return [(f"{path}.{key}", f"must be a finite number {bound}, got {value!r}")]
    return []


def _steps_problems(spec: Mapping[str, Any], p: int, path: str) -> list[tuple[str, str]]:
    times, values = spec["times"], spec["values"]
    if not isinstance(times, list) or not all(_is_number(t) and t >= 0 for t in times):
        return [(f"{path}.times", "must be a list of finite numbers >= 0")]
    problems = []
    if any(b <= a for a, b in zip(times, times[1:], strict=False)):
        problems.append((f"{path}.times", "must be strictly increasing"))
    if not isinstance(values, list) or len(values) != len(times):
        return problems + [(f"{path}.values", f"must be a list with one entry per time ({len(times)})")]
    for k, value in enumerate(values):
        problems += _channel_problems(value, p, f"{path}.values[{k}]")
    return problems


def validate_disturbance(raw: Any, *, p: int, duration: float | None, path: str) -> list[tuple[str, str]]:
    """Every problem of a ``disturbance`` object as ``(json_path, message)``; empty when valid.

    Parameters
    ----------
    raw : Any
        The ``disturbance`` value of a scenario.
    p : int
        Number of disturbance channels of the plant.
    duration : float or None
        Simulated time span, used to bound the number of square-wave edges (None: not checked).
    path : str
        JSON path of ``raw``.
    """
    if not isinstance(raw, dict):
        return [(path, "must be an object with a 'type'")]
    kind = raw.get("type")
    if kind not in _KEYS:
        return [(f"{path}.type", f"unknown disturbance type {kind!r} (allowed: {', '.join(_KEYS)})")]
    if kind != "none" and p == 0:
        return [(f"{path}.type", f"the plant has no disturbance input (p = 0); only 'none' is allowed, not {kind!r}")]
    required, optional = _KEYS[kind]
    problems = [(f"{path}.{key}", f"unknown key for a {kind!r} disturbance")
                for key in sorted(set(raw) - required - optional - {"type"})]
    missing = sorted(required - set(raw))
    problems += [(f"{path}.{key}", f"required for a {kind!r} disturbance") for key in missing]
    if missing:
        return problems
    for key in ("amplitude", "offset"):
        if key in raw:
            problems += _channel_problems(raw[key], p, f"{path}.{key}")
    if kind in ("square", "sine"):
        problems += _positive_problems(raw, "frequency", path)
    if kind == "chirp":
        problems += _positive_problems(raw, "f0", path, strict=False)
        problems += _positive_problems(raw, "f1", path, strict=False)
        problems += _positive_problems(raw, "duration", path)
    if kind == "steps":
        problems += _steps_problems(raw, p, path)
    if (kind == "square" and not problems and duration is not None
            and 2.0 * raw["frequency"] * duration > MAX_BREAKPOINTS):
        problems.append((f"{path}.frequency", f"more than {MAX_BREAKPOINTS} square-wave edges in the run"))
    return problems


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
            return self.value
        constant = self.value(0.5 * (a + b))

        def segment_value(t: Any) -> np.ndarray:
            if np.ndim(t) == 0:
                return constant
            return np.repeat(constant[:, None], np.size(t), axis=1)

        return segment_value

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
