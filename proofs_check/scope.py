"""The set every claim is proved for, derived by the checker itself from the plant's expressions.

A certificate is a sentence with a set. This module decides the set and the polytope that covers it,
trusting no flag of the results document (``multi_affine``, ``affine``, stored vertices, stored
coordinates are never read for the proof):

* **box** (the default when the plant is given by expressions over interval parameters): every plant
  of the physical parameter box. The expressions of A, B, H, C, D, G are analysed exactly
  (:mod:`proofs_check._lifting`); what is not multi-affine is lifted into new coordinates with
  rigorous interval enclosures; the plants at the corners of the coordinate box are enclosed entrywise
  by intervals (midpoint ``vertices`` and ``radii``). Every physical plant lies in the convex hull of
  plants within those intervals, so an LMI proved robustly at every corner interval (the forming-error
  bound of :mod:`proofs_check.lmi` starts from the radii) holds for every plant of the box.
* **polytope** (the design asked for ``"scope": "polytope"``): the convex hull of the plants at the
  corners of the parameter box, no lifting; the statement says whether that covers the box.
* **vertices** (a plant given by explicit vertices, or a results document without expressions): the
  convex hull of the stored vertices.

The kinematic rows ``d' = S v + E w`` (rows ``0..q-1`` of A, B, H) must not depend on an interval
parameter: the realized controller is built from one S and E (check ``scope.kinematics``).
With a design document (:func:`derive_scope` ``design=``), the expressions come from the design itself
and ``scope.binding`` checks that the results document was made from it (sha256 of the canonical
design, feedback, region).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._check import Check
from ._data import ResultData, Vertex, same_number
from ._expr import ExpressionError, parse_expression
from ._interval import Interval, IntervalError
from ._lifting import Lifter, coordinates_used, enclose, evaluate_tree, names_used

MAX_VERTICES = 4096
MATRICES = ("A", "B", "H", "C", "D", "G")


class ScopeError(ValueError):
    """The scope cannot be derived or enclosed (pole in the box, too many vertices, bad expression)."""


@dataclass(frozen=True)
class Coordinate:
    name: str
    kind: str          # "parameter" | "lifted"
    text: str
    lo: float
    hi: float

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "expression": self.text,
                "min": self.lo, "max": self.hi}


@dataclass(frozen=True)
class Scope:
    kind: str                                  # "box" | "polytope" | "vertices"
    statement: str
    vertices: tuple[Vertex, ...]
    radii: tuple[Vertex, ...] | None
    coordinates: tuple[Coordinate, ...] = ()
    parameters: tuple[tuple[str, float, float], ...] = ()
    checks: tuple[Check, ...] = ()


def canonical_sha256(doc: Any) -> str:
    """sha256 of the canonical JSON text of a design document (sorted keys, no spaces)."""
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _entry_text(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ScopeError(f"matrix entry {value!r} is neither a number nor an expression")
    if isinstance(value, int) and abs(value) < 2 ** 53:
        return str(value)          # an integer is exact (a float's repr would read as a decimal)
    return value if isinstance(value, str) else repr(float(value))


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_RESERVED = {"pi", "sqrt", "sin", "cos", "exp"}


def _exact_number(x: Any) -> float:
    """``x`` as a float, except an integer below 2^53, kept (it is exact; mypy: an int is a float)."""
    return x if isinstance(x, int) and not isinstance(x, bool) and abs(x) < 2 ** 53 else float(x)


def _parameters_from(raw: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """Parameter bounds; names must be plain ASCII identifiers (Python's parser folds identifiers
    with NFKC, so a name such as a fullwidth 'p' would silently read another parameter)."""
    out = {}
    for name, spec in raw.items():
        if not isinstance(name, str) or not _NAME.fullmatch(name) or name in _RESERVED:
            raise ScopeError(f"parameter name {name!r} is not a plain ASCII identifier (or is reserved)")
        if isinstance(spec, Mapping):
            lo, hi = (spec["value"], spec["value"]) if "value" in spec else (spec["min"], spec["max"])
        else:
            lo = hi = spec
        if not (math.isfinite(float(lo)) and math.isfinite(float(hi))) or float(lo) > float(hi):
            raise ScopeError(f"parameter {name!r}: bounds [{lo}, {hi}] are not a finite interval")
        # an integer bound is kept as such: Interval.decimal reads it exactly (a float is widened)
        out[str(name)] = (_exact_number(lo), _exact_number(hi))
    return out


def expression_source(data: ResultData
                      ) -> tuple[dict[str, tuple[float, float]], dict[str, list[list[str]]]] | None:
    """``(parameter bounds, expression matrices)`` of the results document, or ``None`` without
    expressions (for the box samplers; the proof goes through :func:`derive_scope`)."""
    try:
        return _source(data, None)
    except ScopeError:
        return None


def _source(data: ResultData, design: Mapping[str, Any] | None
            ) -> tuple[dict[str, tuple[float, float]], dict[str, list[list[str]]]] | None:
    """Parameters and expression matrices, from the design document if given, else the results."""
    stored = data.parametric or {}
    if design is None:
        if not stored.get("expressions"):
            return None
        return _parameters_from(stored.get("parameters") or {}), dict(stored["expressions"])
    plant, output = design.get("plant") or {}, design.get("output") or {}
    if "vertices" in plant:
        return None
    exprs = {k: [[_entry_text(e) for e in row] for row in (plant if k in "ABH" else output)[k]]
             for k in MATRICES if k in (plant if k in "ABH" else output)}
    for k, (r, c) in _shapes(data).items():   # an omitted block is zero (the design's semantics)
        exprs.setdefault(k, [["0"] * c for _ in range(r)])
    return _parameters_from(plant.get("parameters") or {}), exprs


def _box_env(params: dict[str, tuple[float, float]]) -> dict[str, Interval]:
    """Interval parameters widened one ulp outward, fixed ones as decimal points (the design's
    numbers are decimal text; the real they name is within half an ulp of the binary64 value)."""
    env = {}
    for name, (lo, hi) in params.items():
        # the hull of both bounds, also when they are equal as numbers: an exact integer 1 and the
        # decimal 1.0000000000000001 (binary64 1.0) are not the same bound
        env[name] = Interval(Interval.decimal(lo).lo, Interval.decimal(hi).hi)
    return env


def _check(cid: str, title: str, ok: bool | None, evidence: dict) -> Check:
    margin = math.inf if ok else (math.nan if ok is None else -math.inf)
    return Check.from_margin(cid, "scope", title, margin, 0.0, evidence)


def _kinematics(exprs: dict[str, list[list[str]]], q: int, intervals: set[str]) -> Check:
    bad = []
    for key in ("A", "B", "H"):
        for i, row in enumerate(exprs.get(key, [])[:q]):
            for j, text in enumerate(row):
                used = names_used(parse_expression(text)) & intervals
                if used:
                    bad.append(f"{key}[{i}][{j}] = {text!r} depends on {sorted(used)}")
    return _check("scope.kinematics", "kinematic rows d' = S v + E w do not depend on interval "
                  "parameters (the realized controller uses one S and E)", not bad,
                  {"offending_entries": bad[:20]})


def _transform_all(lifter: Lifter, exprs: dict[str, list[list[str]]]) -> dict[str, list[list[tuple]]]:
    out = {}
    for key in MATRICES:
        rows = []
        for i, row in enumerate(exprs.get(key, [])):
            try:
                rows.append([lifter.transform(str(t))[0] for t in row])
            except (ExpressionError, IntervalError) as exc:
                raise ScopeError(f"{key}[{i}]: {exc}") from None
        out[key] = rows
    return out


def _coordinates(lifter: Lifter, trees: dict[str, list[list[tuple]]],
                 env: dict[str, Interval]) -> list[Coordinate]:
    used: set[str] = set()
    for rows in trees.values():
        for row in rows:
            for t in row:
                coordinates_used(t, used)
    coords = [Coordinate(p, "parameter", p, env[p].lo, env[p].hi) for p in lifter.interval_names
              if p in used]
    coords += [Coordinate(a.name, "lifted", a.text, a.enclosure.lo, a.enclosure.hi)
               for a in lifter.atoms.values() if a.name in used]
    return coords


def _corner_plants(trees: dict[str, list[list[tuple]]], coords: list[Coordinate],
                   shapes: dict[str, tuple[int, int]]) -> tuple[list[Vertex], list[Vertex]]:
    if 2 ** len(coords) > MAX_VERTICES:
        raise ScopeError(f"{2 ** len(coords)} vertices over the coordinates "
                         f"{[c.text for c in coords]} exceed the limit {MAX_VERTICES}")
    mids, rads = [], []
    for corner in itertools.product(*[(c.lo, c.hi) for c in coords]):
        values = {c.name: Interval.point(x) for c, x in zip(coords, corner, strict=True)}
        mid, rad = {}, {}
        for key in MATRICES:
            m, r = np.zeros(shapes[key]), np.zeros(shapes[key])
            for i, row in enumerate(trees[key]):
                for j, t in enumerate(row):
                    value = evaluate_tree(t, values)
                    m[i, j], r[i, j] = value.mid, value.radius
            mid[key], rad[key] = m, r
        mids.append(Vertex(**mid))
        rads.append(Vertex(**rad))
    return mids, rads


def _box_corner_plants(exprs, params, env, shapes) -> tuple[list[Vertex], list[Vertex]]:
    """Plants at the corners of the physical box, entrywise enclosed (scope 'polytope')."""
    names = [p for p, (lo, hi) in params.items() if hi > lo]
    if 2 ** len(names) > MAX_VERTICES:
        raise ScopeError(f"{2 ** len(names)} corners exceed the limit {MAX_VERTICES}")
    mids, rads = [], []
    # the corners of the box the bounds spell, widened outward to binary64 (as the box scope's env):
    # the upper bound 4503599627370496.4 reads as 2^52, and a hull of corners taken there would miss
    # the plants between 2^52 and the stated bound
    for corner in itertools.product(*[(env[p].lo, env[p].hi) for p in names]):
        point = dict(env, **{p: Interval.point(x) for p, x in zip(names, corner, strict=True)})
        mid, rad = {}, {}
        for key in MATRICES:
            m, r = np.zeros(shapes[key]), np.zeros(shapes[key])
            for i, row in enumerate(exprs.get(key, [])):
                for j, text in enumerate(row):
                    value = enclose(parse_expression(str(text)), point)
                    m[i, j], r[i, j] = value.mid, value.radius
            mid[key], rad[key] = m, r
        mids.append(Vertex(**mid))
        rads.append(Vertex(**rad))
    return mids, rads


def _shapes(data: ResultData) -> dict[str, tuple[int, int]]:
    return {"A": (data.n, data.n), "B": (data.n, data.m), "H": (data.n, data.p),
            "C": (data.ny, data.n), "D": (data.ny, data.m), "G": (data.ny, data.p)}


def _check_shapes(exprs: dict[str, list[list[str]]], shapes: dict[str, tuple[int, int]]) -> None:
    for key, (r, c) in shapes.items():
        rows = exprs.get(key, [])
        if not isinstance(rows, list) or not all(isinstance(row, list) for row in rows):
            raise ScopeError(f"expression matrix {key} is not a list of rows")
        if r == 0 or c == 0:
            if any(row for row in rows):
                raise ScopeError(f"expression matrix {key} has entries but the stored shape is {r}x{c}")
            exprs[key] = [[] for _ in range(r)]
        elif len(rows) != r or any(len(row) != c for row in rows):
            raise ScopeError(f"expression matrix {key} does not have the stored shape {r}x{c}")


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _box_words(params: dict[str, tuple[float, float]]) -> str:
    intervals = [f"{p} in [{_fmt(lo)}, {_fmt(hi)}]" for p, (lo, hi) in params.items() if hi > lo]
    return ", ".join(intervals) if intervals else "the nominal parameter values (no interval parameter)"


def _requested_scope(data: ResultData, design: Mapping[str, Any] | None) -> str:
    source = design if design is not None else (data.raw.get("design") or {})
    return "polytope" if source.get("scope") == "polytope" else "box"


def _expression_scope(data: ResultData, params, exprs, requested: str) -> Scope:
    shapes = _shapes(data)
    _check_shapes(exprs, shapes)
    env = _box_env(params)
    intervals = tuple(p for p, (lo, hi) in params.items() if hi > lo)
    lifter = Lifter(interval_names=intervals, box=env)
    trees = _transform_all(lifter, exprs)
    coords = _coordinates(lifter, trees, env)
    lifted = [c for c in coords if c.kind == "lifted"]
    kin = _kinematics(exprs, data.q, set(intervals))
    if requested == "polytope":
        mids, rads = _box_corner_plants(exprs, params, env, shapes)
        covered = "which contains every plant of the box (every entry is multi-affine)" if not lifted \
            else ("which does NOT contain every plant of the box (not multi-affine: "
                  + ", ".join(c.text for c in lifted[:6]) + "); the box is only sampled")
        statement = (f"every plant in the convex hull of the {len(mids)} plants at the corners "
                     f"of the parameter box ({_box_words(params)}; scope 'polytope' requested), {covered}")
        return Scope("polytope", statement, tuple(mids), tuple(rads), tuple(coords),
                     _param_tuple(params), (kin,))
    mids, rads = _corner_plants(trees, coords, shapes)
    how = "every entry multi-affine" if not lifted else (
        "lifted coordinates " + ", ".join(f"{c.text} in [{_fmt(c.lo)}, {_fmt(c.hi)}]" for c in lifted[:6])
        + (" ..." if len(lifted) > 6 else ""))
    statement = (f"every plant with {_box_words(params)} (the physical parameter box; "
                 f"{how}; {len(mids)} polytope {'vertex' if len(mids) == 1 else 'vertices'})")
    evidence = {"coordinates": [c.to_json() for c in coords], "n_vertices": len(mids)}
    enclosure = _check("scope.enclosure", "every plant of the physical box lies in the convex hull of "
                       "the enclosed corner plants (exact multi-affinity analysis, interval lifting)",
                       True, evidence)
    return Scope("box", statement, tuple(mids), tuple(rads), tuple(coords), _param_tuple(params),
                 (enclosure, kin))


def _param_tuple(params) -> tuple[tuple[str, float, float], ...]:
    return tuple((p, lo, hi) for p, (lo, hi) in params.items())


def _vertex_scope(data: ResultData, design: Mapping[str, Any] | None) -> Scope:
    """The hull of the stored vertices, or -- with a vertex-form design -- of the design's own
    vertices (every matrix: A, B, H of each vertex; C, D, G of the vertex or of ``output``; an omitted
    block is zero), each entry enclosed as the decimal number it spells."""
    if design is None or "vertices" not in (design.get("plant") or {}):
        statement = f"every plant in the convex hull of the {len(data.vertices)} stored vertices"
        return Scope("vertices", statement, data.vertices, None)
    output = design.get("output") or {}
    mids, rads = [], []
    for k, raw in enumerate(design["plant"]["vertices"]):
        mid, rad = {}, {}
        for key, (r, c) in _shapes(data).items():
            rows = raw.get(key) if key in "ABH" else raw.get(key, output.get(key))
            m, e = _numeric_matrix(rows, r, c, f"vertex {k + 1} {key}")
            mid[key], rad[key] = m, e
        mids.append(Vertex(**mid))
        rads.append(Vertex(**rad))
    statement = f"every plant in the convex hull of the {len(mids)} {'vertex' if len(mids) == 1 else 'vertices'} of the design"
    return Scope("vertices", statement, tuple(mids), tuple(rads))


def _numeric_matrix(rows: Any, r: int, c: int, where: str) -> tuple[np.ndarray, np.ndarray]:
    m, e = np.zeros((r, c)), np.zeros((r, c))
    if rows is None or r == 0 or c == 0:
        return m, e
    if len(rows) != r or any(not isinstance(row, list) or len(row) != c for row in rows):
        raise ScopeError(f"{where}: the design's matrix does not have the stored shape {r}x{c}")
    for i, row in enumerate(rows):
        for j, x in enumerate(row):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise ScopeError(f"{where}[{i}][{j}]: a vertex entry must be a number")
            value = Interval.decimal(x)
            m[i, j], e[i, j] = value.mid, value.radius
    return m, e


def _claims(data: ResultData) -> Check:
    """The claimed set of the region and the gamma must be meaningful: alpha >= 0, r > 0,
    0 < theta < 90 degrees (Eq. (13)), gamma > 0 and mu > 0 (a norm is not negative)."""
    reg, problems = data.region, []
    if reg.alpha is not None and reg.alpha < 0:
        problems.append(f"alpha = {reg.alpha} < 0 (the region would admit unstable poles)")
    if reg.radius is not None and reg.radius <= 0:
        problems.append(f"radius = {reg.radius} <= 0 (empty disk)")
    if reg.theta_deg is not None and not 0 < reg.theta_deg < 90:
        problems.append(f"theta = {reg.theta_deg} deg is outside (0, 90)")
    for name, value in (("gamma", data.gamma), ("mu", data.mu)):
        if value is not None and value <= 0:
            problems.append(f"{name} = {value} <= 0")
    return _check("scope.claims", "the claimed region S(alpha, r, theta) and gamma are meaningful "
                  "(alpha >= 0, r > 0, 0 < theta < 90 deg, gamma > 0)", not problems, {"problems": problems})


def _binding(data: ResultData, design: Mapping[str, Any]) -> Check:
    stored = (data.raw.get("design") or {}).get("source_sha256")
    mine = canonical_sha256(design)
    problems = []
    if stored != mine:
        problems.append(f"design sha256 {mine[:16]}... differs from the stored {str(stored)[:16]}...")
    if design.get("feedback", data.feedback) != data.feedback:
        problems.append(f"feedback {design.get('feedback')!r} vs stored {data.feedback!r}")
    region = design.get("region") or {}
    stated = (data.raw.get("design") or {}).get("region") or {}
    for key in ("alpha", "radius", "theta_deg"):
        # the literals, compared exactly (2^53 and 2^53 + 1 are one double but two regions)
        want, got = region.get(key), stated.get(key)
        if (want is None) != (got is None) or (want is not None and not same_number(want, got)):
            problems.append(f"region.{key} {want!r} vs stored {got!r}")
    problems += _binding_names(data, design) + _binding_limits(data, design)
    objective = design_objective(design)
    if objective != data.objective:
        problems.append(f"objective {objective!r} (the design's{'' if 'objective' in design else ', by default'})"
                        f" vs stored {data.objective!r}")
    gain = (design.get("gain") or {}).get("K")
    if gain is not None:
        try:
            same = np.array_equal(np.array(gain, dtype=float), data.K)
        except (TypeError, ValueError):
            same = False
        if not same:
            problems.append("the audited gain design.gain.K differs from the stored gain.K")
    elif (data.raw.get("gain") or {}).get("source") == "audit":
        problems.append("the stored gain is an audit gain but the design gives none")
    return _check("scope.binding", "the results document was made from the given design", not problems,
                  {"design_sha256": mine, "stored_sha256": stored, "problems": problems})


def design_objective(design: Mapping[str, Any]) -> Any:
    """The objective a design asks for: its ``objective``, else the default lmifb applies, derived here
    from the design's own fields -- ``"hinf"`` when it has H-inf data (a disturbance, columns of
    ``plant.H``, and a performance output, rows of ``output.C``), else ``"min-gain"``."""
    if design.get("objective"):
        return design["objective"]
    plant, output = design.get("plant") or {}, design.get("output") or {}
    first = (plant.get("vertices") or [{}])[0] if isinstance(plant.get("vertices"), list) else {}
    first = first if isinstance(first, Mapping) else {}
    H, C = plant.get("H", first.get("H")), output.get("C", first.get("C"))
    p = len(H[0]) if isinstance(H, list) and H and isinstance(H[0], list) else 0
    ny = len(C) if isinstance(C, list) else 0
    return "hinf" if p > 0 and ny > 0 else "min-gain"


def _binding_names(data: ResultData, design: Mapping[str, Any]) -> list[str]:
    """The stored signal names are the design's (lmifb's defaults x1.., u1.., w1.., y1.. when the
    design names none): names are what an engineer wires, so they are part of the claim."""
    plant, output = design.get("plant") or {}, design.get("output") or {}
    given = dict(plant.get("names") or {})
    if output.get("names") is not None:
        given["outputs"] = output["names"]
    stored = (data.raw.get("plant") or {}).get("names") or {}
    problems = []
    for key, prefix, count in (("states", "x", data.n), ("inputs", "u", data.m),
                               ("disturbances", "w", data.p), ("outputs", "y", data.ny)):
        want = [str(x) for x in given[key]] if given.get(key) is not None else \
            [f"{prefix}{i + 1}" for i in range(count)]
        if list(stored.get(key) or []) != want:
            problems.append(f"plant.names.{key} {stored.get(key)!r} vs the design's {want!r}")
    return problems


def _normalized(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, Mapping):
        return {str(k): _normalized(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_normalized(v) for v in value]
    return value


def _binding_limits(data: ResultData, design: Mapping[str, Any]) -> list[str]:
    want = _normalized(design.get("limits") or {})
    got = _normalized((data.raw.get("design") or {}).get("limits") or {})
    return [] if want == got else [f"limits {got!r} vs the design's {want!r}"]


def _same_polytope(data: ResultData, scope: Scope) -> Check:
    """The stored vertices are the checker's own corner plants (as sets, to 1e-9 relative)."""
    def flat(vs):
        return np.array([np.concatenate([getattr(v, k).ravel() for k in MATRICES]) for v in vs])
    mine, stored = flat(scope.vertices), flat(data.vertices)
    scale = max(1.0, float(np.max(np.abs(mine), initial=0.0)))
    ok, worst, same_order = mine.shape == stored.shape, math.inf, False
    if ok and mine.size:
        worst = float(np.max(np.abs(mine - stored))) / scale
        same_order = worst <= 1e-9
        if worst > 1e-9 and len(mine) * len(stored) <= 1_000_000:
            gaps = np.max(np.abs(mine[:, None, :] - stored[None, :, :]), axis=2) / scale
            worst = max(float(gaps.min(axis=1).max()), float(gaps.min(axis=0).max()))
    elif ok:
        worst = 0.0
    return Check.from_margin("consistency.scope-vertices", "consistency",
                             "stored plant vertices are the corners the checker derives for the scope",
                             1e-9 - worst if ok else -math.inf, 0.0,
                             {"n_derived": len(mine), "n_stored": len(stored), "relative_difference": worst,
                              "same_order": same_order})


