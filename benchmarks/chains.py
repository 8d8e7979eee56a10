"""Mass-spring-damper chains as lmifb design dicts (benchmark task 1).

Equation numbers refer to the paper cited in README.md. A chain of ``q`` unit masses joined by unit
springs and light dampers (mass 1 tied to the wall), state ``x = [d; v]`` (Eq. (1) with ``S = I``,
``E = 0``). A disturbance force acts on mass 1, the performance output is the position of mass ``q`` and ``0.1 u``.
Uncertain masses take ``[0.8, 1.2]`` (kg); 1, 2 or 3 uncertain masses give 2, 4 or 8 vertices.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

STIFFNESS, DAMPING, MASS_RANGE, CONTROL_WEIGHT = 1.0, 0.05, (0.8, 1.2), 0.1


def uncertain_masses(q: int, vertices: int) -> list[int]:
    """Indices of the uncertain masses: the last one, then the first, then the middle one."""
    count = {2: 1, 4: 2, 8: 3}[vertices]
    picks = [q - 1, 0, q // 2]
    out: list[int] = []
    for i in picks:
        if i not in out:
            out.append(i)
    if len(out) < count:
        raise ValueError(f"q = {q} has no {count} distinct uncertain masses")
    return out[:count]


def chain_matrices(masses: np.ndarray, actuators: str) -> dict[str, np.ndarray]:
    """``A, B, H, C, D, G`` of a chain with the given masses (``actuators``: ``end`` or ``all``)."""
    q = len(masses)
    K = np.zeros((q, q))
    for i in range(q):                        # spring i ties mass i to mass i-1 (the wall for i = 0)
        K[i, i] += STIFFNESS
        if i > 0:
            K[i - 1, i - 1] += STIFFNESS
            K[i, i - 1] -= STIFFNESS
            K[i - 1, i] -= STIFFNESS
    Minv = np.diag(1.0 / masses)
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-Minv @ K, -Minv @ (DAMPING * K)]])
    F = np.eye(q)[:, [q - 1]] if actuators == "end" else np.eye(q)
    B = np.vstack([np.zeros_like(F), Minv @ F])
    H = np.vstack([np.zeros((q, 1)), Minv @ np.eye(q)[:, [0]]])
    m = B.shape[1]
    C = np.zeros((1 + m, 2 * q))
    C[0, q - 1] = 1.0
    D = np.vstack([np.zeros((1, m)), CONTROL_WEIGHT * np.eye(m)])
    return {"A": A, "B": B, "H": H, "C": C, "D": D, "G": np.zeros((1 + m, 1))}


def chain_vertices(q: int, vertices: int, actuators: str) -> list[dict[str, np.ndarray]]:
    """Vertex matrices, lexicographic over the uncertain masses (min before max)."""
    which = uncertain_masses(q, vertices)
    out = []
    for corner in itertools.product(MASS_RANGE, repeat=len(which)):
        masses = np.ones(q)
        masses[which] = corner
        out.append(chain_matrices(masses, actuators))
    return out


def chain_design(q: int, vertices: int = 2, actuators: str = "end", feedback: str = "state",
                 alpha: float = 0.02, timeout_s: float | None = 60.0) -> dict[str, Any]:
    """A design dict (schema ``lmifb/design/v1``, explicit vertices) for :func:`lmifb.load_design`."""
    verts = [{k: v.tolist() for k, v in mats.items()} for mats in chain_vertices(q, vertices, actuators)]
    solver: dict[str, Any] = {} if timeout_s is None else {"timeout_s": timeout_s}
    return {"schema": "lmifb/design/v1",
            "name": f"chain-q{q}-v{vertices}-{actuators}-{feedback}",
            "plant": {"vertices": verts, "positions": q},
            "feedback": feedback, "region": {"alpha": alpha}, "objective": "hinf", "solver": solver}
