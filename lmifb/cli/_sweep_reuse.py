"""One compiled LMI problem per worker for the points of a region sweep (alpha, r, theta).

Equation numbers refer to the paper cited in README.md. The region values of Theorem 2 (Eqs. (14)-(16))
are ``cvxpy.Parameter`` s of :class:`lmifb.LmiProblem`, so the points of a sweep that differ only in
alpha, r or theta are one problem with other parameter values (DPP): it is compiled once per worker and
re-solved per point, in fixed coordinates and without the centring phase.

Which coordinates: a fresh :func:`lmifb.synthesis.synthesize` solves twice, the second time in coordinates
where the first Lyapunov matrix has a unit diagonal (balanced coordinates cannot see the directions in
which ``X`` must be large, e.g. the suspension's force state). The shared problem takes the coordinates
of one *reference* point of the group (its middle point in grid order, fixed by :func:`reference_points`
before any worker starts), so the compiled problem, and every answer from it, is the same in every
worker whatever points it ran before: ``sweep.json`` does not depend on the executor.

When the centring can be skipped: the centring moves the certificate off the boundary of the feasible
set so that the checker's margins are not inside their error bounds. A re-used point is kept only when
the design passes lmifb's self-check *and* proofs_check certifies it; a point whose re-solve is not
'optimal', fails the self-check or is not certified is designed again by a fresh ``synthesize``
(exactly the path without re-use) and that answer stands, so re-use never makes a sweep's answer worse.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from lmifb import LmiProblem

REGION_KEYS = ("alpha", "radius", "theta_deg")
GAMMA_RTOL = 1e-2          # the reference point re-solved must reproduce the fresh gamma within this
DIAGONAL_SPREAD = 1e3      # largest max/min of diag(X) in the solver's coordinates kept for a re-use
_CACHE_SIZE = 8
_CACHE: dict[str, SweepProblem | None] = {}   # per process: reference -> compiled problem (None: no re-use)


class NotOptimal(Exception):
    """The re-solve did not end 'optimal': the point is designed fresh (never diagnosed here)."""


class SweepProblem(LmiProblem):
    """:class:`lmifb.LmiProblem` solved in one phase (no centring); a status other than 'optimal'
    raises :class:`NotOptimal` so that synthesis stops before its infeasibility diagnosis."""

    bound_radius: float | None = None      # the gain bound's radius it was compiled with

    def solve(self, region: Any, solver: str = "CLARABEL", timeout_s: float | None = None,
              backoff: float = 0.01) -> Any:
        raw = super().solve(region, solver, timeout_s, backoff=0.0)
        if raw.status != "optimal":
            raise NotOptimal(raw.status)
        return raw


def reference_points(points: list[dict[str, Any]]) -> list[dict[str, Any] | None]:
    """For every point, the reference point of its group (same point but for the region values), or
    None when the group has a single point (nothing to re-use)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    keys = []
    for p in points:
        key = json.dumps({k: v for k, v in p.items() if k not in REGION_KEYS and not k.startswith("_")},
                         sort_keys=True)
        groups.setdefault(key, []).append(p)
        keys.append(key)
    chosen = {key: group[len(group) // 2] for key, group in groups.items() if len(group) > 1}
    return [None if key not in chosen else {k: v for k, v in chosen[key].items() if not k.startswith("_")}
            for key in keys]


def shared_problem(reference_doc: dict[str, Any]) -> SweepProblem | None:
    """The compiled problem of the group whose reference point has the design document
    ``reference_doc`` in this process (built on first use), or None when the reference point cannot
    be designed or its re-solve does not reproduce it."""
    key = json.dumps(reference_doc, sort_keys=True)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.clear()
        _CACHE[key] = _build(reference_doc)
    return _CACHE[key]


def _build(reference_doc: dict[str, Any]) -> SweepProblem | None:
    from lmifb.augment import augment
    from lmifb.design_file import load_design
    from lmifb.errors import LmifbError
    from lmifb.lmis.input_limits import input_limit_set
    from lmifb.synthesis import lmi_families, synthesize

    spec = load_design(reference_doc)
    if spec.gain is not None or spec.certificate != "common":
        return None
    try:
        fresh = synthesize(spec)
    except LmifbError:
        return None
    vertices, families, bound = augment(spec.plant, spec.feedback), lmi_families(spec), gain_bound_radius(spec)

    def problem(t: np.ndarray | None) -> SweepProblem:
        return SweepProblem(vertices, spec.objective, families, spec.solver.epsilon, spec.solver.scaling, t=t,
                            input_limits=input_limit_set(spec), **({} if bound is None else {"gain_radius": bound}))

    t = _unit_diagonal_coordinates(problem(None), spec) if spec.solver.scaling else None
    if spec.solver.scaling and t is None:
        return None
    shared = problem(t)
    shared.bound_radius = bound
    again = _solve_on(shared, spec)
    if again is None or (fresh.gamma is not None and (again.gamma is None
                                                      or again.gamma > fresh.gamma * (1 + GAMMA_RTOL))):
        return None         # these coordinates do not reproduce the reference point: no re-use
    return shared


def _unit_diagonal_coordinates(balanced: SweepProblem, spec: Any) -> np.ndarray | None:
    """The coordinates of a fresh synthesis' second solve: the balanced problem solved once, then the
    state scaled so that its Lyapunov matrix has a unit diagonal (``lmifb.synthesis``); None when the
    balanced solve is not 'optimal' (the retries of a fresh synthesis are not repeated here)."""
    try:
        raw = LmiProblem.solve(balanced, spec.region, spec.solver.name, spec.solver.timeout_s, backoff=0.0)
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        return None
    if raw.status != "optimal" or raw.X is None:
        return None
    d = np.sqrt(np.clip(np.diag(raw.X), 1e-300, None))
    return np.clip(d / np.exp(np.mean(np.log(d))), 1e-8, 1e8)


def _solve_on(problem: SweepProblem, spec: Any) -> Any | None:
    """``synthesize(spec, problem=problem)`` (self-checked), or None when it fails or when the solution
    leaves the coordinates' range: a Lyapunov matrix whose diagonal spreads over more than
    :data:`DIAGONAL_SPREAD` in the solver's coordinates is where fixed coordinates end 'optimal' short
    of the optimum (the reason a fresh synthesis re-scales), so the point is designed fresh."""
    from lmifb.errors import LmifbError
    from lmifb.synthesis import synthesize

    try:
        found = synthesize(spec, problem=problem)
    except (LmifbError, NotOptimal, ArithmeticError, ValueError, np.linalg.LinAlgError):
        return None
    diagonal = np.diag(np.asarray(problem.X.value, dtype=float))
    if not np.all(diagonal > 0) or diagonal.max() > DIAGONAL_SPREAD * diagonal.min():
        return None
    return found


def reused_design(reference_doc: dict[str, Any] | None, spec: Any) -> Any | None:
    """The point ``spec`` designed on the shared problem of its group (``reference_doc``: the design
    document of the group's reference point), self-checked by synthesize; None when there is no
    shared problem or the re-solve failed (the caller then designs the point fresh)."""
    if reference_doc is None or spec.gain is not None or spec.certificate != "common":
        return None
    problem = shared_problem(reference_doc)
    if problem is None or gain_bound_radius(spec) != problem.bound_radius:
        return None             # the gain bound is a fixed LMI of the compiled problem, not a parameter
    return _solve_on(problem, spec)


def gain_bound_radius(spec: Any) -> float | None:
    """The radius of the synthesis' gain bound for ``spec`` (``lmifb.synthesis.gain_radius``; None
    without a bound, or in versions of lmifb that have none)."""
    from lmifb import synthesis

    radius_of = getattr(synthesis, "gain_radius", None)
    return None if radius_of is None else radius_of(spec)


def clear() -> None:
    """Forget the compiled problems of this process (tests)."""
    _CACHE.clear()
