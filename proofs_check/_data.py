"""Plain-data view of a ``results.json`` document (schema ``lmifb/result/v1``, see docs/results-format.md).

The checker reads only this: numbers and strings, turned into numpy arrays here. It never sees a
``lmifb`` object. Equation numbers refer to the paper in ``../shared/paper/``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

SCHEMA = "lmifb/result/v1"


class ResultFormatError(ValueError):
    """The results document does not follow ``lmifb/result/v1``; the message names the field."""


def _matrix(value: Any, rows: int, cols: int, where: str) -> np.ndarray:
    if value is None:
        raise ResultFormatError(f"{where}: missing matrix ({rows}x{cols})")
    if rows == 0 or cols == 0:
        return np.zeros((rows, cols))
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ResultFormatError(f"{where}: not a numeric matrix ({exc})") from None
    if arr.shape != (rows, cols):
        raise ResultFormatError(f"{where}: expected shape {rows}x{cols}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ResultFormatError(f"{where}: non-finite entries")
    return arr


@dataclass(frozen=True)
class Vertex:
    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    C: np.ndarray
    D: np.ndarray
    G: np.ndarray


@dataclass(frozen=True)
class Region:
    alpha: float | None
    radius: float | None
    theta_deg: float | None


@dataclass(frozen=True)
class ResultData:
    name: str
    feedback: str          # "position" | "velocity" | "state"
    objective: str
    mode: str              # "synthesis" | "audit"
    region: Region
    n: int
    q: int
    m: int
    p: int
    ny: int
    vertices: tuple[Vertex, ...]
    S: np.ndarray
    E: np.ndarray
    parametric: dict[str, Any] | None
    K: np.ndarray
    X: np.ndarray | None
    M: np.ndarray | None
    mu: float | None
    gamma: float | None
    controller: dict[str, Any]
    raw: dict[str, Any]
    # Entrywise bounds |P - vertex| of the plant matrices at each vertex (``None``: exact vertices).
    # Set by :func:`proofs_check.scope.derive_scope`; never read from the document.
    radii: tuple[Vertex, ...] | None = None
    # ``lmi.X_factor``: a factor V of the Lyapunov matrix, X = V V^T exactly (formed by the checker in
    # both layers; the stored X is then only its rounding, checked by ``consistency.X-factor``)
    X_factor: np.ndarray | None = None

    @property
    def n_aug(self) -> int:
        return self.n if self.feedback == "state" else self.n + self.m


def same_number(x: Any, y: Any) -> bool:
    """Two JSON numbers are the same literal value: exact comparison (an int with a float too), the
    sign of a zero included; anything that is not an int or a finite float is never the same."""
    def key(v: Any) -> tuple[Fraction, float] | None:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return None
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return Fraction(v), math.copysign(1.0, v) if isinstance(v, float) else 1.0
    kx, ky = key(x), key(y)
    return kx is not None and kx == ky


def _opt_float(value: Any, where: str) -> float | None:
    if value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ResultFormatError(f"{where}: not a number") from None
    except OverflowError:
        raise ResultFormatError(f"{where}: too large for binary64") from None
    if not math.isfinite(x):
        raise ResultFormatError(f"{where}: not finite")
    return x


def _object(value: Any, where: str, optional: bool = True) -> dict[str, Any]:
    """``value`` when it is a JSON object (``{}`` for a null that may be absent), else a
    ResultFormatError naming the field: every reader of the document takes these fields for
    mappings, and a list or a string there would otherwise end in an AttributeError."""
    if value is None and optional:
        return {}
    if not isinstance(value, dict):
        raise ResultFormatError(f"{where}: expected a JSON object, got {type(value).__name__}")
    return value


def _containers(doc: dict[str, Any]) -> None:
    """The optional objects of the document are objects (null or absent is allowed)."""
    _object(doc.get("lmi"), "$.lmi")
    _object(doc.get("controller"), "$.controller")
    design, plant = doc["design"], doc["plant"]
    for key in ("region", "limits", "output"):
        _object(design.get(key), f"$.design.{key}")
    for key in ("parametric", "names"):
        _object(plant.get(key), f"$.plant.{key}")
    lmi = doc.get("lmi") or {}
    _object(lmi.get("parameter_dependent"), "$.lmi.parameter_dependent")
    vertices = plant.get("vertices")
    if vertices is not None and not isinstance(vertices, list):
        raise ResultFormatError(f"$.plant.vertices: expected a JSON array, got {type(vertices).__name__}")
    for i, v in enumerate(vertices or []):
        _object(v, f"$.plant.vertices[{i}]", optional=False)


def _dimension(plant: dict[str, Any], key: str) -> int:
    value = plant.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ResultFormatError(f"$.plant.{key}: must be an integer, got {value!r}")
    return value


def parse_result(doc: dict[str, Any]) -> ResultData:
    """Validate the parts of ``doc`` the checker needs and convert them to arrays."""
    if not isinstance(doc, dict):
        raise ResultFormatError("$: results document must be a JSON object")
    if doc.get("schema") != SCHEMA:
        raise ResultFormatError(f"$.schema: expected '{SCHEMA}', got {doc.get('schema')!r}")
    try:
        design, plant, gain = doc["design"], doc["plant"], doc["gain"]
    except KeyError as exc:
        raise ResultFormatError(f"$.{exc.args[0]}: missing") from None
    for key, value in (("design", design), ("plant", plant), ("gain", gain)):
        _object(value, f"$.{key}", optional=False)
    _containers(doc)
    feedback = design.get("feedback")
    if feedback not in ("position", "velocity", "state"):
        raise ResultFormatError(f"$.design.feedback: unknown value {feedback!r}")
    n, q, m, p, ny = (_dimension(plant, k) for k in ("n", "q", "m", "p", "ny"))
    if n != 2 * q or q < 1 or m < 1 or p < 0 or ny < 0:
        raise ResultFormatError(f"$.plant: inconsistent dimensions n={n}, q={q}, m={m}, p={p}, ny={ny}")
    raw_vertices = plant.get("vertices") or []
    if not raw_vertices:
        raise ResultFormatError("$.plant.vertices: empty")
    vertices = []
    for i, v in enumerate(raw_vertices):
        w = f"$.plant.vertices[{i}]"
        vertices.append(Vertex(
            A=_matrix(v.get("A"), n, n, w + ".A"), B=_matrix(v.get("B"), n, m, w + ".B"),
            H=_matrix(v.get("H"), n, p, w + ".H"), C=_matrix(v.get("C"), ny, n, w + ".C"),
            D=_matrix(v.get("D"), ny, m, w + ".D"), G=_matrix(v.get("G"), ny, p, w + ".G")))
    n_aug = n if feedback == "state" else n + m
    K = _matrix(gain.get("K"), m, n_aug, "$.gain.K")
    lmi = doc.get("lmi")
    X = M = X_factor = None
    mu = gamma = None
    if lmi is not None:
        if lmi.get("certificate") != "parameter-dependent":   # else X, M are null (proofs_check.pdlf)
            X = _matrix(lmi.get("X"), n_aug, n_aug, "$.lmi.X")
            M = _matrix(lmi.get("M"), m, n_aug, "$.lmi.M")
            if lmi.get("X_factor") is not None:
                X_factor = _matrix(lmi.get("X_factor"), n_aug, n_aug, "$.lmi.X_factor")
        elif lmi.get("X_factor") is not None:
            raise ResultFormatError("$.lmi.X_factor: only a common certificate has a Lyapunov factor")
        mu = _opt_float(lmi.get("mu"), "$.lmi.mu")
        gamma = _opt_float(lmi.get("gamma"), "$.lmi.gamma")
    reg = design.get("region") or {}
    region = Region(alpha=_opt_float(reg.get("alpha"), "$.design.region.alpha"),
                    radius=_opt_float(reg.get("radius"), "$.design.region.radius"),
                    theta_deg=_opt_float(reg.get("theta_deg"), "$.design.region.theta_deg"))
    return ResultData(
        name=str(doc.get("name", "")), feedback=feedback,
        objective=str(design.get("objective", "")), mode=str(design.get("mode", "synthesis")),
        region=region, n=n, q=q, m=m, p=p, ny=ny, vertices=tuple(vertices),
        S=_matrix(plant.get("S"), q, q, "$.plant.S"), E=_matrix(plant.get("E"), q, p, "$.plant.E"),
        parametric=plant.get("parametric"), K=K, X=X, M=M, mu=mu, gamma=gamma,
        controller=doc.get("controller") or {}, raw=doc, X_factor=X_factor)
