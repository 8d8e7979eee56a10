"""Benchmark task 1: synthesis scaling on mass-spring-damper chains (:mod:`chains`).

Equation numbers refer to the paper cited in README.md. For each configuration (vertices x actuators
x feedback) and setting (:mod:`cases`), q grows through :data:`Q_VALUES` and stops at the first size that
is not certified within its budget (:func:`cap_for`: 60 s, 180 s for q >= 30, the targets of the scale
issue); the record says why (infeasible vs numerical). :data:`TARGET_CONFIGS` are the configurations
of those targets (one actuator at the end, 2 and 4 vertices, position and velocity feedback), swept
with :data:`TARGET_SETTINGS` side by side in the same run.
"""

from __future__ import annotations

import itertools
from typing import Any

from cases import capped_record, certified
from chains import chain_design

Q_VALUES = (1, 2, 3, 5, 8, 10, 15, 20, 30)
MIN_Q = {2: 1, 4: 2, 8: 3}
GRID_SETTINGS = ("naive-clarabel", "lmifb-clarabel")
SOLVER_SETTINGS = ("naive-clarabel", "lmifb-default", "lmifb-clarabel",
                   "lmifb-scs", "lmifb-cvxopt", "naive-scs")
SOLVER_CONFIGS = ((2, "end", "state"), (2, "end", "position"))
TARGET_CONFIGS = ((2, "end", "position"), (2, "end", "velocity"), (4, "end", "position"),
                  (4, "end", "velocity"))
TARGET_SETTINGS = ("lmifb-default", "naive-clarabel", "naive-sdpa")


def cap_for(q: int) -> float:
    """The budget of one design: 60 s up to q = 20 (n_aug = 41), 180 s for q = 30."""
    return 180.0 if q >= 30 else 60.0


def configurations() -> list[tuple[int, str, str]]:
    return list(itertools.product((2, 4, 8), ("end", "all"), ("position", "velocity", "state")))


def sweep(vertices: int, actuators: str, feedback: str, setting: str,
          q_values: tuple[int, ...] = Q_VALUES) -> list[dict[str, Any]]:
    """Records for growing q; the last record is the first failure (if any)."""
    out = []
    for q in q_values:
        if q < MIN_Q[vertices]:
            continue
        doc = chain_design(q, vertices, actuators, feedback, timeout_s=None)
        rec = capped_record(doc, setting, cap_for(q))
        rec.update(q=q, n=2 * q, vertices=vertices, actuators=actuators, feedback=feedback,
                   setting=setting)
        out.append(rec)
        if not certified(rec):
            break
    return out
