"""Plants given as matrices of expressions over named (interval) parameters.

Equation numbers refer to the paper in ``../shared/paper/``. With ``Phi`` interval parameters the polytope
has ``N = 2**Phi`` vertices (Eq. (3)), the corners of the parameter box in lexicographic order (first
parameter slowest, ``min`` before ``max``). An entry that is not affine in a parameter (``1/Ms``) makes the
physical family differ from the convex hull of the vertices; :attr:`ParametricForm.affine` records it so
that the checker and the report can say so.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._expr import Expression, ExpressionError, parse_entry
from .errors import DesignFileError
from .model import ParametricForm, PlantVertex

_AFFINE_POINTS = np.linspace(0.0, 1.0, 5)


def parse_parameters(raw: Mapping[str, Any], path: str = "$.plant.parameters"
                     ) -> tuple[dict[str, tuple[float, float]], list[tuple[str, str]]]:
    """``{name: value | {"min", "max"}}`` -> ``{name: (lo, hi)}`` and the problems found."""
    params: dict[str, tuple[float, float]] = {}
    problems: list[tuple[str, str]] = []
    for name, spec in raw.items():
        where = f"{path}.{name}"
        if name == "pi" or name in ("sqrt", "sin", "cos", "exp"):
            problems.append((where, f"'{name}' is reserved and cannot be a parameter name"))
            continue
        lo, hi = (spec["min"], spec["max"]) if isinstance(spec, dict) else (spec, spec)
        if not all(np.isfinite([lo, hi])):
            problems.append((where, "bounds must be finite numbers"))
        elif lo > hi:
            problems.append((where, f"interval has min > max ({lo} > {hi})"))
        else:
            params[name] = (float(lo), float(hi))
    return params, problems


def compile_matrix(raw: Any, names: set[str], path: str
                   ) -> tuple[list[list[Expression | float]] | None, list[tuple[str, str]]]:
    """Parse every entry of a matrix of numbers/expressions; ragged rows are reported."""
    problems: list[tuple[str, str]] = []
    if not isinstance(raw, list) or not all(isinstance(r, list) for r in raw):
        return None, [(path, "must be a list of rows")]
    widths = {len(r) for r in raw}
    if len(widths) > 1:
        return None, [(path, f"ragged matrix: rows have lengths {sorted(widths)}")]
    rows: list[list[Expression | float]] = []
    for i, row in enumerate(raw):
        out: list[Expression | float] = []
        for j, entry in enumerate(row):
            try:
                out.append(parse_entry(entry, names))
            except ExpressionError as exc:
                problems.append((f"{path}[{i}][{j}]", str(exc)))
                out.append(0.0)
        rows.append(out)
    return rows, problems


def _is_affine(rows: list[list[Expression | float]], params: dict[str, tuple[float, float]],
               name: str) -> bool:
    lo, hi = params[name]
    centre = {k: (a + b) / 2 for k, (a, b) in params.items()}
    env = dict(centre, **{name: lo + (hi - lo) * _AFFINE_POINTS})
    for row in rows:
        for entry in row:
            if isinstance(entry, float) or name not in entry.names_used:
                continue
            f = np.broadcast_to(np.asarray(entry.evaluate(env), dtype=float), _AFFINE_POINTS.shape)
            line = f[0] + (f[-1] - f[0]) * _AFFINE_POINTS
            if np.max(np.abs(f - line)) > 1e-10 * max(1.0, float(np.max(np.abs(f)))):
                return False
    return True


def build_parametric(params: dict[str, tuple[float, float]],
                     compiled: dict[str, list[list[Expression | float]]],
                     sources: dict[str, list[list[str]]],
                     shapes: dict[str, tuple[int, int]]) -> ParametricForm:
    """The :class:`ParametricForm` with per-parameter affinity recorded."""
    intervals = tuple(k for k, (lo, hi) in params.items() if hi > lo)
    affine = {k: all(_is_affine(rows, params, k) for rows in compiled.values()) for k in intervals}
    return ParametricForm(parameters=params, interval_names=intervals, sources=sources,
                          compiled=compiled, affine=affine, shapes=shapes)


def corner_vertices(form: ParametricForm, path: str = "$.plant") -> list[PlantVertex]:
    """Evaluate the plant at every corner of the parameter box (the polytope's vertices)."""
    out = []
    for corner in form.corners() or [{}]:
        try:
            out.append(form.evaluate(corner))
        except ExpressionError as exc:
            raise DesignFileError([(path, f"at parameters {corner}: {exc}")]) from None
    return out


def source_strings(raw: list[list[Any]]) -> list[list[str]]:
    """Entries as strings (numbers written with repr) for results.json ``parametric.expressions``."""
    return [[e if isinstance(e, str) else repr(float(e)) for e in row] for row in raw]
