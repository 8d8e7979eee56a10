"""Family ``hinf-grid``: the H-infinity norm of the design loop sampled on the simplex and on the box.

Sampled *evidence* (like ``poles-grid``): the proof of ``||T||_inf < gamma`` on the scope is LMI (12)
(:mod:`proofs_check.lmi`). Every norm is computed by :func:`proofs_check.hinf.hinf_norm_many` with its
certified bracket ``[value, (1 + rtol) value]``: a point whose lower bound exceeds gamma (or whose loop
is proved unstable) is a refutation; a loop whose stability cannot be decided, or a bracket that
straddles gamma, is inconclusive, never a pass.
"""

from __future__ import annotations

import math

import numpy as np

from ._check import Check
from ._data import ResultData, Vertex
from .augment import augment, batched_closed_loop
from .grids import box_samples, simplex_grid
from .hinf import hinf_norm_many
from .poles import box_plants
from .scope import expression_source


def _hinf_over(loops: list[tuple], gamma: float, cid: str, labels) -> Check:
    norms = hinf_norm_many(loops)
    title = f"sampled H-infinity norm below gamma ({cid})"
    evidence = {"gamma": gamma, "n_points": len(loops)}
    unstable = [k for k, h in enumerate(norms) if h.stability == "unstable"]
    if unstable:
        return Check.from_margin(cid, "hinf-grid", title, -math.inf, 0.0,
                                 {**evidence, "unstable_point": labels(unstable[0])})
    values = np.array([h.value for h in norms], dtype=float)
    worst = int(np.argmax(values))
    h = norms[worst]
    margin = (gamma - h.value) / gamma
    tol = h.rtol * h.value / gamma if math.isfinite(h.rtol) else math.inf
    undecided = [k for k, n in enumerate(norms) if n.stability == "undecided"]
    if undecided and margin >= -tol:
        return Check.from_margin(cid, "hinf-grid", title, math.nan, 0.0,
                                 {**evidence, "undecided_point": labels(undecided[0]),
                                  "reason": "stability of a sampled loop could not be decided"})
    return Check.from_margin(cid, "hinf-grid", title, margin, tol,
                             {**evidence, "max_norm_lower_bound": h.value, "rtol": h.rtol,
                              "worst_point": labels(worst)})


def check_hinf_grid(data: ResultData, n_points: int = 50) -> list[Check]:
    """H-infinity norm on about ``n_points`` simplex (and box) points, when gamma is set."""
    gamma = data.gamma if data.gamma is not None else (math.sqrt(data.mu) if data.mu else None)
    if gamma is None or gamma <= 0 or data.p == 0 or data.ny == 0:
        return []
    beta = simplex_grid(len(data.vertices), n_points, seed=1)
    aug = [augment(data.feedback, v) for v in data.vertices]
    loops = []
    for b in beta:
        A, Bm, H, C, D = (sum(bi * getattr(a, f) for bi, a in zip(b, aug, strict=True)) for f in "ABHCD")
        G = sum(bi * v.G for bi, v in zip(b, data.vertices, strict=True))
        loops.append((A - Bm @ data.K, H, C - D @ data.K, G))
    checks = [_hinf_over(loops, gamma, "hinf-grid.simplex", lambda k: {"beta": beta[k]})]
    source = expression_source(data)
    if source is not None:
        values = box_samples(source[0], n_points, line_points=3, seed=1)
        pl = box_plants(data, values, source[1])
        Acl = batched_closed_loop(data.feedback, pl["A"], pl["B"], data.K)
        box_loops = [_box_loop(data, pl, Acl, k) for k in range(Acl.shape[0])]
        checks.append(_hinf_over(box_loops, gamma, "hinf-grid.box",
                                 lambda k: {p: float(v[k]) for p, v in values.items()}))
    return checks


def _box_loop(data: ResultData, pl: dict, Acl: np.ndarray, k: int) -> tuple:
    v = Vertex(**{f: pl[f][k] for f in "ABHCDG"})
    a = augment(data.feedback, v)
    return (Acl[k], a.H, a.C - a.D @ data.K, a.G)


__all__ = ["check_hinf_grid"]
