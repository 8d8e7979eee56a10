"""Closed-loop eigenvalues in the region S(alpha, r, theta) of Eq. (13): vertices, simplex grid, physical box.

Equation numbers refer to the paper in ``../shared/paper/``. The design closed loop is
``A_aug,i - B_aug,i K`` (Eq. (6); augmentation of Eqs. (18)-(21) / (37)-(38)). Every eigenvalue ``s``
must satisfy ``Re s < -alpha`` (alpha null -> 0: Hurwitz), ``|s| < r`` and ``|Im s| < -Re s tan(theta)``.

Margin: the smallest distance of an eigenvalue to the boundary of the region, signed (negative if the
eigenvalue lies outside). Tolerance: from verified discs (issue 11; :mod:`._eig_enclosure`, Gershgorin's
theorem on the similarity ``V^{-1} A V`` bounded rigorously, Rump, Acta Numerica 2010) that hold every
eigenvalue of every loop within ``F`` of ``A - B K`` (``F`` the entrywise bound of the forming error
and of the scope's radii); :func:`decide_margins` passes a loop only if every disc lies inside the
region and fails it only if a connected component of discs lies wholly outside. A defective loop gets
wide discs (or Gershgorin's discs of the loop itself) and comes out inconclusive, never a false pass.

Vertex eigenvalues are necessary conditions only; the LMI families prove the region on the polytope.
``poles-grid`` samples the simplex (vertices, edge lattices, Dirichlet interior points), ``poles-box``
the physical parameter box of ``plant.parametric`` (which can leave the polytope when an entry is not
multi-affine in the parameters). ``hinf-grid`` samples the H-infinity norm on a small grid.
"""

from __future__ import annotations

import math

import numpy as np

from ._check import Check, Status, classify
from ._data import Region, ResultData, Vertex
from ._eig_enclosure import Enclosure, enclose_eigenvalues
from ._expr import evaluate_matrix
from .augment import augment, augment_radius, batched_closed_loop
from .grids import box_samples, simplex_grid
from .scope import expression_source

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


_SFMIN = float(np.finfo(float).tiny) / EPS * 2.0   # LAPACK gebal's sfmin2 and sfmax2
_SFMAX = 1.0 / _SFMIN


def _balance_scales(A: np.ndarray) -> np.ndarray:
    """Powers of two ``s`` (``(k, n)``) of LAPACK ``dgebal`` without permutation, every loop of the
    stack at once: for each index in turn, the power of two that brings the 2-norms of its column
    and row within a factor 2, applied when it reduces their sum by 5 %, until no index changes."""
    k, n, _ = A.shape
    A = A.copy()
    s = np.ones((k, n))
    for _ in range(100):
        changed = False
        for i in range(n):
            c, r = np.linalg.norm(A[:, :, i], axis=1), np.linalg.norm(A[:, i, :], axis=1)
            ca, ra = np.abs(A[:, :, i]).max(axis=1), np.abs(A[:, i, :]).max(axis=1)
            f = np.ones(k)
            live = (c > 0) & (r > 0)
            for _ in range(2200):                   # f *= 2 while c < r / 2, f /= 2 while c / 2 >= r
                cf, rf = c * f, r / f
                up = (live & (cf < rf / 2) & (np.maximum(f, np.maximum(cf, ca * f)) < _SFMAX)
                      & (np.minimum(rf / 2, ra / f) > _SFMIN))
                down = (live & ~up & (cf / 2 >= rf) & (np.maximum(rf, ra / f) < _SFMAX)
                        & (np.minimum(np.minimum(f, cf / 2), ca * f) > _SFMIN))
                if not (up.any() or down.any()):
                    break
                f = np.where(up, f * 2, np.where(down, f / 2, f))
            si = s[:, i]
            apply = (live & (c * f + r / f < 0.95 * (c + r))
                     & ~((f < 1) & (si < 1) & (f * si <= _SFMIN / 2))
                     & ~((f > 1) & (si > 1) & (si >= _SFMAX * 2 / f)))
            if apply.any():
                changed = True
                g = np.where(apply, f, 1.0)
                s *= np.where(np.arange(n) == i, g[:, None], 1.0)
                A[:, i, :] /= g[:, None]
                A[:, :, i] *= g[:, None]
        if not changed:
            break
    return s


