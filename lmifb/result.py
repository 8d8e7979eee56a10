"""The designed controller and its ``results.json`` form (schema ``lmifb/result/v1``).

Equation numbers refer to the paper in ``../shared/paper/``. docs/results-format.md is the contract
with ``proofs_check`` (which reads only the JSON, never these objects).
"""

from __future__ import annotations

import platform
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._from_json import _arr, _controller, _spec, _vertex, plant_from_json
from .errors import DesignFileError
from .model import MATRICES, ParametricForm, PlantVertex, PolytopicPlant
from .realization import RealizedController
from .spec import DesignSpec, Feedback, Objective

RESULT_SCHEMA = "lmifb/result/v1"


@dataclass(frozen=True)
class SolverReport:
    name: str
    version: str
    status: str
    solve_time_s: float
    setup_time_s: float
    total_time_s: float
    objective_value: float | None
    self_check_max_eig: float | None = None
    note: str | None = None

    def to_json(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _m(a: np.ndarray | None) -> list[list[float]] | None:
    return None if a is None else np.asarray(a, dtype=float).tolist()


def _vertex_json(v: PlantVertex) -> dict[str, list[list[float]]]:
    return {k: np.asarray(getattr(v, k), dtype=float).tolist() for k in MATRICES}


@dataclass(frozen=True, eq=False)
class Design:
    """A designed (or audited) controller with everything needed to check it."""

    spec: DesignSpec
    augmented: tuple[PlantVertex, ...]
    K: np.ndarray
    K1: np.ndarray | None
    K2: np.ndarray | None
    K3: np.ndarray | None
    X: np.ndarray | None
    M: np.ndarray | None
    mu: float | None
    epsilon: float | None
    families: tuple[str, ...]
    controller: RealizedController
    solver: SolverReport | None
    scaling: tuple[float, ...] | None
    # ``"certificate": "parameter-dependent"``: the lmi block of results.json (X, M null), see
    # lmifb/_pdlf_synthesis.py and docs/results-format.md
    certificate: dict[str, Any] | None = None
    # ||K||, max |lambda|, eigenvector condition, cond(X), gain bound used (synthesis.conditioning)
    conditioning: dict[str, float | None] | None = None
    # a factor V with X = V V^T exactly (results.json lmi.X_factor; X is then its rounding): the
    # pole-placement points of lmifb/_placement.py, whose X is too ill-conditioned to be stored rounded
    X_factor: np.ndarray | None = None

    @property
    def gamma(self) -> float | None:
        """Guaranteed H-inf cost ``sqrt(mu)`` of Theorem 1 (None without the H-inf objective); for a
        parameter-dependent certificate the stored ``gamma`` (rounded up so that ``gamma^2 >= mu``
        exactly, lmifb/_pdlf_synthesis.py), so that the design and its results.json state one number."""
        if self.certificate is not None and self.certificate.get("gamma") is not None:
            return float(self.certificate["gamma"])
        return None if self.mu is None else float(np.sqrt(self.mu))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Design) and self.to_json() == other.to_json()

    def __hash__(self) -> int:  # pragma: no cover - frozen objects with arrays are not hashed
        return id(self)

    def closed_loop(self, vertex: int) -> tuple[Any, Any]:
        """python-control systems ``w -> y`` of the design loop and of the realized loop at ``vertex``."""
        from ._loops import design_loop, realized_loop

        return design_loop(self, vertex), realized_loop(self, vertex)

    def _repr_html_(self) -> str:
        """An HTML table for Jupyter (:mod:`lmifb._notebook`); text is escaped."""
        from ._notebook import design_html

        return design_html(self)

    def to_json(self) -> dict[str, Any]:
        """results.json (without ``certificate`` and ``simulations``, which the CLI adds)."""
        from .augment import augmented_state_names

        plant, spec = self.spec.plant, self.spec
        return {
            "schema": RESULT_SCHEMA, "name": spec.name, "design": spec.to_json(),
            "plant": plant_to_json(plant),
            "augmented": {"kind": spec.feedback.value, "n": spec.n_aug,
                          "state_names": list(augmented_state_names(plant, spec.feedback)),
                          "vertices": [_vertex_json(v) for v in self.augmented]},
            "gain": {"K": _m(self.K), "K1": _m(self.K1), "K2": _m(self.K2), "K3": _m(self.K3),
                     "source": "audit" if spec.mode == "audit" else "synthesized"},
            "lmi": self.certificate if self.X is None and self.certificate else None if self.X is None else {
                "X": _m(self.X), **({} if self.X_factor is None else {"X_factor": _m(self.X_factor)}),
                "M": _m(self.M), "mu": self.mu, "gamma": self.gamma,
                "epsilon": self.epsilon, "families": list(self.families),
                "scaling": {"state_scale": list(self.scaling or ())}},
            "controller": self.controller.to_json(),
            "solver": None if self.solver is None else self.solver.to_json(),
            "conditioning": self.conditioning, "certificate": None, "simulations": None, "versions": versions()}

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> Design:
        """Rebuild a :class:`Design` from results.json (inverse of :meth:`to_json`); raises
        :class:`DesignFileError` for a document of another schema."""
        if doc.get("schema") != RESULT_SCHEMA:
            raise DesignFileError([("$.schema", f"expected '{RESULT_SCHEMA}', got {doc.get('schema')!r}")])
        plant = plant_from_json(doc["plant"])
        spec = _spec(doc, plant)
        n_aug, m = int(doc["augmented"]["n"]), plant.m
        aug = tuple(_vertex(v, n_aug, m, plant.p, plant.ny) for v in doc["augmented"]["vertices"])
        g, lmi = doc["gain"], doc.get("lmi")
        opt = lambda key, r, c: None if g.get(key) is None else _arr(g[key], r, c)  # noqa: E731
        k3_cols = m if spec.feedback is not Feedback.STATE else 0
        return cls(
            spec=spec, augmented=aug, K=_arr(g["K"], m, n_aug), K1=opt("K1", m, plant.q),
            K2=opt("K2", m, plant.q), K3=None if not k3_cols else opt("K3", m, m),
            X=None if lmi is None or lmi.get("X") is None else _arr(lmi["X"], n_aug, n_aug),
            M=None if lmi is None or lmi.get("M") is None else _arr(lmi["M"], m, n_aug),
            mu=None if lmi is None else lmi["mu"], epsilon=None if lmi is None else lmi["epsilon"],
            families=tuple(lmi["families"]) if lmi else tuple(
                (["hinf"] if spec.objective is Objective.HINF else []) + spec.region.families()),
            controller=_controller(doc["controller"]),
            solver=None if doc.get("solver") is None else SolverReport(**doc["solver"]),
            scaling=None if lmi is None or lmi.get("X") is None else tuple(lmi["scaling"]["state_scale"]),
            certificate=lmi if lmi is not None and lmi.get("X") is None else None,
            conditioning=doc.get("conditioning"),
            X_factor=None if lmi is None or lmi.get("X_factor") is None else _arr(lmi["X_factor"], n_aug, n_aug))


