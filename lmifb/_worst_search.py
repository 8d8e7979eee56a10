"""Global-then-local search of the worst plant of a design (the sampled end of :mod:`lmifb.analysis`).

Equation numbers refer to the paper cited in README.md. The search variable ``u`` lives in the unit
cube: for a parametric plant it is mapped affinely onto the PHYSICAL box of the interval parameters and
the plant is evaluated from its expressions; for a plant given by vertices, ``beta = u / sum(u)`` is a
point of the simplex of Eq. (4). Scrambled Sobol points (:class:`scipy.stats.qmc.Sobol`) and the
corners of the cube are evaluated first; bounded Nelder-Mead (:func:`scipy.optimize.minimize`) is then
started from the best few. The H-infinity norm is :func:`proofs_check.hinf_norm` (its ``value`` is a
certified lower bound of the norm of the sampled plant).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from proofs_check import hinf_norm

from .augment import (
    augment_for_position_feedback,
    augment_for_state_feedback,
    augment_for_velocity_feedback,
)
from .model import PlantVertex
from .result import Design
from .spec import Feedback

_AUGMENT = {Feedback.POSITION: augment_for_position_feedback,
            Feedback.VELOCITY: augment_for_velocity_feedback, Feedback.STATE: augment_for_state_feedback}
_LOCAL_STARTS = 3
_LOCAL_EVALUATIONS = 60
_MAX_CORNERS = 64


@dataclass(frozen=True)
class SearchSpace:
    """The plants of a design as a function of ``u`` in the unit cube."""

    design: Design
    names: tuple[str, ...]
    lows: np.ndarray
    highs: np.ndarray
    kind: str                    # "box" | "simplex"

    @classmethod
    def of(cls, design: Design) -> SearchSpace:
        par = design.spec.plant.parametric
        if par is not None and par.interval_names:
            names = tuple(par.interval_names)
            lows = np.array([par.parameters[k][0] for k in names])
            highs = np.array([par.parameters[k][1] for k in names])
            return cls(design, names, lows, highs, "box")
        N = len(design.spec.plant.vertices)
        names = tuple(f"beta{i + 1}" for i in range(N))
        return cls(design, names, np.zeros(N), np.ones(N), "simplex")

    @property
    def dim(self) -> int:
        return len(self.names)

    def where(self, u: np.ndarray) -> dict[str, float]:
        """The physical parameter values (or simplex weights) of ``u``."""
        if self.kind == "box":
            return dict(zip(self.names, map(float, self.lows + u * (self.highs - self.lows)), strict=True))
        s = float(np.sum(u))
        beta = u / s if s > 0 else np.full(len(u), 1.0 / len(u))
        return dict(zip(self.names, map(float, beta), strict=True))

    def plant(self, u: np.ndarray) -> PlantVertex:
        plant = self.design.spec.plant
        point = self.where(np.clip(u, 0.0, 1.0))
        if self.kind == "box":
            assert plant.parametric is not None
            return plant.parametric.evaluate(point)
        return plant.at([point[k] for k in self.names])

    def loop(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Design closed loop ``(A - B K, H, C - D K, G)`` of the augmented plant at ``u`` (Eq. (6))."""
        a, K = _AUGMENT[self.design.spec.feedback](self.plant(u)), self.design.K
        return a.A - a.B @ K, a.H, a.C - a.D @ K, a.G


def _eigenvalues(loop) -> np.ndarray:
    return np.linalg.eigvals(loop[0])


def worst_value(quantity: str, loop) -> float:
    """The quantity at one closed loop, signed so that LARGER is worse (decay rate is negated)."""
    if quantity == "hinf":
        return float(hinf_norm(*loop).value)
    lam = _eigenvalues(loop)
    if quantity == "decay-rate":
        return float(np.max(lam.real))
    if quantity == "spectral-radius":
        return float(np.max(np.abs(lam)))
    if quantity == "sector-angle":
        if np.max(lam.real) >= 0:
            return 90.0 + float(np.max(lam.real))
        return float(np.max(np.degrees(np.arctan2(np.abs(lam.imag), -lam.real))))
    raise ValueError(f"unknown quantity {quantity!r}")


def _starts(space: SearchSpace, starts: int, seed: int) -> np.ndarray:
    sobol = qmc.Sobol(space.dim, scramble=True, seed=seed)
    points = sobol.random_base2(max(0, math.ceil(math.log2(max(starts, 1)))))[:max(starts, 1)]
    if 2 ** space.dim <= _MAX_CORNERS:
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=space.dim)))
        points = np.vstack([corners, points, np.full((1, space.dim), 0.5)])
    return points


def search_worst(space: SearchSpace, quantity: str, starts: int = 32, seed: int = 0
                 ) -> tuple[float, dict[str, float], int]:
    """``(worst value, where, evaluations)``; the value is in the quantity's own sign (decay rate as
    ``-max Re lambda``)."""
    count = 0

    def f(u: np.ndarray) -> float:
        nonlocal count
        count += 1
        value = worst_value(quantity, space.loop(np.clip(u, 0.0, 1.0)))
        return -value if math.isfinite(value) else -1e300

    points = _starts(space, starts, seed)
    values = np.array([f(u) for u in points])
    best_u, best = points[int(np.argmin(values))], float(np.min(values))
    for i in np.argsort(values)[:_LOCAL_STARTS]:
        res = minimize(f, points[i], method="Nelder-Mead", bounds=[(0.0, 1.0)] * space.dim,
                       options={"maxfev": _LOCAL_EVALUATIONS, "xatol": 1e-6, "fatol": 1e-12})
        if res.fun < best:
            best, best_u = float(res.fun), np.clip(res.x, 0.0, 1.0)
    value = -best if best > -1e300 else math.inf
    if quantity == "decay-rate":
        value = -value
    return value, space.where(best_u), count


def describe(space: SearchSpace) -> dict[str, Any]:
    return {"kind": space.kind, "names": list(space.names), "lows": space.lows.tolist(),
            "highs": space.highs.tolist()}
