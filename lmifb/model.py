"""Polytopic uncertain mechanical plants, Eqs. (1)-(4) and (17) of the paper.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

.. math::

    \\dot x = A(\\beta) x + B(\\beta) u + H(\\beta) w, \\qquad y = C(\\beta) x + D(\\beta) u + G(\\beta) w,

with :math:`(A, B, C, D, H, G)(\\beta) = \\sum_i \\beta_i (A, B, C, D, H, G)_i`, :math:`\\beta` on the unit
simplex. The state is mechanical: the first ``q`` entries are positions ``d``, the last ``q`` are
velocity-like states ``v`` with the kinematic relation :math:`\\dot d = S v + E w` (canonical: ``S = I``,
``E = 0``), i.e. ``A[:q,:q] = 0``, ``A[:q,q:] = S`` invertible, ``B[:q] = 0``, ``H[:q] = E`` at every vertex.
"""

from __future__ import annotations

import enum
import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ._expr import Expression
from .errors import AssumptionError, DesignFileError

MATRICES = ("A", "B", "H", "C", "D", "G")
DEFAULT_MAX_VERTICES = 256       # design.json "max_vertices" (allowed 1..MAX_VERTICES_LIMIT)
MAX_VERTICES_LIMIT = 4096


@dataclass(frozen=True, eq=False)
class PlantVertex:
    """One vertex ``(A_i, B_i, H_i, C_i, D_i, G_i)`` of the polytope, Eq. (3)."""

    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    C: np.ndarray
    D: np.ndarray
    G: np.ndarray

    def as_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in MATRICES}


class Scope(enum.Enum):
    """Which plants a claim is about (design.json ``"scope"``)."""

    BOX = "box"             # every physical plant of the parameter box (lifted polytope, issue 10)
    POLYTOPE = "polytope"   # only the convex hull of the plants at the corners of the box


@dataclass(frozen=True)
class Coordinate:
    """One coordinate of the polytope: an interval parameter or a lifted sub-expression (its range is a
    rigorous enclosure over the box, :mod:`lmifb._affinity`)."""

    name: str
    kind: str                      # "parameter" | "lifted"
    expression: str
    lo: float
    hi: float
    key: str = field(default="", repr=False, compare=False)   # the analysis' canonical key

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "expression": self.expression,
                "min": self.lo, "max": self.hi}


Entry = Callable[[Mapping[str, float]], float] | float


@dataclass(frozen=True, eq=False)
class ParametricForm:
    """The plant as expressions over named parameters; intervals span the physical parameter box.

    ``coordinates`` are the polytope's coordinates and ``lifted`` the entries as multi-affine functions of
    them (scope ``box``); with scope ``polytope`` the coordinates are the interval parameters and the
    vertices the plants at the corners of the box.
    """

    parameters: dict[str, tuple[float, float]]
    interval_names: tuple[str, ...]
    sources: dict[str, list[list[str]]]
    compiled: dict[str, list[list[Expression | float]]] = field(repr=False)
    shapes: dict[str, tuple[int, int]]
    scope: Scope = Scope.BOX
    coordinates: tuple[Coordinate, ...] = ()
    lifted: dict[str, list[list[Entry]]] = field(default_factory=dict, repr=False)
    multi_affine: bool = True

    @property
    def has_lifting(self) -> bool:
        """Whether some coordinate is a lifted sub-expression (the vertices are then not physical plants)."""
        return any(c.kind == "lifted" for c in self.coordinates)

    def evaluate(self, values: Mapping[str, float]) -> PlantVertex:
        """Plant matrices at one point of the parameter box (missing names take their nominal value)."""
        env = {k: (lo + hi) / 2 for k, (lo, hi) in self.parameters.items()}
        env.update(values)
        mats = {key: _evaluate_rows(self.compiled.get(key, []), env, self.shapes[key])
                for key in MATRICES}
        return PlantVertex(**mats)

    def corners(self) -> list[dict[str, float]]:
        """Interval corners of the physical box, lexicographic, first parameter slowest, min before max."""
        ends = [self.parameters[n] for n in self.interval_names]
        return [dict(zip(self.interval_names, c, strict=True)) for c in itertools.product(*ends)]

    def vertex_coordinates(self) -> list[dict[str, float]]:
        """Corners of the coordinate box, ``{name: value}``, in vertex order (first coordinate slowest)."""
        names = [c.name for c in self.coordinates]
        return [dict(zip(names, corner, strict=True))
                for corner in itertools.product(*[(c.lo, c.hi) for c in self.coordinates])]

    def evaluate_lifted(self, coordinates: Mapping[str, float]) -> PlantVertex:
        """Plant matrices of the multi-affine (lifted) form at one point of the coordinate box."""
        env = {c.key: coordinates[c.name] for c in self.coordinates}
        mats = {key: _evaluate_rows(self.lifted.get(key, []), env, self.shapes[key]) for key in MATRICES}
        return PlantVertex(**mats)


