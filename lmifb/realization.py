"""From the designed full-state gain to the implemented controller: the paper's change of variables.

Equation numbers refer to the paper cited in README.md. The plant has ``d' = S v + E w`` (canonical:
``S = I``, ``E = 0``); ``omega = integral of w`` is the exogenous position (the road height ``z_r`` of the
Quanser suspension).

**Position feedback** (Eqs. (27)-(34), generalized). The design law is ``u' = -K1 d - K2 v - K3 u``
(Eq. (18)). Because ``v = S^{-1}(d' - E w)``, with ``L = K2 S^{-1}`` the state

.. math:: z = u + L (d - E\\omega) \\qquad \\text{(generalizes Eq. (28))}

obeys ``z' = u' + K2 v = -K1 d - K3 u``, hence

.. math::

    \\dot z = (-K_1 + K_3 L) d - K_3 z - K_3 L E \\omega \\quad (34), \\qquad
    u = z - L d + L E \\omega \\quad (32),

with ``z(0) = u(0) + L (d(0) - E omega(0))`` (33); the paper's choice ``u(0) = -L(d(0) - E omega(0))`` gives
``z(0) = 0``. Measurements: ``y_m = [d; omega]`` (``omega`` only if ``E != 0``).

**Velocity feedback** (Eqs. (35)-(41), Fig. 5). The design law is ``u = -K_tv [d; v; z]`` with
``z' = -u`` and ``K_tv = [K3 K1, K3 K2, -K3]`` (Eq. (41)), i.e. ``u = K3 (z - K1 d - K2 v)``. With
``g = z - K1 d``, ``g' = -u - K1 (S v + E w)``:

.. math::

    \\dot g = -K_3 g + (K_3 K_2 - K_1 S) v - K_1 E w, \\qquad u = K_3 g - K_3 K_2 v,

with ``g(0) = z(0) - K1 d(0)``. Measurements: ``y_m = [v; w]`` (``w`` only if ``E != 0``).

**State feedback**: ``u = -K x`` (Eq. (5)).

:func:`design_to_realized` is the change of variables as a matrix ``T`` (``[x; xi; omega] = T [x; u|z;
omega]``) and :func:`realized_to_design` its inverse, so that the equivalence can be pointed at.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import AssumptionError
from .model import PolytopicPlant
from .spec import Feedback


@dataclass(frozen=True, eq=False)
class RealizedController:
    """``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m`` with named measurements."""

    kind: Feedback
    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    measurements: tuple[str, ...]
    measurement_kind: tuple[str, ...]
    state_names: tuple[str, ...]
    initialization: dict[str, str]

    def statespace(self) -> Any:
        """The controller as a python-control ``StateSpace`` (inputs ``y_m``, outputs ``u``)."""
        import control

        if self.Ac.shape[0] == 0:
            return control.ss([], [], [], self.Dc, inputs=list(self.measurements))
        return control.ss(self.Ac, self.Bc, self.Cc, self.Dc, inputs=list(self.measurements),
                          states=list(self.state_names))

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "Ac": self.Ac.tolist(), "Bc": self.Bc.tolist(),
                "Cc": self.Cc.tolist(), "Dc": self.Dc.tolist(), "nc": int(self.Ac.shape[0]),
                "measurements": list(self.measurements), "measurement_kind": list(self.measurement_kind),
                "state_names": list(self.state_names), "initialization": dict(self.initialization)}


def split_gain(K: np.ndarray, feedback: Feedback, q: int, m: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(K1, K2, K3)``: position Eq. (21); velocity Eq. (41) (``K3 = -K[:, n:]``, needs ``K3``
    invertible); state ``K = [K1 K2]`` and ``K3 = None``."""
    n = 2 * q
    if feedback is Feedback.POSITION:
        return K[:, :q], K[:, q:n], K[:, n:]
    if feedback is Feedback.STATE:
        return K[:, :q], K[:, q:], None
    K3 = -K[:, n:]
    s = np.linalg.svd(K3, compute_uv=False)
    if s[-1] <= 1e-12 * max(s[0], 1e-300):
        raise AssumptionError(f"velocity realization needs K3 = -K_tv[:, n:] invertible (Eq. (41)); "
                              f"its singular values are {np.array2string(s, precision=3)}")
    K1 = np.linalg.solve(K3, K[:, :q])
    K2 = np.linalg.solve(K3, K[:, q:n])
    return K1, K2, K3


