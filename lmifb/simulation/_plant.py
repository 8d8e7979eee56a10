"""Plant models and controller data for simulations, read from the plain results document.

Equation numbers refer to the paper cited in README.md. A plant point
is either a physical parameter point (parametric plants: the matrix expressions are evaluated there,
e.g. Eq. (61) at a value of ``M_s``) or a point of the polytope, Eqs. (3)-(4) (vertex-only plants). The
nonlinear model option covers plants such as the pendulum, Eq. (55).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Any

import numpy as np

from lmifb.errors import DesignFileError
from lmifb.expressions import Expression, ExpressionError, compile_vector, parse_entry
from lmifb.scenarios import CORNER_WORDS, model_names
from lmifb.spec import Feedback

from ._integrator import ControllerData, PlantModel

LINEARITY_TOL = 1e-9


def _matrix(value: Any, rows: int, cols: int, path: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DesignFileError([(path, "must be a numeric matrix (list of rows)")]) from None
    if array.size != rows * cols or (array.ndim == 2 and array.shape != (rows, cols)):
        raise DesignFileError([(path, f"must be {rows} x {cols}, got shape {array.shape}")])
    return array.reshape(rows, cols)


def parameter_box(plant: Mapping[str, Any]) -> dict[str, tuple[float, float]] | None:
    """``name -> (min, max)`` of a parametric plant (fixed parameters: ``min = max = value``)."""
    parametric = plant.get("parametric")
    if not parametric:
        return None
    box = {}
    for name, spec in parametric["parameters"].items():
        low = spec.get("min", spec.get("value"))
        box[name] = (float(low), float(spec.get("max", low)))
    return box


def u_limits(result: Mapping[str, Any]) -> np.ndarray | None:
    """``design.limits.u_max`` as an array, or None."""
    limits = (result.get("design") or {}).get("limits") or {}
    return None if limits.get("u_max") is None else np.asarray(limits["u_max"], dtype=float)


def controller_data(result: Mapping[str, Any]) -> ControllerData:
    """Realized controller and design gain, shape-checked against the contract."""
    plant, ctrl = result["plant"], result["controller"]
    n, q, m, p = (int(plant[k]) for k in ("n", "q", "m", "p"))
    kind = Feedback(ctrl["kind"])
    nc = 0 if kind is Feedback.STATE else m
    nm = int(np.asarray(ctrl["Dc"], dtype=float).size // m) if m else 0
    base = n if kind is Feedback.STATE else q
    if nm - base not in (0, p) or (kind is Feedback.STATE and nm != n):
        raise DesignFileError([("$.controller.Dc", f"{nm} measurements do not fit a {kind.value} controller "
                                                   f"(expected {base} or {base + p})")])
    n_aug = n if kind is Feedback.STATE else n + m
    return ControllerData(
        kind=kind, Ac=_matrix(ctrl["Ac"], nc, nc, "$.controller.Ac"),
        Bc=_matrix(ctrl["Bc"], nc, nm, "$.controller.Bc"), Cc=_matrix(ctrl["Cc"], m, nc, "$.controller.Cc"),
        Dc=_matrix(ctrl["Dc"], m, nm, "$.controller.Dc"), K=_matrix(result["gain"]["K"], m, n_aug, "$.gain.K"),
        S=_matrix(plant["S"], q, q, "$.plant.S"), E=_matrix(plant["E"], q, p, "$.plant.E"),
        measured_disturbances=nm - base)


def _evaluate_matrices(parametric: Mapping[str, Any], env: Mapping[str, float], dims) -> dict:
    names = set(parametric["parameters"])
    out = {}
    for key, (rows, cols) in dims.items():
        table = parametric["expressions"].get(key)
        if table is None:             # an omitted block (no H, no output) is zero
            out[key] = np.zeros((rows, cols))
            continue
        entries = [[parse_entry(v, names) for v in row] for row in table] if rows else []
        values = [[e if isinstance(e, float) else float(e.evaluate(env)) for e in row] for row in entries]
        out[key] = _matrix(values, rows, cols, f"$.plant.parametric.expressions.{key}")
    return out


def _points(plant: Mapping[str, Any], selection: Any) -> list[dict[str, Any]]:
    """Selected plant points: ``{"label", "values", "env" | "beta"}``."""
    parametric, count = plant.get("parametric"), len(plant["vertices"])
    if parametric:
        box = parameter_box(plant) or {}
        centre = {k: 0.5 * (lo + hi) for k, (lo, hi) in box.items()}
        if selection in CORNER_WORDS or isinstance(selection, list):
            corners = parametric.get("vertex_parameters") or [   # lifted coordinates: the box's corners
                dict(zip(parametric["interval_parameters"], c, strict=True)) for c in
                itertools.product(*(box[n] for n in parametric["interval_parameters"]))]
            chosen = range(len(corners)) if selection in CORNER_WORDS else selection
            return [{"label": f"vertex {i}", "values": {**centre, **corners[i]}} for i in chosen]
        label = "box centre" if not selection else "parameters"
        return [{"label": label, "values": {**centre, **(selection or {})}}]
    if selection in CORNER_WORDS or isinstance(selection, list):
        chosen = range(count) if selection in CORNER_WORDS else selection
        return [{"label": f"vertex {i}", "values": {"vertex": i},
                 "beta": np.eye(count)[i]} for i in chosen]
    beta = np.full(count, 1.0 / count)
    return [{"label": "polytope centroid", "values": {"beta": beta.tolist()}, "beta": beta}]


def _linear_matrices(plant: Mapping[str, Any], point: Mapping[str, Any]) -> dict[str, np.ndarray]:
    n, m, p = (int(plant[k]) for k in ("n", "m", "p"))
    dims = {"A": (n, n), "B": (n, m), "H": (n, p)}
    if "beta" not in point:
        return _evaluate_matrices(plant["parametric"], point["values"], dims)
    out = {}
    for key, shape in dims.items():
        stack = [_matrix(v[key], *shape, f"$.plant.vertices[{i}].{key}") for i, v in enumerate(plant["vertices"])]
        out[key] = np.tensordot(point["beta"], np.asarray(stack), axes=1)
    return out


def _nonlinear_rhs(sources: list[str], dims: tuple[int, int, int], params: Mapping[str, float]):
    n, m, p = dims
    exprs = [Expression(s, model_names(n, m, p, list(params))) for s in sources]
    names = [f"x{i + 1}" for i in range(n)] + [f"u{i + 1}" for i in range(m)] + [f"w{i + 1}" for i in range(p)]
    # called once per step of the integrator: the expressions are compiled once, names read by position
    evaluate = compile_vector(exprs, [*params, *names])
    fixed = list(params.values())

    def rhs(x: np.ndarray, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.array(evaluate(fixed + np.concatenate([x, u, w]).tolist()))

    return rhs


def _constant_input_matrix(rhs, n: int, m: int, p: int, path: str) -> np.ndarray:
    """``H_s`` with ``f(x, u, w) = f(x, u, 0) + H_s w``, checked numerically at a few points."""
    rng = np.random.default_rng(0)
    columns = []
    for j in range(p):
        unit = np.eye(p)[j]
        probes = []
        for _ in range(3):
            x, u = rng.normal(size=n), rng.normal(size=m)
            base = rhs(x, u, np.zeros(p))
            probes += [rhs(x, u, unit) - base, 0.5 * (rhs(x, u, 2.0 * unit) - base)]
        spread = np.max(np.abs(np.asarray(probes) - probes[0]))
        if spread > LINEARITY_TOL * (1.0 + np.abs(probes[0]).max()):
            raise DesignFileError([(path, f"a position-type disturbance needs x' = f(x, u) + H w with a "
                                          f"constant H (to shift x~ = x - H omega), but w{j + 1} enters "
                                          f"the model nonlinearly or state-dependently; give the "
                                          f"disturbance as w (disturbance_is: 'w') instead")])
        columns.append(probes[0])
    return np.array(columns).T.reshape(n, p)


def _model(plant, point, scenario, position_mode, path) -> PlantModel:
    n, q, m, p = (int(plant[k]) for k in ("n", "q", "m", "p"))
    if scenario["plant"] == "linear":
        mats = _linear_matrices(plant, point)
        a, b, h = mats["A"], mats["B"], mats["H"]

        def rhs(x, u, w):
            return a @ x + b @ u + h @ w

        shift = h if position_mode else np.zeros((n, p))
        return PlantModel(n, q, m, p, rhs, shift, True)
    params = {k: v for k, v in point["values"].items() if k not in ("vertex", "beta")}
    try:
        rhs = _nonlinear_rhs(scenario["plant"], (n, m, p), params)
        rhs(np.zeros(n), np.zeros(m), np.zeros(p))
    except ExpressionError as exc:
        raise DesignFileError([(f"{path}.plant", f"at {point['label']}: {exc}")]) from None
    shift = np.zeros((n, p))
    if position_mode:
        shift = _constant_input_matrix(rhs, n, m, p, f"{path}.plant")
    return PlantModel(n, q, m, p, rhs, shift, False)


def plant_models(result: Mapping[str, Any], scenario: Mapping[str, Any], position_mode: bool,
                 path: str) -> list[tuple[dict[str, Any], PlantModel]]:
    """``(point, model)`` for every plant point the scenario selects (``plant_parameters``)."""
    plant = result["plant"]
    out = []
    for point in _points(plant, scenario["plant_parameters"]):
        model = _model(plant, point, scenario, position_mode, path)
        out.append(({"label": point["label"], "values": point["values"]}, model))
    return out
