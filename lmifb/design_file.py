"""Reading and validating ``design.json`` (schema ``lmifb/design/v1``, ``lmifb/schemas/design-v1.json``).

Equation numbers refer to the paper in ``../shared/paper/``. Validation happens in three passes and every
problem is reported with its JSON path, never as a traceback:

1. strict JSON: duplicate keys, ``NaN``/``Infinity`` and numbers that overflow (``1e400``) are errors;
2. the JSON Schema (unknown keys, types, ranges);
3. meaning: expressions, shapes, the kinematic structure ``d' = S v + E w`` (whose rows may not depend
   on interval parameters), the exact affinity analysis and lifting of the parameter box (``scope``,
   ``max_vertices``, :mod:`lmifb._affinity`), gain shape in audit mode, simulation scenarios.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping
from functools import cache
from importlib import resources
from typing import Any

import numpy as np

from ._parametric import (
    build_parametric,
    compile_matrix,
    parse_parameters,
    polytope_vertices,
    source_strings,
)
from .errors import AssumptionError, DesignFileError
from .model import DEFAULT_MAX_VERTICES, MATRICES, PolytopicPlant, Scope, plant_from_vertices
from .scenarios import validate_scenarios
from .spec import DesignSpec, Feedback, Objective, Region, SolverOptions

DESIGN_SCHEMA = "lmifb/design/v1"
MAX_FILE_BYTES = 5_000_000


@cache
def schema(kind: str = "design") -> dict[str, Any]:
    """The published JSON Schema (``design`` or ``result``)."""
    text = resources.files("lmifb.schemas").joinpath(f"{kind}-v1.json").read_text()
    return json.loads(text)


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed in JSON (numbers must be finite)")


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text} overflows a double")
    return value


def parse_json_text(text: str, source: str = "<string>") -> Any:
    """Strict JSON: duplicate keys, NaN/Infinity and overflowing numbers raise :class:`DesignFileError`."""
    try:
        return json.loads(text, object_pairs_hook=_pairs, parse_constant=_reject_constant,
                          parse_float=_finite_float)
    except json.JSONDecodeError as exc:
        raise DesignFileError([("$", f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}")],
                              source) from None
    except (ValueError, RecursionError) as exc:
        raise DesignFileError([("$", f"invalid JSON: {exc}")], source) from None


def read_json_file(path: str | os.PathLike[str]) -> Any:
    """Read a JSON file with the strict rules of :func:`parse_json_text`; file errors are reported too."""
    source = os.fspath(path)
    if os.path.isdir(source):
        raise DesignFileError([("$", "is a directory, not a design file")], source)
    try:
        with open(source, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise DesignFileError([("$", f"cannot read file: {exc.strerror or exc}")], source) from None
    if len(data) > MAX_FILE_BYTES:
        raise DesignFileError([("$", f"file is larger than {MAX_FILE_BYTES} bytes")], source)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise DesignFileError([("$", "file is not UTF-8 text")], source) from None
    return parse_json_text(text, source)


def _json_path(parts: Any) -> str:
    out = "$"
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def schema_problems(doc: Any) -> list[tuple[str, str]]:
    """Every JSON Schema violation of ``doc`` as ``(path, message)``, sorted by path."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema("design"))
    problems = []
    for err in validator.iter_errors(doc):
        problems += _problems_of(err)
    return sorted(set(problems))


def _problems_of(err: Any) -> list[tuple[str, str]]:
    """One schema error as problems: a ``oneOf`` that no alternative matches even in type says what is
    expected (its ``title``: "a number or {"min": ..., "max": ...}"), not the last alternative's
    complaint; an unknown key of a simulation scenario is named at its own path, as
    :mod:`lmifb.scenarios` does."""
    leaf = sorted(err.context, key=lambda e: len(e.absolute_path))[-1] if err.context else err
    where = _json_path(err.absolute_path)
    if err.validator == "oneOf" and "title" in err.schema and len(leaf.absolute_path) == len(err.absolute_path):
        return [(where, f"must be {err.schema['title']}, got {_shown(err.instance)}")]
    if err.validator == "additionalProperties" and where.startswith("$.simulations") and err.validator_value is False:
        allowed = ", ".join(err.schema.get("properties", {}))
        extra = [key for key in err.instance if key not in err.schema.get("properties", {})]
        return [(f"{where}.{key}", f"unknown key (allowed: {allowed})") for key in extra]
    return [(_json_path(leaf.absolute_path), _short(leaf))]


