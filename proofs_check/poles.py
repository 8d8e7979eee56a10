"""Closed-loop eigenvalues in the region S(alpha, r, theta) of Eq. (13): vertices, simplex grid, physical box.

Equation numbers refer to the paper in ``../shared/paper/``. The design closed loop is
``A_aug,i - B_aug,i K`` (Eq. (6); augmentation of Eqs. (18)-(21) / (37)-(38)). Every eigenvalue ``s``
must satisfy ``Re s < -alpha`` (alpha null -> 0: Hurwitz), ``|s| < r`` and ``|Im s| < -Re s tan(theta)``.

Margin: the smallest distance of an eigenvalue to the boundary of the region, signed (negative if the
eigenvalue lies outside). Tolerance (Bauer-Fike): ``kappa_2(V) (4 n eps ||A_cl||_F + ||F||_F)`` with
``V`` the computed eigenvector matrix (unit columns) and ``F`` the entrywise bound on the error of forming
``A - B K``; a defective or nearly defective loop therefore comes out inconclusive, never a false pass.

Vertex eigenvalues are necessary conditions only; the LMI families prove the region on the polytope.
``poles-grid`` samples the simplex (vertices, edge lattices, Dirichlet interior points), ``poles-box``
the physical parameter box of ``plant.parametric`` (which can leave the polytope when an entry is not
multi-affine in the parameters). ``hinf-grid`` samples the H-infinity norm on a small grid.
"""

from __future__ import annotations

import math

import numpy as np

from ._check import Check
from ._data import Region, ResultData
from ._expr import evaluate_matrix
from .augment import augment

EPS = np.finfo(float).eps


def region_margin(eigs: np.ndarray, region: Region) -> np.ndarray:
    """Signed distance of each eigenvalue to the boundary of S(alpha, r, theta), Eq. (13)."""
    x, y = eigs.real, np.abs(eigs.imag)
    margin = -(region.alpha or 0.0) - x
    if region.radius is not None:
        margin = np.minimum(margin, region.radius - np.abs(eigs))
    if region.theta_deg is not None:
        phi = np.arctan2(y, -x)  # angle from the negative real axis
        gap = np.clip(math.radians(region.theta_deg) - phi, -np.pi / 2, np.pi / 2)
        margin = np.minimum(margin, np.abs(eigs) * np.sin(gap))
    return margin