def derive_scope(data: ResultData, design: Mapping[str, Any] | None = None) -> Scope:
    """The set the claims are proved for and the covering polytope (see the module docstring).

    Never raises for a bad scope: the problem becomes a failed or inconclusive ``scope`` check and the
    stored vertices are kept so that the other families still report.
    """
    extra = [_claims(data)] + ([_binding(data, design)] if design is not None else [])
    try:
        source = _source(data, design)
        if source is None:
            scope = _vertex_scope(data, design)
        else:
            scope = _expression_scope(data, *source, _requested_scope(data, design))
    except (ScopeError, ExpressionError, IntervalError, AttributeError, KeyError, TypeError,
            ValueError, OverflowError, IndexError) as exc:
        failed = _check("scope.enclosure", "the physical parameter box could be enclosed by a polytope",
                        None, {"reason": f"{type(exc).__name__}: {exc}"[:500]})
        return Scope("box", f"the parameter box, which could not be enclosed by a polytope ({exc})",
                     data.vertices, None, (), (), tuple(extra) + (failed,))
    checks = list(extra) + list(scope.checks)
    if scope.kind != "vertices" or design is not None:
        checks.append(_same_polytope(data, scope))
    return Scope(scope.kind, scope.statement, scope.vertices, scope.radii, scope.coordinates,
                 scope.parameters, tuple(checks))


__all__ = ["Coordinate", "MAX_VERTICES", "Scope", "ScopeError", "canonical_sha256", "derive_scope",
           "design_objective"]