def _shown(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) < 80 else text[:77] + "..."


def _short(err: Any) -> str:
    msg = err.message
    return msg if len(msg) < 200 else msg[:197] + "..."


def load_design(source: str | os.PathLike[str] | Mapping[str, Any]) -> DesignSpec:
    """Validated :class:`DesignSpec` from a path or an already-parsed dict.

    Raises
    ------
    DesignFileError
        with every problem found and its JSON path (malformed JSON, schema, expressions, shapes).
    AssumptionError
        when the plant violates the method's structure (kinematics ``d' = S v + E w``).
    """
    label = None if isinstance(source, Mapping) else os.fspath(source)
    doc = dict(source) if isinstance(source, Mapping) else read_json_file(source)
    if not isinstance(doc, dict):
        raise DesignFileError([("$", "a design file must be a JSON object")], label)
    problems = schema_problems(doc)
    if problems:
        raise DesignFileError(problems, label)
    try:     # hashed once valid: a NaN is reported at its path first, not as "not a JSON document"
        return dataclasses.replace(_build_spec(doc), source_sha256=canonical_sha256(doc))
    except DesignFileError as exc:
        raise DesignFileError(exc.problems, label) from None
    except AssumptionError as exc:
        raise AssumptionError(f"{label + ': ' if label else ''}{exc}") from None


def canonical_sha256(doc: Mapping[str, Any]) -> str:
    """sha256 (hex) of the canonical JSON text of a design document (sorted keys, no spaces, UTF-8),
    stored as ``design.source_sha256`` in results.json to bind a result to its design."""
    try:
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise DesignFileError([("$", f"not a JSON document: {exc}")]) from None
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _scope(doc: Mapping[str, Any]) -> Scope:
    if "vertices" not in doc["plant"]:
        return Scope(doc.get("scope", Scope.BOX.value))
    if doc.get("scope") == Scope.BOX.value:
        raise DesignFileError([("$.scope", "'box' needs a parameter box (plant.parameters with A, B as "
                                           "expressions); a plant given by its vertices has only the "
                                           "polytope: use 'polytope'")])
    return Scope.POLYTOPE


def _fits_binary64(value: int) -> bool:
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _build_spec(doc: dict[str, Any]) -> DesignSpec:
    max_vertices = int(doc.get("max_vertices", DEFAULT_MAX_VERTICES))
    plant = build_plant(doc["plant"], doc.get("output"), _scope(doc), max_vertices)
    raw_region = doc.get("region") or {}
    too_large = [k for k, v in raw_region.items() if type(v) is int and not _fits_binary64(v)]
    region = Region(**{k: (None if v is None or k in too_large else float(v)) for k, v in raw_region.items()})
    problems = region.problems() + [(f"$.region.{k}", "is too large for binary64") for k in too_large]
    lo, hi = raw_region.get("alpha"), raw_region.get("radius")
    if (type(lo) is int and type(hi) is int and "alpha" not in too_large and "radius" not in too_large
            and lo < hi and float(lo) >= float(hi)):
        # 9007199254740992 < 9007199254740993, one double: the region is not empty, but the design
        # works in binary64 and cannot tell its two bounds apart (an honest refusal, not "empty")
        problems = [p for p in problems if not p[1].startswith("empty region")]
        problems.append(("$.region", f"alpha = {lo} and radius = {hi} are one binary64 number: the "
                                     "region is narrower than the design's arithmetic resolves there"))
    feedback = Feedback(doc["feedback"])
    has_hinf_data = plant.p > 0 and plant.ny > 0
    objective = Objective(doc.get("objective") or ("hinf" if has_hinf_data else "min-gain"))
    if objective is Objective.HINF and not has_hinf_data:
        problems.append(("$.objective", "'hinf' needs a disturbance (plant H) and a performance output "
                                        "(output.C)"))
    limits = doc.get("limits") or {}
    u_max = limits.get("u_max")
    if u_max is not None and len(u_max) != plant.m:
        problems.append(("$.limits.u_max", f"expected {plant.m} values (one per input), got {len(u_max)}"))
    problems += _limit_set_problems(limits, plant, objective)
    gain, gain_source = _gain(doc.get("gain"), plant, feedback, problems)
    if gain is not None and doc.get("certificate") == "parameter-dependent":
        problems.append(("$.certificate", "'parameter-dependent' is a synthesis certificate; a given gain "
                                          "is analysed with 'lmifb analyze' instead"))
    gain_bound = doc.get("gain_bound", "auto")
    if isinstance(gain_bound, (int, float)) and region.alpha is not None and gain_bound <= region.alpha:
        problems.append(("$.gain_bound", f"the closed-loop poles cannot be both in Re(s) < -{region.alpha} "
                                         f"and in |s| < {gain_bound} (need gain_bound > region.alpha)"))
    sims = tuple(doc.get("simulations") or ())
    problems += _simulation_problems(list(sims), plant, u_max is not None)
    if problems:
        raise DesignFileError(problems)
    return DesignSpec(name=doc["name"], plant=plant, feedback=feedback, region=region,
                      objective=objective, u_max=None if u_max is None else tuple(map(float, u_max)),
                      initial_state=None if limits.get("initial_state") is None
                      else tuple(map(float, limits["initial_state"])),
                      disturbance_energy=None if limits.get("disturbance_energy") is None
                      else float(limits["disturbance_energy"]),
                      solver=SolverOptions(**(doc.get("solver") or {})), gain=gain,
                      gain_source=gain_source, simulations=sims, description=doc.get("description", ""),
                      scope=_scope(doc), max_vertices=max_vertices,
                      certificate=doc.get("certificate", "common"),
                      gain_bound=None if gain_bound is None else gain_bound if gain_bound == "auto"
                      else float(gain_bound))