def realize_position_feedback(K: np.ndarray, plant: PolytopicPlant) -> RealizedController:
    """Position-only controller of Eqs. (31)-(34) (general ``S``, ``E``; see module docstring)."""
    q, m = plant.q, plant.m
    K1, K2, K3 = split_gain(K, Feedback.POSITION, q, m)
    assert K3 is not None   # split_gain returns None only for state feedback
    L = np.linalg.solve(plant.S.T, K2.T).T                      # L = K2 S^-1
    E, has_e = plant.E, bool(np.any(plant.E))
    Bc = [-K1 + K3 @ L] + ([-K3 @ L @ E] if has_e else [])       # Eq. (34)
    Dc = [-L] + ([L @ E] if has_e else [])                        # Eq. (32)
    meas = plant.state_names[:q] + (_omega_names(plant) if has_e else ())
    kinds = ("position",) * q + (("exogenous-position",) * plant.p if has_e else ())
    rule = ("z(0) = u(0) + K2 S^-1 (d(0) - E omega(0)) (Eq. (33)); paper's choice "
            "u(0) = -K2 S^-1 (d(0) - E omega(0)) gives z(0) = 0")
    return RealizedController(Feedback.POSITION, -K3, np.hstack(Bc), np.eye(m), np.hstack(Dc), meas,
                              kinds, tuple(f"z{i + 1}" for i in range(m)),
                              {"rule": rule, "default": "z(0) = 0"})


def realize_velocity_feedback(K: np.ndarray, plant: PolytopicPlant) -> RealizedController:
    """Velocity-only controller of Fig. 5 (general ``S``, ``E``; see module docstring)."""
    q, m = plant.q, plant.m
    K1, K2, K3 = split_gain(K, Feedback.VELOCITY, q, m)
    assert K3 is not None   # split_gain returns None only for state feedback
    has_e = bool(np.any(plant.E))
    Bc = [K3 @ K2 - K1 @ plant.S] + ([-K1 @ plant.E] if has_e else [])
    Dc = [-K3 @ K2] + ([np.zeros((m, plant.p))] if has_e else [])
    meas = plant.state_names[q:] + (plant.disturbance_names if has_e else ())
    kinds = ("velocity",) * q + (("exogenous",) * plant.p if has_e else ())
    rule = ("g(0) = z(0) - K1 d(0) (Fig. 5); with z(0) = 0 this needs d(0); "
            "g(0) = 0 without d(0) corresponds to z(0) = K1 d(0), a transient that decays at the "
            "closed-loop rate")
    return RealizedController(Feedback.VELOCITY, -K3, np.hstack(Bc), K3, np.hstack(Dc), meas, kinds,
                              tuple(f"g{i + 1}" for i in range(m)),
                              {"rule": rule, "default": "g(0) = -K1 d(0) (z(0) = 0)"})


def realize_state_feedback(K: np.ndarray, plant: PolytopicPlant) -> RealizedController:
    """``u = -K x`` (Eq. (5)): a static controller measuring the whole state."""
    m, n = K.shape
    return RealizedController(Feedback.STATE, np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), -K,
                              plant.state_names, ("position",) * plant.q + ("velocity",) * plant.q, (),
                              {"rule": "static gain u = -K x", "default": "none"})


def _omega_names(plant: PolytopicPlant) -> tuple[str, ...]:
    return tuple(f"int({w})" for w in plant.disturbance_names)


def realize(K: np.ndarray, plant: PolytopicPlant, feedback: Feedback) -> RealizedController:
    """The implemented controller for ``feedback``."""
    return {Feedback.POSITION: realize_position_feedback, Feedback.VELOCITY: realize_velocity_feedback,
            Feedback.STATE: realize_state_feedback}[feedback](K, plant)


def design_to_realized(K: np.ndarray, plant: PolytopicPlant, feedback: Feedback) -> np.ndarray:
    """``T`` with ``[x; xi; omega] = T [x; u or z; omega]`` (``omega`` rows only for position, E != 0)."""
    q, m, n = plant.q, plant.m, plant.n
    K1, K2, _ = split_gain(K, feedback, q, m)
    if feedback is Feedback.STATE:
        return np.eye(n)
    has_e = feedback is Feedback.POSITION and bool(np.any(plant.E))
    p = plant.p if has_e else 0
    T = np.eye(n + m + p)
    if feedback is Feedback.POSITION:
        L = np.linalg.solve(plant.S.T, K2.T).T
        T[n:n + m, :q] = L                                        # z = u + L d - L E omega
        if has_e:
            T[n:n + m, n + m:] = -L @ plant.E
    else:
        T[n:n + m, :q] = -K1                                      # g = z - K1 d
    return T


def realized_to_design(K: np.ndarray, plant: PolytopicPlant, feedback: Feedback) -> np.ndarray:
    """Inverse of :func:`design_to_realized` (unit lower block-triangular, so exact)."""
    T = design_to_realized(K, plant, feedback)
    Tinv = 2 * np.eye(T.shape[0]) - T                             # T = I + N with N^2 = 0
    return Tinv