def balanced(Acl: np.ndarray, forming: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray | None]:
    """``D^-1 A D`` for every loop of the stack, ``D`` a diagonal of powers of two (LAPACK's balancing
    without permutation, :func:`_balance_scales`): a similarity, exact in floating point, so the
    eigenvalues are those of the loop itself; an entrywise error bound ``F`` becomes ``D^-1 F D``
    exactly. A change of units of the plant is such a similarity, so margins and tolerances computed
    on balanced loops do not depend on the units (issue 10.3). Non-finite loops are left as they are."""
    finite = np.all(np.isfinite(Acl), axis=(1, 2))
    s = np.ones(Acl.shape[:2])
    if finite.any():
        s[finite] = _balance_scales(Acl[finite])
    out = Acl / s[:, :, None] * s[:, None, :]
    fout = None if forming is None else forming / s[:, :, None] * s[:, None, :]
    return out, fout


def _margin_error(centers: np.ndarray, region: Region) -> np.ndarray:
    """A-priori bound of the rounding of :func:`region_margin` at ``centers`` (a few ulps of the
    magnitudes it combines: ``arctan2``, ``sin`` and the products are correctly rounded to ~1 ulp)."""
    scale = np.abs(centers) + abs(region.alpha or 0.0) + (region.radius or 0.0)
    return 16.0 * EPS * scale


def decide_margins(enclosure: Enclosure, region: Region) -> tuple[np.ndarray, np.ndarray]:
    """Margin and tolerance of each loop from its verified discs, such that :func:`~._check.classify`
    gives the sound verdict.

    The region is convex and :func:`region_margin` ``m`` is 1-Lipschitz, so a disc ``(c_i, rho_i)``
    lies inside S when ``m(c_i) > rho_i`` and wholly outside when ``m(c_i) < -rho_i`` (``rho_i`` here
    includes the rounding of ``m``). With ``M = min_i m(c_i)``:

    * pass iff every disc is inside: tolerance ``M - min_i (m_i - rho_i)`` (``>= rho`` of the worst
      eigenvalue), so that ``M > tol`` exactly when ``min_i (m_i - rho_i) > 0``;
    * fail only if a connected component of discs lies wholly outside (it holds as many eigenvalues
      as discs): tolerance the smallest radius of such a disc, which is ``< -M``;
    * otherwise inconclusive: tolerance ``max(M - min_i (m_i - rho_i), -M) >= |M|``.
    """
    m = region_margin(enclosure.centers, region)
    with np.errstate(invalid="ignore"):
        rho = enclosure.radii + _margin_error(enclosure.centers, region)
        rho = rho * (1.0 + 4 * EPS)
        M = m.min(axis=1)
        tol = M - (m - rho).min(axis=1)
        outside = m + rho < 0
    some = np.flatnonzero(outside.any(axis=1))
    if some.size:
        sub = Enclosure(enclosure.eigenvalues[some], enclosure.centers[some], enclosure.radii[some],
                        enclosure.verified[some])
        proved = sub.components_within(outside[some])
        tol[some] = np.where(proved.any(axis=1), np.where(proved, rho[some], np.inf).min(axis=1),
                             np.maximum(tol[some], -M[some]))
    return M, tol