def _evaluate_rows(rows: list[list[Any]], env: Mapping[str, float], shape: tuple[int, int]) -> np.ndarray:
    out = np.zeros(shape)
    for i, row in enumerate(rows):
        for j, entry in enumerate(row):
            if isinstance(entry, float):
                out[i, j] = entry
            else:
                out[i, j] = float(entry.evaluate(env) if isinstance(entry, Expression) else entry(env))
    return out


@dataclass(frozen=True, eq=False)
class PolytopicPlant:
    """A polytopic mechanical plant with ``n = 2q`` states; build it with :func:`plant_from_vertices`,
    :func:`plant_from_expressions` or :func:`plant_from_statespace` so that it is validated."""

    vertices: tuple[PlantVertex, ...]
    q: int
    S: np.ndarray
    E: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    output_names: tuple[str, ...]
    parametric: ParametricForm | None = None
    # design.json plant.units: "states" / "inputs" / "disturbances" / "outputs" -> one unit per entry
    units: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    positions_inferred: bool = False   # q = n/2 because plant.positions was not given

    @property
    def n(self) -> int:
        return 2 * self.q

    @property
    def m(self) -> int:
        return self.vertices[0].B.shape[1]

    @property
    def p(self) -> int:
        return self.vertices[0].H.shape[1]

    @property
    def ny(self) -> int:
        return self.vertices[0].C.shape[0]

    @property
    def canonical(self) -> bool:
        return bool(np.array_equal(self.S, np.eye(self.q)) and not np.any(self.E))

    def at(self, beta: Sequence[float]) -> PlantVertex:
        """Plant at ``beta`` on the unit simplex, Eq. (3)."""
        weights = np.asarray(beta, dtype=float)
        if weights.shape != (len(self.vertices),) or np.any(weights < 0) or abs(weights.sum() - 1) > 1e-12:
            raise ValueError(f"beta must be a point of the unit simplex of dimension {len(self.vertices)}")
        return PlantVertex(**{k: cast(np.ndarray, sum(b * getattr(v, k)
                                                      for b, v in zip(weights, self.vertices, strict=True)))
                              for k in MATRICES})


def _as_matrix(value: Any, rows: int | None, cols: int | None, where: str) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim == 1 and rows is not None and cols == 1 and arr.size == rows:
        arr = arr.reshape(rows, 1)
    if arr.ndim != 2 and arr.size == 0 and rows is not None and cols is not None:
        arr = arr.reshape(rows, cols)
    if arr.ndim != 2:
        raise DesignFileError([(where, f"must be a 2-D matrix, got {arr.ndim}-D")])
    if (rows is not None and arr.shape[0] != rows) or (cols is not None and arr.shape[1] != cols):
        raise DesignFileError([(where, f"expected shape {rows}x{cols}, got {arr.shape[0]}x{arr.shape[1]}")])
    if not np.all(np.isfinite(arr)):
        raise DesignFileError([(where, "entries must be finite numbers")])
    return arr


def check_kinematics(vertices: Sequence[PlantVertex], q: int) -> tuple[np.ndarray, np.ndarray]:
    """Check ``d' = S v + E w`` at every vertex and return ``(S, E)``; raise :class:`AssumptionError`."""
    first = vertices[0]
    S, E = first.A[:q, q:].copy(), first.H[:q].copy()
    for i, v in enumerate(vertices):
        label = f"vertex {i + 1}"
        if np.any(v.A[:q, :q]):
            raise AssumptionError(f"kinematic structure: A[:q,:q] must be 0 (positions do not drive "
                                  f"position rates directly); {label} has A[:q,:q] != 0 with q = {q}")
        if np.any(v.B[:q]):
            raise AssumptionError(f"kinematic structure: B[:q] must be 0 (inputs act on forces, not on "
                                  f"position rates); {label} has B[:q] != 0 with q = {q}")
        if not np.array_equal(v.A[:q, q:], S):
            raise AssumptionError(f"kinematic structure: S = A[:q,q:] must be the same at every vertex; "
                                  f"{label} differs from vertex 1")
        if not np.array_equal(v.H[:q], E):
            raise AssumptionError(f"kinematic structure: E = H[:q] must be the same at every vertex; "
                                  f"{label} differs from vertex 1")
    smin = np.linalg.svd(S, compute_uv=False)[-1]
    if smin <= 1e-12 * max(1.0, float(np.linalg.norm(S, 2))):
        raise AssumptionError(f"kinematic structure: S = A[:q,q:] must be invertible (d' = S v + E w); "
                              f"its smallest singular value is {smin:.3g}")
    return S, E


