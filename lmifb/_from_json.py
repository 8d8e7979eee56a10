"""Inverse of :meth:`lmifb.result.Design.to_json`: the blocks of results.json -> plant, spec, controller.

:meth:`lmifb.result.Design.from_json` assembles the :class:`~lmifb.result.Design` from these (this module
does not import :mod:`lmifb.result`, so the two do not import each other).

Equation numbers refer to the paper in ``../shared/paper/``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._expr import Expression
from ._parametric import build_parametric, compile_matrix
from .errors import DesignFileError
from .model import (
    DEFAULT_MAX_VERTICES,
    MATRICES,
    MAX_VERTICES_LIMIT,
    ParametricForm,
    PlantVertex,
    PolytopicPlant,
    Scope,
)
from .realization import RealizedController
from .spec import DesignSpec, Feedback, Objective, Region, SolverOptions


def _arr(value: Any, rows: int, cols: int) -> np.ndarray:
    if rows == 0 or cols == 0:
        return np.zeros((rows, cols))
    return np.array(value, dtype=float).reshape(rows, cols)


def _vertex(v: dict[str, Any], n: int, m: int, p: int, ny: int) -> PlantVertex:
    dims = {"A": (n, n), "B": (n, m), "H": (n, p), "C": (ny, n), "D": (ny, m), "G": (ny, p)}
    return PlantVertex(**{k: _arr(v[k], *dims[k]) for k in MATRICES})


def plant_from_json(pj: dict[str, Any]) -> PolytopicPlant:
    n, q, m, p, ny = (int(pj[k]) for k in ("n", "q", "m", "p", "ny"))
    verts = tuple(_vertex(v, n, m, p, ny) for v in pj["vertices"])
    names = pj["names"]
    return PolytopicPlant(vertices=verts, q=q, S=_arr(pj["S"], q, q), E=_arr(pj["E"], q, p),
                          state_names=tuple(names["states"]), input_names=tuple(names["inputs"]),
                          disturbance_names=tuple(names["disturbances"]),
                          output_names=tuple(names["outputs"]),
                          parametric=_parametric(pj.get("parametric"), (n, q, m, p, ny), len(verts)),
                          units={k: tuple(v) for k, v in (pj.get("units") or {}).items() if v is not None},
                          positions_inferred=bool(pj.get("positions_inferred", False)))


def _parametric(par: dict[str, Any] | None, dims: tuple[int, int, int, int, int], count: int
                ) -> ParametricForm | None:
    """The :class:`ParametricForm` re-derived from the stored expressions (the analysis and the lifting
    are redone, never read); it must give as many vertices as are stored."""
    if par is None:
        return None
    n, q, m, p, ny = dims
    params = {k: ((v["value"], v["value"]) if "value" in v else (v["min"], v["max"]))
              for k, v in par["parameters"].items()}
    compiled: dict[str, list[list[Expression | float]]] = {}
    problems: list[tuple[str, str]] = []
    for key, rows in par["expressions"].items():
        c, errs = compile_matrix(rows, set(params), f"$.plant.parametric.expressions.{key}")
        problems += errs
        if c is not None:
            compiled[key] = c
    if problems:
        raise DesignFileError(problems)
    shapes = {"A": (n, n), "B": (n, m), "H": (n, p), "C": (ny, n), "D": (ny, m), "G": (ny, p)}
    form = build_parametric({k: (float(a), float(b)) for k, (a, b) in params.items()}, compiled,
                            par["expressions"], shapes, scope=Scope(par.get("scope", Scope.POLYTOPE.value)),
                            max_vertices=MAX_VERTICES_LIMIT, positions=q)
    derived = len(form.vertex_coordinates())
    if derived != count:
        raise DesignFileError([("$.plant.vertices", f"{count} vertices stored, the parametric form gives "
                                                    f"{derived} (scope '{form.scope.value}')")])
    return form


def _spec(doc: dict[str, Any], plant: PolytopicPlant) -> DesignSpec:
    d = doc["design"]
    limits = d.get("limits")
    gain = np.array(doc["gain"]["K"], dtype=float) if d.get("mode") == "audit" else None
    return DesignSpec(name=doc["name"], plant=plant, feedback=Feedback(d["feedback"]),
                      region=Region(**d["region"]), objective=Objective(d["objective"]),
                      u_max=None if not limits else tuple(limits["u_max"]),
                      initial_state=None if not limits or limits.get("initial_state") is None
                      else tuple(limits["initial_state"]),
                      disturbance_energy=(limits or {}).get("disturbance_energy"),
                      solver=SolverOptions(**d["solver"]), gain=gain, gain_source=d.get("gain_source"),
                      simulations=tuple(d.get("scenarios") or ()), description=d.get("description", ""),
                      scope=Scope(d["scope"]) if d.get("scope") else None,
                      max_vertices=int(d.get("max_vertices", DEFAULT_MAX_VERTICES)),
                      source_sha256=d.get("source_sha256"), gain_bound=d.get("gain_bound", "auto"))


def _controller(c: dict[str, Any]) -> RealizedController:
    nc, m = int(c["nc"]), len(c["Cc"])
    nm = len(c["measurements"])
    return RealizedController(kind=Feedback(c["kind"]), Ac=_arr(c["Ac"], nc, nc), Bc=_arr(c["Bc"], nc, nm),
                              Cc=_arr(c["Cc"], m, nc), Dc=_arr(c["Dc"], m, nm),
                              measurements=tuple(c["measurements"]),
                              measurement_kind=tuple(c["measurement_kind"]),
                              state_names=tuple(c["state_names"]), initialization=dict(c["initialization"]))