def plant_to_json(plant: PolytopicPlant) -> dict[str, Any]:
    """The ``plant`` block of results.json."""
    par = plant.parametric
    return {
        "n": plant.n, "q": plant.q, "m": plant.m, "p": plant.p, "ny": plant.ny,
        "names": {"states": list(plant.state_names), "inputs": list(plant.input_names),
                  "disturbances": list(plant.disturbance_names), "outputs": list(plant.output_names)},
        "units": {key: (list(plant.units[key]) if key in plant.units else None)
                  for key in ("states", "inputs", "disturbances", "outputs")},
        "positions_inferred": plant.positions_inferred,
        "vertices": [_vertex_json(v) for v in plant.vertices],
        "S": plant.S.tolist(), "E": np.asarray(plant.E).tolist(), "canonical": plant.canonical,
        "parametric": None if par is None else parametric_to_json(par)}


def parametric_to_json(par: ParametricForm) -> dict[str, Any]:
    """The ``plant.parametric`` block: the box, the expressions, the scope and the polytope's coordinates.

    ``vertex_parameters`` (the physical corner of each vertex) exists only without lifted coordinates,
    where every vertex is a physical plant. ``multi_affine`` is informational; checkers re-derive it.
    """
    out: dict[str, Any] = {
        "parameters": {k: ({"value": lo} if lo == hi else {"min": lo, "max": hi})
                       for k, (lo, hi) in par.parameters.items()},
        "interval_parameters": list(par.interval_names),
        "expressions": {k: par.sources[k] for k in par.sources},
        "scope": par.scope.value,
        "coordinates": [c.to_json() for c in par.coordinates],
        "vertex_coordinates": par.vertex_coordinates(),
        "multi_affine": par.multi_affine}
    if not par.has_lifting:
        out["vertex_parameters"] = par.vertex_coordinates()
    return out


def versions() -> dict[str, str]:
    """Versions of the packages that produced the result (no heavy import)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("lmifb", "numpy", "scipy", "cvxpy", "clarabel", "control"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


__all__ = ["Design", "Feedback", "RESULT_SCHEMA", "SolverReport", "parametric_to_json", "plant_to_json",
           "versions"]