def _limit_set_problems(limits: Mapping[str, Any], plant: PolytopicPlant, objective: Objective
                        ) -> list[tuple[str, str]]:
    """The set of the input limits: one bound per plant state; an energy bound needs LMI (12)."""
    problems = []
    box = limits.get("initial_state")
    if box is not None and len(box) != plant.n:
        problems.append(("$.limits.initial_state", f"expected {plant.n} bounds |x_j(0)| <= b_j (one per "
                                                   f"plant state), got {len(box)}"))
    if limits.get("disturbance_energy") is not None and objective is not Objective.HINF:
        problems.append(("$.limits.disturbance_energy", "a disturbance-energy bound needs the 'hinf' "
                                                        "objective (V' <= mu |w|^2 comes from LMI (12)), "
                                                        f"got '{objective.value}'"))
    return problems


def _gain(raw: Any, plant: PolytopicPlant, feedback: Feedback, problems: list[tuple[str, str]]
          ) -> tuple[np.ndarray | None, str | None]:
    if raw is None:
        return None, None
    n_aug = plant.n + (0 if feedback is Feedback.STATE else plant.m)
    rows = raw["K"]
    rectangular = all(isinstance(r, list) for r in rows) and len({len(r) for r in rows}) <= 1
    K = np.array(rows, dtype=float) if rectangular else None   # ragged rows: np.array would raise
    if K is None or K.ndim != 2 or K.shape != (plant.m, n_aug):
        got = "ragged" if K is None or K.ndim != 2 else f"{K.shape[0]}x{K.shape[1]}"
        problems.append(("$.gain.K", f"expected {plant.m}x{n_aug} for {feedback.value} feedback "
                                     f"(m x (n + m) in the augmented coordinates, or m x n for state), got {got}"))
        return None, None
    return K, raw.get("source")


def _simulation_problems(sims: list[Any], plant: PolytopicPlant, has_u_max: bool
                         ) -> list[tuple[str, str]]:
    if not sims:
        return []
    par = plant.parametric
    return validate_scenarios(sims, n=plant.n, m=plant.m, p=plant.p,
                              parameter_names=set(par.parameters) if par else set(),
                              path="$.simulations", parameter_box=dict(par.parameters) if par else None,
                              vertex_count=len(plant.vertices), has_u_max=has_u_max)


