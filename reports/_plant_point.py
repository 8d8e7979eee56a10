"""The plant at a parameter point (a simulation's ``plant_point``), from the stored vertices.

Equation numbers refer to the paper cited in the README. A parametric plant's entries are
multi-affine in its ``coordinates`` (``docs/results-format.md``, "Coordinates and the lifting"), and
vertex ``i`` is the plant at the corner ``vertex_coordinates[i]`` of the coordinate box; the plant at
a point is therefore the multilinear interpolation of the vertices at the point's coordinate values
(exact, not an approximation). The coordinate expressions (``1/(Ms)``, ``cos(th)``, ...) are evaluated
here with a small evaluator of their own (``+ - * / **``, ``sqrt sin cos exp``, ``pi``), never ``eval``.
"""

from __future__ import annotations

import ast
import math
import re
from typing import Any

import numpy as np

_FUNCTIONS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "exp": math.exp}
_BINARY = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b, ast.Mult: lambda a, b: a * b,
           ast.Div: lambda a, b: a / b, ast.Pow: lambda a, b: a ** b}
_VERTEX = re.compile(r"@ vertex (\d+)\b")


def evaluate(text: str, values: dict[str, float]) -> float:
    """The value of an expression string of the results format at the parameter ``values``.

    Raises
    ------
    ValueError
        For any syntax outside the format, or an unknown name.
    """
    return _node(ast.parse(text, mode="eval").body, values)


def _node(node: ast.AST, values: dict[str, float]) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id in values:
            return float(values[node.id])
        if node.id == "pi":
            return math.pi
        raise ValueError(f"unknown name {node.id!r}")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _node(node.operand, values)
        return -inner if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return float(_BINARY[type(node.op)](_node(node.left, values), _node(node.right, values)))
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS
            and len(node.args) == 1 and not node.keywords):
        return _FUNCTIONS[node.func.id](_node(node.args[0], values))
    raise ValueError(f"unsupported expression {ast.dump(node)}")


def _parameter_values(result: dict[str, Any], point: dict[str, Any]) -> dict[str, float]:
    """Every parameter's value at ``point`` (fixed parameters from the plant, interval ones from it)."""
    parametric = (result.get("plant") or {}).get("parametric") or {}
    values = {}
    for name, spec in (parametric.get("parameters") or {}).items():
        if name in point:
            values[name] = float(point[name])
        elif isinstance(spec, dict) and "value" in spec:
            values[name] = float(spec["value"])
    return values


def weights(result: dict[str, Any], point: dict[str, Any]) -> np.ndarray | None:
    """Convex weights of the vertices whose interpolation is the plant at ``point`` (None: unknown).

    ``{"vertex": i}`` (a plant given by its vertices) is vertex ``i``; otherwise the coordinates are
    evaluated at the point's parameters and interpolated multilinearly over the coordinate box.
    """
    vertices = (result.get("plant") or {}).get("vertices") or []
    if set(point) == {"vertex"}:
        index = int(point["vertex"])
        return np.eye(len(vertices))[index] if 0 <= index < len(vertices) else None
    parametric = (result.get("plant") or {}).get("parametric") or {}
    coordinates = parametric.get("coordinates") or []
    corners = parametric.get("vertex_coordinates") or []
    if not coordinates or len(corners) != len(vertices):
        return None
    values = _parameter_values(result, point)
    try:
        at = {c["name"]: evaluate(str(c["expression"]), values) for c in coordinates}
    except (ValueError, ZeroDivisionError, OverflowError, KeyError):
        return None
    out = np.ones(len(vertices))
    for c in coordinates:
        low, high = float(c["min"]), float(c["max"])
        s = 0.0 if high == low else (at[c["name"]] - low) / (high - low)
        for i, corner in enumerate(corners):
            out[i] *= s if float(corner[c["name"]]) == high and high != low else 1.0 - s
    return out


def vertex_index(result: dict[str, Any], point: dict[str, Any]) -> int | None:
    """The (0-based) vertex that ``point`` is, or None when it is not a vertex."""
    found = weights(result, point)
    if found is None:
        return None
    best = int(np.argmax(found))
    return best if abs(found[best] - 1.0) < 1e-9 else None


def plant_at(result: dict[str, Any], point: dict[str, Any]) -> dict[str, np.ndarray] | None:
    """``A, B, H`` of the plant at ``point`` (None when the point cannot be placed)."""
    found = weights(result, point)
    if found is None:
        return None
    plant = result["plant"]
    n, m, p = int(plant["n"]), int(plant["m"]), int(plant["p"])
    shapes = {"A": (n, n), "B": (n, m), "H": (n, p)}
    out = {}
    for key, shape in shapes.items():
        stack = [np.asarray(v[key], dtype=float).reshape(shape) if shape[0] * shape[1] else
                 np.zeros(shape) for v in plant["vertices"]]
        out[key] = np.einsum("k,kij->ij", found, np.stack(stack))
    return out


def display_name(result: dict[str, Any], run: dict[str, Any]) -> str:
    """A run's name with its vertex numbered from 1, as everywhere else in the report.

    The simulator names runs ``scenario @ vertex i``; the vertex number is re-derived from the run's
    ``plant_point`` (so it is right whichever base the name used) and written 1-based.
    """
    name = str(run.get("name", "?"))
    point = run.get("plant_point")
    if not _VERTEX.search(name) or not isinstance(point, dict):
        return name
    index = vertex_index(result, point)
    return name if index is None else _VERTEX.sub(f"@ vertex {index + 1}", name)