def batched_closed_loop(kind: str, A: np.ndarray, B: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``A_aug - B_aug K`` for a stack of plants ``A (k, n, n)``, ``B (k, n, m)``."""
    k, n, m = B.shape
    if kind == "state":
        return A - B @ K
    top_u = B if kind == "position" else np.zeros((k, n, m))
    Aa = np.concatenate([np.concatenate([A, top_u], axis=2), np.zeros((k, m, n + m))], axis=1)
    low = np.broadcast_to(np.eye(m) if kind == "position" else -np.eye(m), (k, m, m))
    Ba = np.concatenate([np.zeros((k, n, m)) if kind == "position" else B, low], axis=1)
    return Aa - Ba @ K


def eig_margins(Acl: np.ndarray, region: Region, forming: np.ndarray | None = None):
    """Eigenvalues, margins and Bauer-Fike tolerances of a stack ``(k, n, n)`` of closed loops."""
    w, V = np.linalg.eig(Acl)
    with np.errstate(all="ignore"):
        kappa = np.linalg.cond(V)
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    n = Acl.shape[-1]
    size = 4 * n * EPS * np.linalg.norm(Acl, axis=(1, 2))
    if forming is not None:
        size = size + forming
    margins = region_margin(w, region).min(axis=1)
    return w, margins, kappa * size


def _point_check(cid: str, family: str, title: str, w: np.ndarray, margin: float, tol: float,
                 extra: dict) -> Check:
    evidence = {"eigenvalues": w, "spectral_abscissa": float(np.max(w.real)),
                "spectral_radius": float(np.max(np.abs(w))), **extra}
    return Check.from_margin(cid, family, title, float(margin), float(tol), evidence)


def check_poles(data: ResultData) -> list[Check]:
    """Family ``poles``: eigenvalues of the design closed loop at every vertex lie in S(alpha, r, theta)."""
    aug = [augment(data.feedback, v) for v in data.vertices]
    A = np.stack([a.A for a in aug])
    B = np.stack([a.B for a in aug])
    Acl = A - B @ data.K
    forming = (np.abs(B) @ np.abs(data.K)) * (data.m + 1) * EPS + np.abs(Acl) * EPS
    w, margins, tols = eig_margins(Acl, data.region, np.linalg.norm(forming, axis=(1, 2)))
    return [_point_check(f"poles.v{i + 1}", "poles", f"closed-loop eigenvalues in S(alpha, r, theta) at vertex {i + 1}",
                         w[i], margins[i], tols[i], {"region": data.region.__dict__})
            for i in range(len(aug))]


def simplex_grid(N: int, n_points: int, seed: int = 0) -> np.ndarray:
    """Points of the unit simplex: vertices, a lattice on every edge, Dirichlet interior points."""
    eye = np.eye(N)
    if N == 1:
        return eye
    pairs = [(i, j) for i in range(N) for j in range(i + 1, N)]
    budget = max(n_points - N, 0)
    per_edge = max(1, min(budget // (2 * len(pairs)) if N > 2 else budget, 200))
    t = np.linspace(0, 1, per_edge + 2)[1:-1, None]
    edges = [t * eye[i] + (1 - t) * eye[j] for i, j in pairs]
    points = np.vstack([eye, *edges])
    if N > 2 and n_points > len(points):
        rng = np.random.default_rng(seed)
        points = np.vstack([points, rng.dirichlet(np.ones(N), n_points - len(points))])
    return points


def _stack_loops(data: ResultData, beta: np.ndarray) -> np.ndarray:
    aug = np.stack([augment(data.feedback, v).A - augment(data.feedback, v).B @ data.K
                    for v in data.vertices])
    return np.einsum("kv,vij->kij", beta, aug)  # affine in beta, Eq. (4)


def _grid_check(cid: str, family: str, title: str, w, margins, tols, extra_of) -> Check:
    worst = int(np.argmin(margins))
    undecided = int(np.sum(np.abs(margins) <= tols))
    extra = {"n_points": len(margins), "n_undecided": undecided, **extra_of(worst)}
    return _point_check(cid, family, title, w[worst], margins[worst], tols[worst], extra)


def check_poles_grid(data: ResultData, n_points: int = 2000) -> list[Check]:
    """Family ``poles-grid``: eigenvalues on a dense simplex grid (vectorized, sampled evidence)."""
    beta = simplex_grid(len(data.vertices), n_points)
    w, margins, tols = eig_margins(_stack_loops(data, beta), data.region)
    return [_grid_check("poles-grid", "poles-grid", "eigenvalues in S(alpha, r, theta) on a simplex grid",
                        w, margins, tols, lambda k: {"worst_beta": beta[k]})]


def box_grid(parametric: dict, budget: int) -> dict[str, np.ndarray]:
    """Lattice of the physical box (corners and edges included); fixed parameters are broadcast."""
    names = list(parametric.get("interval_parameters") or [])
    params = parametric.get("parameters") or {}
    levels = max(2, int(math.floor(budget ** (1.0 / max(len(names), 1)))))
    axes = [np.linspace(float(params[p]["min"]), float(params[p]["max"]), levels) for p in names]
    mesh = [g.ravel() for g in np.meshgrid(*axes, indexing="ij")] if names else []
    k = mesh[0].size if mesh else 1
    values = {p: mesh[i] for i, p in enumerate(names)}
    for p, spec in params.items():
        if p not in values:
            values[p] = np.full(k, float(spec["value"] if "value" in spec else spec["min"]))
    return values


def box_plants(data: ResultData, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Plant matrices evaluated from ``plant.parametric.expressions`` at the given parameter points."""
    expr = data.parametric["expressions"]
    k = len(next(iter(values.values())))
    shapes = {"A": (data.n, data.n), "B": (data.n, data.m), "H": (data.n, data.p),
              "C": (data.ny, data.n), "D": (data.ny, data.m), "G": (data.ny, data.p)}
    return {f: evaluate_matrix(expr.get(f, []), values, s, k) for f, s in shapes.items()}


def _vertex_consistency(data: ResultData) -> Check:
    corners = data.parametric.get("vertex_parameters") or []
    fixed = box_grid(data.parametric, 1)
    values = {p: np.array([c.get(p, fixed[p][0]) for c in corners], dtype=float) for p in fixed}
    worst = math.inf if len(corners) != len(data.vertices) else 0.0
    if corners and worst == 0.0:
        plants = box_plants(data, values)
        for f, stack in plants.items():
            ref = np.stack([getattr(v, f) for v in data.vertices])
            scale = max(1.0, float(np.max(np.abs(ref), initial=0.0)))
            worst = max(worst, float(np.max(np.abs(stack - ref), initial=0.0)) / scale)
    return Check.from_margin("consistency.parametric", "consistency",
                             "expressions at the vertex parameters reproduce the stored vertices",
                             1e-9 - worst, 0.0, {"relative_difference": worst, "threshold": 1e-9})


def check_poles_box(data: ResultData, budget: int = 1000) -> list[Check]:
    """Family ``poles-box`` (+ ``consistency.parametric``) when ``plant.parametric`` is present."""
    if not data.parametric or not data.parametric.get("expressions"):
        return []
    values = box_grid(data.parametric, budget)
    plants = box_plants(data, values)
    Acl = batched_closed_loop(data.feedback, plants["A"], plants["B"], data.K)
    w, margins, tols = eig_margins(Acl, data.region)
    affine = data.parametric.get("affine") or {}
    leaves = not all(affine.values())

    def extra(k: int) -> dict:
        return {"worst_parameters": {p: float(v[k]) for p, v in values.items()},
                "box_leaves_polytope": leaves,
                "note": ("some entries are not affine in the parameters: the box is only sampled"
                         if leaves else "entries affine in each parameter: the box maps into the polytope")}
    return [_vertex_consistency(data),
            _grid_check("poles-box", "poles-box", "eigenvalues in S(alpha, r, theta) on the physical box",
                        w, margins, tols, extra)]


def _hinf_over(loops: list[tuple], gamma: float, cid: str, labels) -> Check:
    from .hinf import hinf_norm
    norms = [hinf_norm(*loop) for loop in loops]
    values = np.array([h.value if h.stable else math.inf for h in norms], dtype=float)
    worst = int(np.argmax(values))
    margin = (gamma - values[worst]) / gamma
    rtol = max(float(getattr(norms[worst], "rtol", 1e-9)), 1e-12)
    return Check.from_margin(cid, "hinf-grid", f"sampled H-infinity norm below gamma ({cid})", margin,
                             rtol * values[worst] / gamma if math.isfinite(values[worst]) else 0.0,
                             {"gamma": gamma, "max_norm": values[worst], "n_points": len(loops),
                              "worst_point": labels(worst)})


def check_hinf_grid(data: ResultData, n_points: int = 50) -> list[Check]:
    """Family ``hinf-grid``: H-infinity norm on <= ``n_points`` simplex (and box) points, when gamma is set."""
    gamma = data.gamma if data.gamma is not None else (math.sqrt(data.mu) if data.mu else None)
    if gamma is None or data.p == 0 or data.ny == 0:
        return []
    beta = simplex_grid(len(data.vertices), n_points, seed=1)[:n_points]
    aug = [augment(data.feedback, v) for v in data.vertices]
    loops = []
    for b in beta:
        A, Bm, H, C, D = (sum(bi * getattr(a, f) for bi, a in zip(b, aug, strict=True)) for f in "ABHCD")
        G = sum(bi * v.G for bi, v in zip(b, data.vertices, strict=True))
        loops.append((A - Bm @ data.K, H, C - D @ data.K, G))
    checks = [_hinf_over(loops, gamma, "hinf-grid.simplex", lambda k: {"beta": beta[k]})]
    if data.parametric and data.parametric.get("expressions"):
        values = box_grid(data.parametric, n_points)
        pl = box_plants(data, values)
        Acl = batched_closed_loop(data.feedback, pl["A"], pl["B"], data.K)
        box_loops = [_box_loop(data, pl, Acl, k) for k in range(Acl.shape[0])]
        checks.append(_hinf_over(box_loops, gamma, "hinf-grid.box",
                                 lambda k: {p: float(v[k]) for p, v in values.items()}))
    return checks


def _box_loop(data: ResultData, pl: dict, Acl: np.ndarray, k: int) -> tuple:
    from ._data import Vertex
    v = Vertex(**{f: pl[f][k] for f in "ABHCDG"})
    a = augment(data.feedback, v)
    return (Acl[k], a.H, a.C - a.D @ data.K, a.G)