def build_plant(raw: Mapping[str, Any], output: Mapping[str, Any] | None, scope: Scope = Scope.BOX,
                max_vertices: int = DEFAULT_MAX_VERTICES) -> PolytopicPlant:
    """:class:`PolytopicPlant` from the ``plant`` and ``output`` blocks of a design file.

    ``scope`` and ``max_vertices`` are the top-level fields of the same names (see
    :func:`lmifb._parametric.build_parametric`); a plant given by its vertices has no parameter box.
    """
    names = dict(raw.get("names") or {})
    if output and output.get("names") is not None:
        names["outputs"] = output["names"]
    units = dict(raw.get("units") or {})
    if output and output.get("units") is not None:
        units["outputs"] = output["units"]
    if "vertices" in raw:
        return _vertex_plant(raw, output, names, units)
    params, problems = parse_parameters(raw.get("parameters") or {})
    known = set(params) | set(raw.get("parameters") or {})   # a bad interval is reported once
    compiled, sources = {}, {}
    blocks = {"A": raw.get("A"), "B": raw.get("B"), "H": raw.get("H")}
    blocks.update({k: (output or {}).get(k) for k in ("C", "D", "G")})
    for key, value in blocks.items():
        if value is None:
            continue
        where = f"$.plant.{key}" if key in "ABH" else f"$.output.{key}"
        rows, errs = compile_matrix(value, known, where)
        problems += errs
        if rows is not None:
            compiled[key], sources[key] = rows, source_strings(value)
    shapes = _shapes(compiled, raw.get("positions"), problems)
    if problems:
        raise DesignFileError(problems)
    for key, (n_rows, n_cols) in shapes.items():
        if key not in sources and n_rows and n_cols:   # an omitted block (e.g. output.G) is zero;
            compiled[key] = [[0.0] * n_cols for _ in range(n_rows)]   # results.json still holds it
            sources[key] = [["0.0"] * n_cols for _ in range(n_rows)]
    form = build_parametric(params, compiled, sources, shapes, scope=scope, max_vertices=max_vertices,
                            positions=raw.get("positions"))
    verts = [v.as_dict() for v in polytope_vertices(form)]
    return plant_from_vertices(verts, positions=raw.get("positions"), names=names, parametric=form,
                               units=units)


def _shapes(compiled: dict[str, list[list[Any]]], positions: Any, problems: list[tuple[str, str]]
            ) -> dict[str, tuple[int, int]]:
    dims = {k: (len(r), len(r[0]) if r else 0) for k, r in compiled.items()}
    n = dims.get("A", (0, 0))[0]
    if n == 0 or dims["A"] != (n, n):
        problems.append(("$.plant.A", f"must be a non-empty square matrix, got {dims.get('A')}"))
        return {}
    if positions is not None and 2 * positions != n:
        problems.append(("$.plant.positions", f"n = {n} states must equal 2*positions = {2 * positions}"))
    elif n % 2:
        problems.append(("$.plant.A", f"a mechanical plant has n = 2q states (q positions, q velocities); "
                                      f"got odd n = {n}"))
    m = dims.get("B", (n, 0))[1]
    p = dims.get("H", (n, 0))[1]
    ny = dims.get("C", (0, n))[0]
    want = {"A": (n, n), "B": (n, m), "H": (n, p), "C": (ny, n), "D": (ny, m), "G": (ny, p)}
    for key, shape in dims.items():
        if shape != want[key] and not (shape[0] == 0 and want[key][0] == 0):
            where = f"$.plant.{key}" if key in "ABH" else f"$.output.{key}"
            problems.append((where, f"expected shape {want[key][0]}x{want[key][1]}, got {shape[0]}x{shape[1]}"))
    return want


def _vertex_plant(raw: Mapping[str, Any], output: Mapping[str, Any] | None,
                  names: dict[str, Any], units: dict[str, Any]) -> PolytopicPlant:
    out = dict(output or {})
    problems = []
    for key in ("C", "D", "G"):
        if key in out:
            rows, errs = compile_matrix(out[key], set(), f"$.output.{key}")
            problems += errs
            out[key] = None if rows is None else [[float(e) if isinstance(e, float) else float(e.evaluate({}))
                                                  for e in r] for r in rows]
    if problems:
        raise DesignFileError(problems)
    verts = []
    for v in raw["vertices"]:
        v = dict(v)
        for key in ("C", "D", "G"):
            if v.get(key) is None and out.get(key) is not None:
                v[key] = out[key]
        verts.append(v)
    shapes = {len(v["A"]) for v in verts}
    if len(shapes) > 1:
        raise DesignFileError([("$.plant.vertices", f"vertices have different sizes: {sorted(shapes)}")])
    return plant_from_vertices(verts, positions=raw.get("positions"), names=names, units=units)


__all__ = ["DESIGN_SCHEMA", "canonical_sha256", "load_design", "parse_json_text", "read_json_file", "schema",
           "schema_problems", "build_plant", "MATRICES"]
