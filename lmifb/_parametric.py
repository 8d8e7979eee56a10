"""Plants given as matrices of expressions over named (interval) parameters.

Equation numbers refer to the paper in ``../shared/paper/``. This module parses the parameters and the
matrices and builds the :class:`~lmifb.model.ParametricForm`. With scope ``box`` (the default) the
polytope of Eq. (3) has ``N = 2**c`` vertices, the corners of the coordinate box of
:mod:`lmifb._affinity` (interval parameters, then lifted sub-expressions such as ``1/(Ms)``), in
lexicographic order (first coordinate slowest, ``min`` before ``max``); their convex hull contains every
physical plant of the parameter box. With scope ``polytope`` the vertices are the plants at the corners of
the physical box and a claim holds for their convex hull only.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._affinity import Atom, coordinates, lift_plant
from ._expr import MAX_MAGNITUDE, Expression, ExpressionError, parse_entry
from .errors import DesignFileError
from .model import DEFAULT_MAX_VERTICES, Coordinate, ParametricForm, PlantVertex, Scope

_PARAMETER_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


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
        if not _PARAMETER_NAME.fullmatch(name):
            problems.append((where, f"parameter name {name!r} must be a plain ASCII identifier "
                                    "(letters, digits, '_'; Python folds other characters, so "
                                    "another name could be read)"))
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


def kinematic_row_problems(compiled: Mapping[str, list[list[Expression | float]]],
                           intervals: Sequence[str], q: int) -> list[tuple[str, str]]:
    """Entries of rows ``0..q-1`` of A, B, H that use an interval parameter (issue 16.1).

    The realized controllers (Eqs. (21), (41)) are built from one ``S`` and one ``E``; if ``d' = S v + E w``
    varied over the box, the realized loop would differ from the designed one between the vertices.
    """
    problems = []
    for key in ("A", "B", "H"):
        for i, row in enumerate((compiled.get(key) or [])[:q]):
            for j, entry in enumerate(row):
                used = sorted(entry.names_used & set(intervals)) if isinstance(entry, Expression) else []
                if used:
                    which = (f"interval parameter '{used[0]}'" if len(used) == 1
                             else "interval parameters " + ", ".join(f"'{u}'" for u in used))
                    problems.append((f"$.plant.{key}[{i}][{j}]",
                                     f"depends on {which}; the kinematic rows d' = S v + E w must not depend "
                                     f"on interval parameters (the position-only / velocity-only realization "
                                     f"uses one S and E)"))
    return problems


def _check_vertex_limit(parameters: Sequence[str], atoms: Sequence[Atom], max_vertices: int) -> None:
    count = 2 ** (len(parameters) + len(atoms))
    if count <= max_vertices:
        return
    lifted = "; ".join(f"{a.expression} (first at {a.where})" for a in atoms) or "none"
    raise DesignFileError([("$.max_vertices", (
        f"the polytope would have 2**{len(parameters) + len(atoms)} = {count} vertices, above the limit "
        f"max_vertices = {max_vertices}; interval parameters: {', '.join(parameters) or 'none'}; "
        f"lifted coordinates: {lifted}"))])


def build_parametric(params: dict[str, tuple[float, float]],
                     compiled: dict[str, list[list[Expression | float]]],
                     sources: dict[str, list[list[str]]],
                     shapes: dict[str, tuple[int, int]], scope: Scope = Scope.BOX,
                     max_vertices: int = DEFAULT_MAX_VERTICES, positions: int | None = None) -> ParametricForm:
    """The :class:`ParametricForm`: the exact affinity analysis and, for scope ``box``, the lifting.

    Raises
    ------
    DesignFileError
        a kinematic row that depends on an interval parameter, more than ``max_vertices`` vertices, an
        atom without a finite enclosure over the box, a constant that cannot be evaluated.
    """
    intervals = tuple(k for k, (lo, hi) in params.items() if hi > lo)
    q = shapes["A"][0] // 2 if positions is None else int(positions)
    problems = kinematic_row_problems(compiled, intervals, q)
    if problems:
        raise DesignFileError(problems)
    lifting = lift_plant(compiled, intervals, {k: lo for k, (lo, hi) in params.items() if lo == hi})
    if scope is Scope.POLYTOPE:          # the corners of the physical box, no lifting
        _check_vertex_limit(intervals, (), max_vertices)
        coords, lifted = tuple(Coordinate(n, "parameter", n, *params[n], key=n) for n in intervals), {}
    else:
        _check_vertex_limit(lifting.parameters, lifting.atoms, max_vertices)
        coords, lifted = coordinates(lifting, params), lifting.entries
    return ParametricForm(parameters=params, interval_names=intervals, sources=sources, compiled=compiled,
                          shapes=shapes, scope=scope, coordinates=coords, lifted=lifted,
                          multi_affine=lifting.multi_affine)


def polytope_vertices(form: ParametricForm, path: str = "$.plant") -> list[PlantVertex]:
    """The polytope's vertices, in :meth:`ParametricForm.vertex_coordinates` order.

    Scope ``box``: the multi-affine (lifted) entries at the corners of the coordinate box. Scope
    ``polytope``: the plant at the corners of the physical box.
    """
    out = []
    if form.scope is Scope.POLYTOPE:
        for corner in form.corners() or [{}]:
            try:
                out.append(form.evaluate(corner))
            except ExpressionError as exc:
                raise DesignFileError([(path, f"at parameters {corner}: {exc}")]) from None
        return out
    for i, corner in enumerate(form.vertex_coordinates()):
        vertex = form.evaluate_lifted(corner)
        if not all(np.all(np.isfinite(m)) and np.all(np.abs(m) <= MAX_MAGNITUDE)
                   for m in vertex.as_dict().values()):
            raise DesignFileError([(path, f"vertex {i + 1} (coordinates {corner}) is not finite")])
        out.append(vertex)
    return out


def source_strings(raw: list[list[Any]]) -> list[list[str]]:
    """Entries as strings (numbers written with repr) for results.json ``parametric.expressions``."""
    return [[e if isinstance(e, str) else repr(float(e)) for e in row] for row in raw]
