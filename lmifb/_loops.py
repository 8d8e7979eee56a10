"""Closed loops as python-control systems: the design loop and the realized loop.

Equation numbers refer to the paper cited in README.md. Design loop (Eq. (6) on the augmented
system): ``A_aug - B_aug K``. Realized loop: plant ``x' = A x + B u + H w`` with the controller
``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m``; for position feedback with ``E != 0`` the exogenous
position ``omega' = w`` is a state of the loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .spec import Feedback


def loop_matrices(design: Any, vertex: int) -> dict[str, tuple[np.ndarray, ...]]:
    """``{"design": (A, H, C, G), "realized": (A, H, C, G)}`` at ``vertex`` (0-based)."""
    v, a, K = design.spec.plant.vertices[vertex], design.augmented[vertex], design.K
    out: dict[str, tuple[np.ndarray, ...]] = {"design": (a.A - a.B @ K, a.H, a.C - a.D @ K, a.G)}
    out["realized"] = realized_matrices(design, v)
    return out


def realized_matrices(design: Any, v: Any) -> tuple[np.ndarray, ...]:
    plant, c = design.spec.plant, design.controller
    n, q, p = plant.n, plant.q, plant.p
    kind = design.spec.feedback
    has_w_meas = kind is Feedback.VELOCITY and np.any(plant.E)
    has_omega = kind is Feedback.POSITION and np.any(plant.E)
    nc = c.Ac.shape[0]
    no = p if has_omega else 0
    # measurement y_m = Py [x; xi; omega] + Qy w
    Py = np.zeros((c.Bc.shape[1], n + nc + no))
    Qy = np.zeros((c.Bc.shape[1], p))
    if kind is Feedback.POSITION:
        Py[:q, :q] = np.eye(q)
        if has_omega:
            Py[q:, n + nc:] = np.eye(p)
    elif kind is Feedback.VELOCITY:
        Py[:q, q:n] = np.eye(q)
        if has_w_meas:
            Qy[q:, :] = np.eye(p)
    else:
        Py[:, :n] = np.eye(n)
    U = np.hstack([np.zeros((c.Cc.shape[0], n)), c.Cc, np.zeros((c.Cc.shape[0], no))]) + c.Dc @ Py
    Uw = c.Dc @ Qy
    A = np.zeros((n + nc + no, n + nc + no))
    A[:n, :n] = v.A
    A[:n] += v.B @ U
    A[n:n + nc] = np.hstack([np.zeros((nc, n)), c.Ac, np.zeros((nc, no))]) + c.Bc @ Py
    H = np.vstack([v.H + v.B @ Uw, c.Bc @ Qy, np.eye(p)[:no]])
    C = np.hstack([v.C, np.zeros((v.C.shape[0], nc + no))]) + v.D @ U
    G = v.G + v.D @ Uw
    return A, H, C, G


def _ss(A: np.ndarray, H: np.ndarray, C: np.ndarray, G: np.ndarray) -> Any:
    import control

    return control.ss(A, H, C, G)


def design_loop(design: Any, vertex: int) -> Any:
    return _ss(*loop_matrices(design, vertex)["design"])


def realized_loop(design: Any, vertex: int) -> Any:
    return _ss(*loop_matrices(design, vertex)["realized"])
