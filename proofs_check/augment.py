"""The checker's own construction of the design and realized closed loops (independent of lmifb).

Equation numbers refer to the paper in ``../shared/paper/``. From the plant vertex and the gain only:

* position feedback, Eqs. (18)-(21): ``A_tp = [[A, B], [0, 0]]``, ``B_tp = [0; I]``, ``H_tp = [H; 0]``,
  ``C_tp = [C, D]``, ``D_tp = 0``;
* velocity feedback, Eqs. (37)-(38): ``A_tv = [[A, 0], [0, 0]]``, ``B_tv = [B; -I]``, ``H_tv = [H; 0]``,
  ``C_tv = [C, 0]``, ``D_tv = D``;
* state feedback, Eq. (5): the plant itself.

Closed loop (Eq. (6)): ``A_cl = A_aug - B_aug K``, ``C_cl = C_aug - D_aug K``, ``H_cl = H_aug``, ``G_cl = G``.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from ._data import Vertex


def augment(kind: str, v: Vertex) -> Vertex:
    """Augmented design system of one plant vertex for ``kind`` in position/velocity/state."""
    n, m = v.B.shape
    ny = v.C.shape[0]
    if kind == "state":
        return v
    if kind == "position":
        A = np.block([[v.A, v.B], [np.zeros((m, n)), np.zeros((m, m))]])
        B = np.vstack([np.zeros((n, m)), np.eye(m)])
        C = np.hstack([v.C, v.D])
        D = np.zeros((ny, m))
    elif kind == "velocity":
        A = np.block([[v.A, np.zeros((n, m))], [np.zeros((m, n)), np.zeros((m, m))]])
        B = np.vstack([v.B, -np.eye(m)])
        C = np.hstack([v.C, np.zeros((ny, m))])
        D = v.D.copy()
    else:
        raise ValueError(f"unknown feedback kind {kind!r}")
    H = np.vstack([v.H, np.zeros((m, v.H.shape[1]))])
    return Vertex(A=A, B=B, H=H, C=C, D=D, G=v.G.copy())


def augment_radius(kind: str, r: Vertex) -> Vertex:
    """Entrywise bounds on the augmented matrices from entrywise bounds ``r`` on the plant's.

    The augmentation only places plant blocks next to constant blocks (0, I, -I), which are exact, so
    the bound of each augmented entry is the bound of the plant entry it copies (or 0)."""
    a = augment(kind, r)
    B = np.zeros_like(a.B)
    if kind == "velocity":
        B[: r.B.shape[0]] = r.B
    elif kind == "state":
        B = a.B
    return Vertex(A=a.A, B=B, H=a.H, C=a.C, D=a.D, G=a.G)


def closed_loop(kind: str, v: Vertex, K: np.ndarray) -> Vertex:
    """Design closed loop ``(A_aug - B_aug K, H_aug, C_aug - D_aug K, G)``; ``B`` and ``D`` of the
    returned vertex are the (unchanged) input matrices, kept for reference."""
    a = augment(kind, v)
    return Vertex(A=a.A - a.B @ K, B=a.B, H=a.H, C=a.C - a.D @ K, D=a.D, G=a.G)


def batched_closed_loop(kind: str, A: np.ndarray, B: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``A_aug - B_aug K`` for a stack of plants ``A (k, n, n)``, ``B (k, n, m)`` (the batched form
    of :func:`augment` followed by :func:`closed_loop`)."""
    k, n, m = B.shape
    if kind == "state":
        return A - B @ K
    top_u = B if kind == "position" else np.zeros((k, n, m))
    Aa = np.concatenate([np.concatenate([A, top_u], axis=2), np.zeros((k, m, n + m))], axis=1)
    low = np.broadcast_to(np.eye(m) if kind == "position" else -np.eye(m), (k, m, m))
    Ba = np.concatenate([np.zeros((k, n, m)) if kind == "position" else B, low], axis=1)
    return Aa - Ba @ K


def convex_combination(vertices: tuple[Vertex, ...] | list[Vertex], beta: np.ndarray) -> Vertex:
    """Plant at the point ``beta`` of the unit simplex, Eq. (3)."""
    beta = np.asarray(beta, dtype=float)
    fields = ("A", "B", "H", "C", "D", "G")
    out = {f: cast(np.ndarray, sum(b * getattr(v, f) for b, v in zip(beta, vertices, strict=True)))
           for f in fields}
    return Vertex(**out)