def eig_margins(Acl: np.ndarray, region: Region, forming: np.ndarray | None = None):
    """Eigenvalues, margins and tolerances of a stack ``(k, n, n)`` of closed loops.

    ``forming`` is an entrywise bound ``(k, n, n)`` on the distance of the true loops to ``Acl``. The
    loops are balanced by an exact power-of-two similarity (:func:`balanced`); the verified discs of
    :func:`~._eig_enclosure.enclose_eigenvalues` (Gershgorin on ``V^{-1} A V``, each disc weighted by
    the eigenvalue's own distance to the boundary) enclose every eigenvalue of every loop within
    ``forming``, and :func:`decide_margins` turns them into a margin and a tolerance."""
    Ab, Fb = balanced(Acl, forming)
    enclosure = enclose_eigenvalues(Ab, Fb, widths=lambda c: region_margin(c, region))
    margins, tols = decide_margins(enclosure, region)
    return enclosure.eigenvalues, margins, tols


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
    if data.radii is not None:   # the scope's enclosure of the vertex plants
        rad = [augment_radius(data.feedback, r) for r in data.radii]
        forming = forming + np.stack([r.A + r.B @ np.abs(data.K) for r in rad])
    w, margins, tols = eig_margins(Acl, data.region, forming)
    return [_point_check(f"poles.v{i + 1}", "poles", f"closed-loop eigenvalues in S(alpha, r, theta) at vertex {i + 1}",
                         w[i], margins[i], tols[i], {"region": data.region.__dict__})
            for i in range(len(aug))]


def check_poles_realized(data: ResultData) -> list[Check]:
    """Family ``poles``: eigenvalues of the *realized* loop -- the plant at every vertex wired to the
    stored controller ``(Ac, Bc, Cc, Dc)``, the matrices that are implemented and exported -- lie in
    S(alpha, r, theta). The design loop's checks prove the gain ``K``; this one proves the loop that
    is built, independently of how far the stored controller is from the change of variables of
    ``K`` (the equivalence checks compare them within rounding-derived thresholds, and a loop of a
    huge gain can move a pole across the boundary inside such a threshold). Not run when the stored
    controller does not fit (``equivalence.realization`` fails then)."""
    from .equivalence import realized_controller

    c = realized_controller(data)
    if c is None:
        return []
    size = data.n + c["Ac"].shape[0]      # without the omega states (omega' = w: rows of zeros)
    with np.errstate(invalid="ignore", over="ignore"):     # a non-finite controller: infinite discs
        loops, forming = _realized_loops(data, c, size)
    w, margins, tols = eig_margins(np.stack(loops), data.region, np.stack(forming))
    return [_point_check(f"poles.realized.v{i + 1}", "poles", "realized-loop eigenvalues (plant and "
                         f"the stored Ac, Bc, Cc, Dc) in S(alpha, r, theta) at vertex {i + 1}",
                         w[i], margins[i], tols[i], {"region": data.region.__dict__})
            for i in range(len(loops))]


def _realized_loops(data: ResultData, c: dict[str, np.ndarray], size: int):
    """The realized loops at the vertices and entrywise bounds of their forming error."""
    from .equivalence import realized_loop

    loops, forming = [], []
    for i, v in enumerate(data.vertices):
        A_r = realized_loop(data, v, c)[0][:size, :size]
        # A_r = [[A + B Dc Px, B Cc], [Bc Px, Ac]]: the selections Px are exact, the products with B
        # are sums of m terms; the scope's radii bound the vertex plant itself
        F = np.abs(np.hstack([c["Dc"] @ _measurement_rows(data), c["Cc"]]))
        bound = np.zeros((size, size))
        bound[:data.n] = (data.m + 1) * EPS * (np.abs(v.B) @ F)
        if data.radii is not None:
            r = data.radii[i]
            bound[:data.n, :data.n] += r.A
            bound[:data.n] += r.B @ F
        loops.append(A_r)
        forming.append(bound + EPS * np.abs(A_r))
    return loops, forming


def _measurement_rows(data: ResultData) -> np.ndarray:
    """``Px`` of the measurements ``y_m = Px x + ...`` (:func:`~.equivalence.realized_loop`)."""
    from .equivalence import _measurement_maps

    return _measurement_maps(data)[0]


def _stack_loops(data: ResultData, beta: np.ndarray) -> np.ndarray:
    aug = np.stack([augment(data.feedback, v).A - augment(data.feedback, v).B @ data.K
                    for v in data.vertices])
    return np.einsum("kv,vij->kij", beta, aug)  # affine in beta, Eq. (4)