def _names(given: Sequence[str] | None, prefix: str, count: int, where: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{prefix}{i + 1}" for i in range(count))
    if len(given) != count:
        raise DesignFileError([(where, f"expected {count} names, got {len(given)}")])
    return tuple(str(g) for g in given)


def plant_from_vertices(vertices: Sequence[Mapping[str, Any]], positions: int | None = None,
                        names: Mapping[str, Sequence[str]] | None = None,
                        parametric: ParametricForm | None = None,
                        units: Mapping[str, Sequence[str]] | None = None) -> PolytopicPlant:
    """Validated plant from explicit vertices ``{"A", "B", "H"?, "C"?, "D"?, "G"?}`` (numbers only).

    Missing ``H`` means no disturbance (``p = 0``); missing ``C`` means no performance output.
    ``positions`` is ``q`` (default ``n / 2``, recorded as ``positions_inferred``). ``units`` maps
    ``states``/``inputs``/``disturbances``/``outputs`` to one unit string per entry (each optional).
    """
    if not vertices:
        raise DesignFileError([("$.plant.vertices", "at least one vertex is required")])
    A0 = _as_matrix(vertices[0]["A"], None, None, "$.plant.vertices[0].A")
    n = A0.shape[0]
    if n == 0 or A0.shape != (n, n):
        raise DesignFileError([("$.plant.vertices[0].A", f"must be square and non-empty, got {A0.shape}")])
    q = n // 2 if positions is None else int(positions)
    if n % 2 or q * 2 != n:
        raise DesignFileError([("$.plant.positions", f"n = {n} states must be 2*positions (positions = {q})")])
    B0 = _as_matrix(vertices[0]["B"], n, None, "$.plant.vertices[0].B")
    m = B0.shape[1]
    h0, c0 = vertices[0].get("H"), vertices[0].get("C")
    p = 0 if h0 is None else _as_matrix(h0, n, None, "$.plant.vertices[0].H").shape[1]
    ny = 0 if c0 is None else _as_matrix(c0, None, n, "$.plant.vertices[0].C").shape[0]
    if m == 0:
        raise DesignFileError([("$.plant.B", "the plant needs at least one input (m >= 1)")])
    out = [_vertex(v, i, n, m, p, ny) for i, v in enumerate(vertices)]
    S, E = check_kinematics(out, q)
    names = names or {}
    return PolytopicPlant(
        vertices=tuple(out), q=q, S=S, E=E,
        state_names=_names(names.get("states"), "x", n, "$.plant.names.states"),
        input_names=_names(names.get("inputs"), "u", m, "$.plant.names.inputs"),
        disturbance_names=_names(names.get("disturbances"), "w", p, "$.plant.names.disturbances"),
        output_names=_names(names.get("outputs"), "y", ny, "$.output.names"),
        parametric=parametric, units=_units(units or {}, {"states": n, "inputs": m, "disturbances": p,
                                                           "outputs": ny}),
        positions_inferred=positions is None)


def _units(given: Mapping[str, Sequence[str]], counts: Mapping[str, int]) -> dict[str, tuple[str, ...]]:
    problems = [("$.output.units" if key == "outputs" else f"$.plant.units.{key}",
                 f"expected {counts[key]} units (one per entry), got {len(value)}")
                for key, value in given.items() if key in counts and len(value) != counts[key]]
    if problems:
        raise DesignFileError(problems)
    return {key: tuple(str(u) for u in value) for key, value in given.items() if key in counts}


def _vertex(v: Mapping[str, Any], i: int, n: int, m: int, p: int, ny: int) -> PlantVertex:
    w = f"$.plant.vertices[{i}]"
    get = lambda k, r, c: (_as_matrix(v[k], r, c, f"{w}.{k}") if v.get(k) is not None  # noqa: E731
                           else np.zeros((r, c)))
    if v.get("H") is None and p:
        raise DesignFileError([(f"{w}.H", "missing (vertex 1 has H)")])
    return PlantVertex(A=get("A", n, n), B=get("B", n, m), H=get("H", n, p), C=get("C", ny, n),
                       D=get("D", ny, m), G=get("G", ny, p))


def plant_from_statespace(systems: Sequence[Any], positions: int | None = None,
                          disturbance_columns: int = 0, output_rows: int | None = None) -> PolytopicPlant:
    """Plant from python-control ``StateSpace`` objects, one per vertex.

    The first ``m = ninputs - disturbance_columns`` inputs are controls, the rest disturbances ``w``;
    all outputs are performance outputs ``y`` (or the first ``output_rows``).
    """
    verts = []
    for sys in systems:
        A, Bfull, Cfull, Dfull = (np.asarray(getattr(sys, k), dtype=float) for k in "ABCD")
        m = Bfull.shape[1] - disturbance_columns
        rows = Cfull.shape[0] if output_rows is None else output_rows
        verts.append({"A": A, "B": Bfull[:, :m], "H": Bfull[:, m:],
                      "C": Cfull[:rows], "D": Dfull[:rows, :m], "G": Dfull[:rows, m:]})
    return plant_from_vertices(verts, positions=positions)
