"""Validation of simulation scenarios (the ``simulations`` list of a design file) and their disturbances.

Equation numbers refer to the paper cited in README.md. The scenarios
reproduce Section V: the pendulum, nonlinear model (55), released at pi/4; the Quanser suspension,
Eqs. (61)-(62), on a 0.02 m square road, open loop until 6 s, and on a 1 -> 10 Hz chirp over 25 s.
Every problem is reported as ``(json_path, message)``; nothing is raised here.

The scenario format belongs to the design core: :mod:`lmifb.design_file` validates the scenarios of a
design file with :func:`validate_scenarios`, and :mod:`lmifb.simulation` runs validated scenarios.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from typing import Any, TypeGuard

from ._expr import Expression, ExpressionError

MAX_BREAKPOINTS = 100_000

_KEYS: dict[str, tuple[frozenset[str], frozenset[str]]] = {
    # type: (required keys besides "type", optional keys)
    "none": (frozenset(), frozenset()),
    "square": (frozenset({"amplitude", "frequency"}), frozenset({"offset"})),
    "sine": (frozenset({"amplitude", "frequency"}), frozenset()),
    "chirp": (frozenset({"amplitude", "f0", "f1", "duration"}), frozenset()),
    "steps": (frozenset({"times", "values"}), frozenset()),
}


def is_number(value: Any) -> TypeGuard[int | float]:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _channel_problems(value: Any, p: int, path: str) -> list[tuple[str, str]]:
    if is_number(value):
        return []
    if isinstance(value, list) and len(value) == p and all(is_number(v) for v in value):
        return []
    return [(path, f"expected a finite number or a list of p = {p} finite numbers, got {value!r}")]


def _positive_problems(spec: Mapping[str, Any], key: str, path: str, *, strict: bool = True):
    value = spec[key]
    if not is_number(value) or value < 0 or (strict and value == 0):
        bound = "> 0" if strict else ">= 0"
        return [(f"{path}.{key}", f"must be a finite number {bound}, got {value!r}")]
    return []


def _steps_problems(spec: Mapping[str, Any], p: int, path: str) -> list[tuple[str, str]]:
    times, values = spec["times"], spec["values"]
    if not isinstance(times, list) or not all(is_number(t) and t >= 0 for t in times):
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

MAX_SAMPLES = 100_000
REQUIRED = ("name", "duration", "initial_state")
OPTIONAL = ("plant_parameters", "disturbance", "disturbance_is", "closed_loop_from", "saturation",
            "plant", "initialization", "samples")
CORNER_WORDS = ("vertices", "corners")


def model_names(n: int, m: int, p: int, parameter_names: Sequence[str]) -> frozenset[str]:
    """Names a nonlinear plant expression may use: ``x1..xn``, ``u1..um``, ``w1..wp``, parameters."""
    signals = [f"x{i}" for i in range(1, n + 1)] + [f"u{i}" for i in range(1, m + 1)]
    return frozenset(signals + [f"w{i}" for i in range(1, p + 1)] + list(parameter_names))


def _number_problems(value: Any, path: str, *, low: float, strict: bool) -> list[tuple[str, str]]:
    if not is_number(value) or value < low or (strict and value == low):
        bound = f"> {low:g}" if strict else f">= {low:g}"
        return [(path, f"must be a finite number {bound}, got {value!r}")]
    return []


def _parameter_problems(value: Any, path: str, names: Sequence[str],
                        box: Mapping[str, tuple[float, float]] | None,
                        vertex_count: int | None) -> list[tuple[str, str]]:
    if value in CORNER_WORDS:
        return []
    if isinstance(value, list):
        if not value or not all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in value):
            return [(path, "an index list must be a non-empty list of vertex indices >= 0")]
        if vertex_count is not None and max(value) >= vertex_count:
            return [(path, f"vertex index {max(value)} out of range (the plant has {vertex_count} vertices)")]
        return []
    if not isinstance(value, dict):
        return [(path, "must be an object {name: value}, 'vertices'/'corners', or a list of vertex indices")]
    problems = []
    for name, number in value.items():
        where = f"{path}.{name}"
        if name not in names:
            problems.append((where, f"unknown parameter (known: {', '.join(sorted(names)) or 'none'})"))
        elif not is_number(number):
            problems.append((where, f"must be a finite number, got {number!r}"))
        elif box is not None and name in box and not box[name][0] <= number <= box[name][1]:
            low, high = box[name]
            problems.append((where, f"{number:g} is outside the parameter box [{low:g}, {high:g}]"))
    return problems


def _plant_problems(value: Any, path: str, names: frozenset[str], n: int) -> list[tuple[str, str]]:
    if value == "linear":
        return []
    if not isinstance(value, list) or len(value) != n:
        return [(path, f"must be 'linear' or a list of n = {n} expression strings for x' (got {value!r})")]
    problems = []
    for i, source in enumerate(value):
        try:
            Expression(source, names)
        except ExpressionError as exc:
            problems.append((f"{path}[{i}]", f"{exc} (allowed names: x1..x{n}, u.., w.., parameters)"))
    return problems


def _choice_problems(scenario: Mapping[str, Any], key: str, allowed: Sequence[Any], path: str):
    if key in scenario and scenario[key] not in allowed:
        shown = ", ".join(repr(a) for a in allowed)
        return [(f"{path}.{key}", f"must be one of {shown}, got {scenario[key]!r}")]
    return []


def _scenario_problems(scenario: Any, path: str, *, n: int, m: int, p: int,
                       parameter_names: Sequence[str], context: Mapping[str, Any]):
    if not isinstance(scenario, dict):
        return [(path, "a scenario must be an object")]
    problems = [(f"{path}.{key}", f"unknown key (allowed: {', '.join(REQUIRED + OPTIONAL)})")
                for key in scenario if key not in REQUIRED + OPTIONAL]
    problems += [(f"{path}.{key}", "required") for key in REQUIRED if key not in scenario]
    if "name" in scenario and (not isinstance(scenario["name"], str) or not scenario["name"].strip()):
        problems.append((f"{path}.name", "must be a non-empty string"))
    duration = scenario.get("duration")
    if "duration" in scenario:
        problems += _number_problems(duration, f"{path}.duration", low=0.0, strict=True)
    state = scenario.get("initial_state")
    if "initial_state" in scenario and (not isinstance(state, list) or len(state) != n
                                        or not all(is_number(v) for v in state)):
        problems.append((f"{path}.initial_state", f"must be a list of n = {n} finite numbers, got {state!r}"))
    if "plant_parameters" in scenario:
        problems += _parameter_problems(scenario["plant_parameters"], f"{path}.plant_parameters",
                                        parameter_names, context.get("parameter_box"),
                                        context.get("vertex_count"))
    valid_duration = duration if is_number(duration) and duration > 0 else None
    if "disturbance" in scenario:
        problems += validate_disturbance(scenario["disturbance"], p=p, duration=valid_duration,
                                         path=f"{path}.disturbance")
    problems += _choice_problems(scenario, "disturbance_is", ("position", "w"), path)
    problems += _choice_problems(scenario, "initialization", ("paper", "zero"), path)
    problems += _choice_problems(scenario, "saturation", (True, False), path)
    problems += _option_problems(scenario, path, valid_duration, context)
    if "plant" in scenario:
        problems += _plant_problems(scenario["plant"], f"{path}.plant",
                                    model_names(n, m, p, parameter_names), n)
    return problems


def _option_problems(scenario: Mapping[str, Any], path: str, duration: float | None,
                     context: Mapping[str, Any]) -> list[tuple[str, str]]:
    problems = []
    if "closed_loop_from" in scenario:
        start = scenario["closed_loop_from"]
        problems += _number_problems(start, f"{path}.closed_loop_from", low=0.0, strict=False)
        if not problems and duration is not None and start >= duration:
            problems.append((f"{path}.closed_loop_from", f"must be before the end of the run ({duration:g} s)"))
    samples = scenario.get("samples", 2)
    if (not isinstance(samples, int) or isinstance(samples, bool) or not 2 <= samples <= MAX_SAMPLES):
        problems.append((f"{path}.samples", f"must be an integer in [2, {MAX_SAMPLES}], got {samples!r}"))
    if scenario.get("saturation") is True and context.get("has_u_max") is False:
        problems.append((f"{path}.saturation", "saturation needs design.limits.u_max, which is not given"))
    return problems


def validate_scenarios(raw: list, *, n: int, m: int, p: int, parameter_names: Collection[str],
                       path: str = "$.simulations",
                       parameter_box: Mapping[str, tuple[float, float]] | None = None,
                       vertex_count: int | None = None,
                       has_u_max: bool | None = None) -> list[tuple[str, str]]:
    """Every problem of a list of simulation scenarios, as ``(json_path, message)`` pairs.

    Parameters
    ----------
    raw : list
        The scenarios (plain JSON). Keys: ``name``, ``duration``, ``initial_state`` (required);
        ``plant_parameters``, ``disturbance``, ``disturbance_is``, ``closed_loop_from``, ``saturation``,
        ``plant``, ``initialization``, ``samples`` (optional). Unknown keys are errors.
    n, m, p : int
        Plant state, input and disturbance dimensions.
    parameter_names : collection of str
        Names of the plant parameters (empty for a vertex-only plant).
    path : str
        JSON path of ``raw``, used as prefix of every reported path.
    parameter_box : mapping, optional
        ``name -> (min, max)``; when given, parameter values must lie inside (fixed ones: min = max).
    vertex_count : int, optional
        Number of plant vertices; when given, vertex indices are range-checked.
    has_u_max : bool, optional
        Whether ``design.limits.u_max`` exists; when False, ``saturation: true`` is an error.

    Returns
    -------
    list of (str, str)
        Empty when every scenario is valid.
    """
    if not isinstance(raw, list):
        return [(path, "must be a list of scenario objects")]
    context = {"parameter_box": parameter_box, "vertex_count": vertex_count, "has_u_max": has_u_max}
    problems: list[tuple[str, str]] = []
    seen: set[str] = set()
    for k, scenario in enumerate(raw):
        where = f"{path}[{k}]"
        problems += _scenario_problems(scenario, where, n=n, m=m, p=p,
                                       parameter_names=list(parameter_names), context=context)
        name = scenario.get("name") if isinstance(scenario, dict) else None
        if not isinstance(name, str):
            continue
        if name in seen:
            problems.append((f"{where}.name", f"duplicate scenario name {name!r}"))
        seen.add(name)
    return problems