def _grid_check(cid: str, family: str, title: str, w, margins, tols, extra_of) -> Check:
    """One check for a stack: the smallest margin among the failed loops, else among the undecided,
    else among all (a passed grid needs every loop passed, not only the one of smallest margin)."""
    status = np.array([classify(float(m), float(t)) for m, t in zip(margins, tols, strict=True)])
    undecided = int(np.sum(status == Status.INCONCLUSIVE))
    for level in (Status.FAIL, Status.INCONCLUSIVE, Status.PASS):
        chosen = np.flatnonzero(status == level)
        if chosen.size:
            worst = int(chosen[np.argmin(np.nan_to_num(margins[chosen], nan=-np.inf))])
            break
    extra = {"n_points": len(margins), "n_undecided": undecided, **extra_of(worst)}
    return _point_check(cid, family, title, w[worst], margins[worst], tols[worst], extra)


def check_poles_grid(data: ResultData, n_points: int = 2000) -> list[Check]:
    """Family ``poles-grid``: eigenvalues on a dense simplex grid (vectorized, sampled evidence)."""
    beta = simplex_grid(len(data.vertices), n_points)
    w, margins, tols = eig_margins(_stack_loops(data, beta), data.region)
    return [_grid_check("poles-grid", "poles-grid", "eigenvalues in S(alpha, r, theta) on a simplex grid",
                        w, margins, tols, lambda k: {"worst_beta": beta[k]})]


def box_plants(data: ResultData, values: dict[str, np.ndarray],
               exprs: dict[str, list[list[str]]]) -> dict[str, np.ndarray]:
    """Plant matrices evaluated from the expressions at the given parameter points."""
    k = len(next(iter(values.values()))) if values else 1
    shapes = {"A": (data.n, data.n), "B": (data.n, data.m), "H": (data.n, data.p),
              "C": (data.ny, data.n), "D": (data.ny, data.m), "G": (data.ny, data.p)}
    return {f: evaluate_matrix(exprs.get(f, []), values, s, k) for f, s in shapes.items()}


def _realized_margins(data: ResultData, plants: dict[str, np.ndarray], count: int):
    """Eigenvalue margins of the realized loop (plant + stored controller) at the first points."""
    from .equivalence import expected_controller, realized_loop, stored_controller

    try:
        c = stored_controller(data, {k: v.shape for k, v in expected_controller(data).items()})
    except np.linalg.LinAlgError:
        return None
    if isinstance(c, str):
        return None
    k = min(count, plants["A"].shape[0])
    size = data.n + c["Ac"].shape[0]   # the omega states (omega' = w) are outside the loop: their
    loops = np.stack([realized_loop(data, Vertex(**{f: plants[f][i] for f in "ABHCDG"}), c)[0]
                      [:size, :size] for i in range(k)])   # rows are zero, eigenvalues 0
    return eig_margins(loops, data.region)


def check_poles_box(data: ResultData, budget: int = 1000, realized_points: int = 300) -> list[Check]:
    """Family ``poles-box``: eigenvalues of the design loop and of the realized loop on samples of
    the physical parameter box (evidence), when the plant is given by expressions."""
    source = expression_source(data)
    if source is None:
        return []
    bounds, exprs = source
    values = box_samples(bounds, budget)
    plants = box_plants(data, values, exprs)
    Acl = batched_closed_loop(data.feedback, plants["A"], plants["B"], data.K)
    w, margins, tols = eig_margins(Acl, data.region)

    def extra(k: int) -> dict:
        return {"worst_parameters": {p: float(v[k]) for p, v in values.items()},
                "note": "sampled evidence on the physical box (the proof is the LMIs on the scope)"}
    checks = [_grid_check("poles-box", "poles-box", "eigenvalues in S(alpha, r, theta) on samples of "
                          "the physical box (design loop)", w, margins, tols, extra)]
    if data.feedback != "state":
        realized = _realized_margins(data, plants, realized_points)
        if realized is not None:
            w_r, m_r, t_r = realized
            checks.append(_grid_check("poles-box.realized", "poles-box", "eigenvalues in S(alpha, r, "
                                      "theta) on samples of the physical box (realized loop)",
                                      w_r, m_r, t_r, extra))
    return checks
