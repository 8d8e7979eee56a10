"""What to design: feedback structure, pole region S(alpha, r, theta), objective, limits, solver.

Equation numbers refer to the paper in ``../shared/paper/``. The region is Eq. (13); the objectives are
Theorem 1 (``hinf``: minimize mu = gamma**2 of LMI (12)), the region alone with a bound on the gain
(``min-gain``), or pure feasibility (``feasible``). ``gain_bound`` keeps the closed-loop spectral radius
below ``r_b`` with one more LMI (15) (Chilali-Gahinet disk, a design device, not a claim): ``"auto"``
takes ``r_b = GAIN_BOUND_FACTOR * max(rho(A_i), alpha, 1)`` (:func:`auto_pole_radius`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import DesignFileError
from .model import DEFAULT_MAX_VERTICES, MAX_VERTICES_LIMIT, PolytopicPlant, Scope


class Feedback(enum.Enum):
    """Which signals the implemented controller measures."""

    POSITION = "position"   # Eqs. (17)-(34): positions only, design on (A_tp, B_tp)
    VELOCITY = "velocity"   # Eqs. (35)-(41): velocities only, design on (A_tv, B_tv)
    STATE = "state"         # Eq. (5): full state, the baseline


class Objective(enum.Enum):
    HINF = "hinf"
    MIN_GAIN = "min-gain"
    FEASIBLE = "feasible"


@dataclass(frozen=True)
class Region:
    """S(alpha, r, theta) of Eq. (13); ``None`` leaves that constraint out."""

    alpha: float | None = None
    radius: float | None = None
    theta_deg: float | None = None

    def problems(self, path: str = "$.region") -> list[tuple[str, str]]:
        """Every inconsistency of the region (also checked by the JSON Schema for files)."""
        out = []
        if self.alpha is not None and not (math.isfinite(self.alpha) and self.alpha >= 0):
            out.append((f"{path}.alpha", f"must be >= 0, got {self.alpha}"))
        if self.radius is not None and not (math.isfinite(self.radius) and self.radius > 0):
            out.append((f"{path}.radius", f"must be > 0, got {self.radius}"))
        if self.theta_deg is not None and not (0 < self.theta_deg < 90):
            out.append((f"{path}.theta_deg", f"must be in (0, 90) degrees, got {self.theta_deg}"))
        if self.alpha is not None and self.radius is not None and self.alpha >= self.radius:
            out.append((path, f"empty region: the half-plane Re(s) < -{self.alpha} does not meet "
                              f"the disk |s| < {self.radius} (need alpha < radius)"))
        return out

    def families(self) -> list[str]:
        return [name for name, value in (("alpha", self.alpha), ("radius", self.radius),
                                         ("theta", self.theta_deg)) if value is not None]

    def to_json(self) -> dict[str, float | None]:
        return {"alpha": self.alpha, "radius": self.radius, "theta_deg": self.theta_deg}


GAIN_BOUND_FACTOR = 10.0   # r_auto = 10 max(rho(A_i), alpha, 1): see docs/design-format.md "gain_bound"


def auto_pole_radius(spectral_radius: float, alpha: float | None) -> float:
    """``r_auto = 10 max(rho, alpha, 1)``: a closed loop one decade faster than the fastest of the
    plant's own modes, the required decay rate and 1 rad per time unit. Without a bound, minimizing
    ``gamma`` (or a region alone) may drive the gain to infinity (a free-free plant reached a pole at
    -2.8e6); a decade above the plant's and the region's speeds is what an actuator can follow."""
    return GAIN_BOUND_FACTOR * max(float(spectral_radius), float(alpha or 0.0), 1.0)


@dataclass(frozen=True)
class SolverOptions:
    name: str = "CLARABEL"
    epsilon: float = 1e-6          # relative strictness margin of every LMI (scaled problem)
    timeout_s: float | None = None
    scaling: bool = True

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "epsilon": self.epsilon, "timeout_s": self.timeout_s,
                "scaling": self.scaling}


@dataclass(frozen=True, eq=False)
class DesignSpec:
    """A validated design problem (what ``design.json`` describes)."""

    name: str
    plant: PolytopicPlant
    feedback: Feedback
    region: Region = Region()
    objective: Objective = Objective.MIN_GAIN
    u_max: tuple[float, ...] | None = None
    initial_state: tuple[float, ...] | None = None   # |x_j(0)| <= b_j: the set the input limits hold for
    disturbance_energy: float | None = None        # ||w||_2^2 <= W (needs the H-inf LMI (12))
    solver: SolverOptions = SolverOptions()
    gain: np.ndarray | None = None      # audit mode: K_tp / K_tv / K given by the user
    gain_source: str | None = None
    simulations: tuple[dict[str, Any], ...] = field(default_factory=tuple)
    description: str = ""
    scope: Scope | None = None          # None: the plant's (box for a parametric plant, else polytope)
    max_vertices: int = DEFAULT_MAX_VERTICES
    source_sha256: str | None = None    # of the canonical design.json; None when built from Python objects
    certificate: str = "common"         # "common" (Theorems 1-2) | "parameter-dependent" (docs/proofs.md)
    gain_bound: float | str | None = "auto"   # bound r_b on the closed-loop |lambda|: "auto", a number, None

    def __post_init__(self) -> None:
        own = self.plant.parametric.scope if self.plant.parametric is not None else Scope.POLYTOPE
        if self.scope is None:
            object.__setattr__(self, "scope", own)
        elif Scope(self.scope) is not own:
            raise DesignFileError([("$.scope", f"'{Scope(self.scope).value}' differs from the plant's scope "
                                               f"'{own.value}' (build the plant with the same scope)")])
        if not (self.gain_bound is None or self.gain_bound == "auto"
                or (isinstance(self.gain_bound, (int, float)) and math.isfinite(self.gain_bound)
                    and self.gain_bound > 0)):
            raise DesignFileError([("$.gain_bound", f"must be 'auto', a number > 0 or null, got "
                                                    f"{self.gain_bound!r}")])
        if not 1 <= self.max_vertices <= MAX_VERTICES_LIMIT:
            raise DesignFileError([("$.max_vertices", f"must be in 1..{MAX_VERTICES_LIMIT}, "
                                                      f"got {self.max_vertices}")])

    @property
    def mode(self) -> str:
        return "audit" if self.gain is not None else "synthesis"

    @property
    def n_aug(self) -> int:
        return self.plant.n + (0 if self.feedback is Feedback.STATE else self.plant.m)

    def to_json(self) -> dict[str, Any]:
        """The normalized ``design`` block of results.json."""
        return {"feedback": self.feedback.value, "objective": self.objective.value,
                "region": self.region.to_json(), "mode": self.mode,
                "limits": self._limits_json(),
                "solver": self.solver.to_json(), "description": self.description,
                "gain_source": self.gain_source, "scenarios": list(self.simulations),
                "scope": Scope(self.scope).value, "max_vertices": self.max_vertices,
                "source_sha256": self.source_sha256, "gain_bound": self.gain_bound}

    def _limits_json(self) -> dict[str, Any] | None:
        """``design.limits``: ``u_max`` and, when stated, the set the limits are proved for."""
        if self.u_max is None:
            return None
        out: dict[str, Any] = {"u_max": list(self.u_max)}
        if self.initial_state is not None:
            out["initial_state"] = list(self.initial_state)
        if self.disturbance_energy is not None:
            out["disturbance_energy"] = self.disturbance_energy
        return out
