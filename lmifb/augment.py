"""Augmented design systems of the paper, one named step each (plant vertex -> design vertex).

Equation numbers refer to the paper cited in README.md.

* :func:`augment_for_position_feedback`, Eqs. (18)-(21): :math:`x_{tp} = [x; u]`, designed input
  :math:`\\dot u`,

  .. math:: A_{tp} = \\begin{bmatrix} A & B \\\\ 0 & 0 \\end{bmatrix},\\;
            B_{tp} = \\begin{bmatrix} 0 \\\\ I \\end{bmatrix},\\; H_{tp} = [H; 0],\\;
            C_{tp} = [C\\; D],\\; D_{tp} = 0.

* :func:`augment_for_velocity_feedback`, Eqs. (37)-(38): :math:`x_{tv} = [x; z]`, :math:`\\dot z = -u`,

  .. math:: A_{tv} = \\begin{bmatrix} A & 0 \\\\ 0 & 0 \\end{bmatrix},\\;
            B_{tv} = \\begin{bmatrix} B \\\\ -I \\end{bmatrix},\\; H_{tv} = [H; 0],\\;
            C_{tv} = [C\\; 0],\\; D_{tv} = D.

* :func:`augment_for_state_feedback`: the plant itself (Eq. (5), the baseline).
"""

from __future__ import annotations

import numpy as np

from .model import PlantVertex, PolytopicPlant
from .spec import Feedback


def augment_for_position_feedback(v: PlantVertex) -> PlantVertex:
    """Design vertex ``(A_tp, B_tp, H_tp, C_tp, D_tp, G)`` of Eqs. (19)-(20)."""
    n, m = v.B.shape
    return PlantVertex(
        A=np.block([[v.A, v.B], [np.zeros((m, n + m))]]),            # Eq. (20)
        B=np.vstack([np.zeros((n, m)), np.eye(m)]),                   # Eq. (20)
        H=np.vstack([v.H, np.zeros((m, v.H.shape[1]))]),
        C=np.hstack([v.C, v.D]), D=np.zeros((v.C.shape[0], m)), G=v.G)


def augment_for_velocity_feedback(v: PlantVertex) -> PlantVertex:
    """Design vertex ``(A_tv, B_tv, H_tv, C_tv, D_tv, G)`` of Eqs. (37)-(38)."""
    n, m = v.B.shape
    return PlantVertex(
        A=np.block([[v.A, np.zeros((n, m))], [np.zeros((m, n + m))]]),  # Eq. (38)
        B=np.vstack([v.B, -np.eye(m)]),                                  # Eq. (38)
        H=np.vstack([v.H, np.zeros((m, v.H.shape[1]))]),
        C=np.hstack([v.C, np.zeros((v.C.shape[0], m))]), D=v.D, G=v.G)


def augment_for_state_feedback(v: PlantVertex) -> PlantVertex:
    """The plant vertex itself: ``u = -K x`` (Eq. (5))."""
    return v


_AUGMENT = {Feedback.POSITION: augment_for_position_feedback,
            Feedback.VELOCITY: augment_for_velocity_feedback,
            Feedback.STATE: augment_for_state_feedback}


def augment(plant: PolytopicPlant, feedback: Feedback) -> tuple[PlantVertex, ...]:
    """Design vertices of ``plant`` for ``feedback`` (one per plant vertex)."""
    return tuple(_AUGMENT[feedback](v) for v in plant.vertices)


def augmented_state_names(plant: PolytopicPlant, feedback: Feedback) -> tuple[str, ...]:
    """Names of the design state: ``x`` then ``u`` (position) or ``z`` (velocity)."""
    if feedback is Feedback.POSITION:
        return plant.state_names + plant.input_names
    if feedback is Feedback.VELOCITY:
        return plant.state_names + tuple(f"z{i + 1}" for i in range(plant.m))
    return plant.state_names
