"""Synthesis: design.json -> LMIs of Theorems 1-2 on the augmented system -> gain -> realization.

Equation numbers refer to the paper in ``../shared/paper/``. The pipeline, each step a function:

1. :func:`lmifb._controllability.check_preconditions` — PBH controllability, ``det(A_i) != 0`` for
   velocity feedback (Theorem 4, Remark 3);
2. :func:`lmifb.augment.augment` — ``(A_tp, B_tp)`` Eqs. (19)-(20) or ``(A_tv, B_tv)`` Eqs. (37)-(38);
3. :class:`lmifb._problem.LmiProblem` — LMIs (12), (14)-(16) with explicit strictness margins;
4. :func:`_self_check` — the solver's "optimal" is not trusted: every LMI is re-evaluated at the
   returned point; a violated LMI is a :class:`SolverError`, never a success;
5. :func:`lmifb.realization.realize` — position-only / velocity-only controller.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ._controllability import check_preconditions
from ._farkas import certificate_document, find_certificate
from ._pdlf_synthesis import synthesize_parameter_dependent
from ._placement import exact_self_check, factored_margin, placed_points
from ._problem import (
    LmiProblem,
    RawSolution,
    mirror_transform,
    performance_scale,
    riccati_scaling,
    riccati_transform,
    state_scaling,
)
from ._solver_choice import order_note, solver_order
from .augment import augment
from .errors import DesignFileError, InfeasibleError, SolverError
from .lmis import alpha_blocks, hinf_blocks, radius_blocks, theta_blocks
from .lmis.input_limits import input_limit_set
from .model import PlantVertex
from .realization import realize, split_gain
from .result import Design, SolverReport
from .spec import DesignSpec, Objective, Region, auto_pole_radius

_INFEASIBLE = {"infeasible", "infeasible_inaccurate"}


def lmi_families(spec: DesignSpec) -> list[str]:
    """LMI families to impose: ``hinf`` for the H-inf objective, then the region's."""
    fam = ["hinf"] if spec.objective is Objective.HINF else []
    return fam + spec.region.families()


def synthesize(spec: DesignSpec, *, solver: str | None = None, timeout_s: float | None = None,
               problem: LmiProblem | None = None) -> Design:
    """Design the robust controller described by ``spec`` (synthesis mode).

    Raises
    ------
    AssumptionError
        uncontrollable vertex, ``det(A_i) = 0`` for velocity feedback, singular ``K3``.
    DesignFileError
        nothing to design (no H-inf data and an empty region).
    InfeasibleError
        the LMIs are infeasible, proved by a dual (Farkas) certificate (``exc.certificate``, checked by
        ``proofs_check.check_infeasibility``); ``culprit`` names the region constraint whose removal helps.
    SolverError
        the solver failed, was inaccurate, timed out, returned a point violating the LMIs, or reported
        infeasibility without a dual certificate.
    """
    t0 = time.perf_counter()
    check_preconditions(spec.plant, spec.feedback)
    design_vertices = augment(spec.plant, spec.feedback)
    families = lmi_families(spec)
    if not families:
        # not an infeasibility (nothing was solved, nothing is proved): the input asks for nothing
        raise DesignFileError([("$.region", "nothing to design: objective has no H-inf data and the region "
                                "is empty; give region.alpha (0 for plain stability), radius or theta_deg")])
    name = solver or spec.solver.name
    timeout = timeout_s or spec.solver.timeout_s
    note = None
    if problem is None:
        # the solver order (lmifb/_solver_choice.py): SDPA when installed, Clarabel, SCS last; every
        # answer is self-checked and certified like any other, an inaccurate one stays inconclusive
        n_aug = design_vertices[0].A.shape[0]
        order, failures = solver_order(solver, name, n_aug), []
        for name in order:
            once = _solve_sdpa_once(spec, design_vertices, families, timeout) if name == "SDPA" else None
            if once is not None and _certifies(design_vertices, families, spec.region, once[1]):
                problem, raw = once
            else:     # the balanced SDPA solve is not repeated: it is the first of the rescaled chain
                problem, raw = _solve_rescaled(spec, design_vertices, families, name, timeout, start=once)
            if raw.status == "optimal" or (raw.status in _INFEASIBLE and name != "SDPA"):
                break                 # Clarabel's infeasible: the dual certificate is looked for below
            failures.append(f"{name} returned '{raw.status[:120]}'")
        assert problem is not None                    # order is never empty
        notes = (order_note(order, name, failures[:len(order) - 1], n_aug),
                 getattr(problem, "solver_note", None))
        note = "; ".join(x for x in notes if x) or None
        if not _certifies(design_vertices, families, spec.region, raw):
            # one controllable vertex without input limits: the LMIs are feasible (pole placement), so
            # a failure here is numerical and a placed point is looked for before any infeasibility proof
            placed = _solve_placed(spec, design_vertices, families, problem, raw)
            if placed is not None:
                raw, name = placed, PLACEMENT
    else:
        raw = problem.solve(spec.region, name, timeout)
    _raise_for_status(raw, spec, design_vertices, families, name, getattr(problem, "t", None))
    assert raw.X is not None and raw.M is not None     # _raise_for_status returned: optimal with X, M
    if raw.X_factor is not None:    # a placed point (X = V V^T, M = K X), checked exactly in _solve_placed;
        assert raw.K is not None     # the reported self-check figure is the float estimate in V's coordinates
        K, worst = raw.K, factored_margin(design_vertices[0], families, spec.region, raw.X_factor, raw.K,
                                          raw.mu)
    else:
        worst = _self_check(design_vertices, families, spec.region, raw)
        K = raw.K if raw.K is not None else np.linalg.solve(raw.X, raw.M.T).T   # K = M X^-1
        # the gain that is implemented must satisfy the LMIs itself (M' = K X), not only (X, M)
        _self_check(design_vertices, families, spec.region, replace(raw, M=K @ raw.X, K=K), "the gain K")
    K1, K2, K3 = split_gain(K, spec.feedback, spec.plant.q, spec.plant.m)
    report = SolverReport(name=name, version=_solver_version(name),
                          status="placed (no SDP)" if name == PLACEMENT else raw.status,
                          solve_time_s=raw.solve_time_s, setup_time_s=problem.build_time_s + raw.setup_time_s,
                          total_time_s=time.perf_counter() - t0, objective_value=raw.objective_value,
                          self_check_max_eig=worst, note="; ".join(x for x in (note, raw.note) if x) or None)
    common = Design(spec=spec, augmented=design_vertices, K=K, K1=K1, K2=K2, K3=K3, X=raw.X, M=raw.M,
                    mu=raw.mu, epsilon=spec.solver.epsilon, families=tuple(families),
                    controller=realize(K, spec.plant, spec.feedback), solver=report,
                    scaling=tuple(1.0 for _ in problem.t) if name == PLACEMENT else tuple(float(x) for x in problem.t),
                    conditioning=conditioning(design_vertices, K, raw.X, getattr(problem, "gain_radius", None)),
                    X_factor=raw.X_factor)
    return common if spec.certificate == "common" else synthesize_parameter_dependent(spec, common, name)


#: the solver report's name for a point from :mod:`lmifb._placement` (no SDP solver answered)
PLACEMENT = "place_poles"


def _solve_placed(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
                  problem: LmiProblem, failed: RawSolution) -> RawSolution | None:
    """The pole-placement point of :mod:`lmifb._placement` when every SDP start failed: one vertex, a
    common certificate, no input limits. Of the candidates that pass the exact self-check
    (:func:`lmifb._placement.exact_self_check`), the smallest ``mu`` (H-inf) or the smallest ``||K||``
    is kept, stored with its factor; ``None`` if none passes."""
    if len(vertices) != 1 or spec.certificate != "common" or input_limit_set(spec) is not None:
        return None
    t0 = time.perf_counter()
    best: tuple[float, RawSolution] | None = None
    for V, X, M, K, mu in placed_points(vertices[0], spec.region, gain_radius(spec), "hinf" in families):
        # decided exactly and stored with its factor (X = V V^T exactly): X is typically too
        # ill-conditioned for a float test, and its rounding need not satisfy the LMIs (a float
        # self-check passed such a rounded point that proofs_check then refuted exactly)
        if not exact_self_check(vertices[0], families, spec.region, V, K, mu):
            continue
        raw = RawSolution("optimal", X, M, mu, None, 0.0, 0.0, PLACEMENT, K=K, X_factor=V)
        score = float(mu) if mu is not None else float(np.linalg.norm(K, 2))
        if best is None or score < best[0]:
            best = (score, raw)
    if best is None:
        return None
    note = (f"every SDP start failed ({failed.solver}: '{failed.status[:80]}'); this point is a pole "
            "placement (scipy.signal.place_poles, method YT) with the eigenvector Lyapunov matrix "
            "X = V V^T, self-checked like any solver's answer" +
            "; decided in exact arithmetic and stored with its factor V (lmi.X_factor)" +
            ("; its H-inf bound is not optimized" if "hinf" in families else ""))
    return replace(best[1], solve_time_s=time.perf_counter() - t0,
                   objective_value=best[1].mu, note=note)


def gain_radius(spec: DesignSpec) -> float | None:
    """The radius ``r_b`` of the gain bound (``spec.gain_bound``, docs/design-format.md), or ``None``
    when there is none or the region's own disk is already at most ``r_b``."""
    if spec.gain_bound is None:
        return None
    if spec.gain_bound == "auto":
        rho = max(float(np.max(np.abs(np.linalg.eigvals(v.A)))) for v in spec.plant.vertices)
        r_b = auto_pole_radius(rho, spec.region.alpha)
    else:
        r_b = float(spec.gain_bound)
    return None if spec.region.radius is not None and spec.region.radius <= r_b else r_b


def _problem(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str], **kw: Any
             ) -> LmiProblem:
    kw.setdefault("scaling", spec.solver.scaling)
    return LmiProblem(vertices, spec.objective if "objective" not in kw else kw.pop("objective"), families,
                      spec.solver.epsilon, input_limits=input_limit_set(spec), gain_radius=gain_radius(spec),
                      **kw)


def _certifies(vertices: tuple[PlantVertex, ...], families: list[str], region: Region,
               raw: RawSolution) -> bool:
    """Whether ``raw`` passes both self-checks of :func:`synthesize` (the point and its gain)."""
    if raw.status != "optimal" or raw.X is None or raw.M is None:
        return False
    try:
        _self_check(vertices, families, region, raw)
        K = raw.K if raw.K is not None else np.linalg.solve(raw.X, raw.M.T).T
        _self_check(vertices, families, region, replace(raw, M=K @ raw.X, K=K), "the gain K")
    except (SolverError, np.linalg.LinAlgError):
        return False
    return True


def _backoff(spec: DesignSpec) -> float:
    """Centring back-off on the objective: ``mu = gamma^2`` within 0.1 % (``gamma`` within 0.05 %) for
    H-inf, whose value is the claim; 1 % for the gain bound of ``min-gain`` and for ``feasible``."""
    return 1e-3 if spec.objective is Objective.HINF else 0.01


def _solve_sdpa_once(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
                     timeout: float | None) -> tuple[LmiProblem, RawSolution] | None:
    """One balanced SDPA solve, kept when it passes the self-check: SDPA's answer carries its own
    optimality certificate (the duality gap, at most 1e-3 or the point is not taken, lmifb/_sdpa.py), so
    the rescaled re-solve of :func:`_solve_rescaled`, which moves a point nearer an optimum it cannot
    measure, would only double the cost (it is ~95 % SDP iterations at n_aug >= 20,
    benchmarks/PROFILES.md). A point that does not pass is the first step of :func:`_solve_rescaled`
    (not solved twice), whose later SDPA solves are not centred either; ``None`` without scaling."""
    if not spec.solver.scaling:
        return None
    first = _problem(spec, vertices, families)
    return first, first.solve(spec.region, "SDPA", timeout, backoff=0.0)


def _solve_rescaled(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
                    solver: str, timeout: float | None,
                    start: tuple[LmiProblem, RawSolution] | None = None) -> tuple[LmiProblem, RawSolution]:
    """Solve in balanced coordinates, then again (with centring) in coordinates where the first
    ``X_hat`` has a unit diagonal: balancing the data cannot see the directions in which the Lyapunov
    matrix must be large (for the suspension the augmented force state, ``X_uu ~ 1e6``), and a solve in
    such coordinates ends 'optimal' far from the optimum. Every candidate is self-checked here: the best
    point that passes the self-check is kept across all the retries (the centred one only if it passes
    too), so an inaccurate re-solve never loses an optimum that certifies."""
    scaling = spec.solver.scaling
    if start is not None:     # the balanced first solve, already done (SDPA once)
        first, raw = start
    else:
        first = _problem(spec, vertices, families)
        raw = first.solve(spec.region, solver, timeout, backoff=0.0 if scaling else _backoff(spec))
    if scaling and not _certifies(vertices, families, spec.region, raw):
        # also on 'infeasible': an infeasibility certificate found in badly scaled coordinates can be
        # numerical; a truly infeasible problem stays infeasible in every scaling.
        first, raw = _retry_scalings(spec, vertices, families, solver, timeout, first, raw)
    if not _certifies(vertices, families, spec.region, raw) and first.gain_radius is not None:
        # the gain bound is a design device: if the bounded problem fails in every start, drop it
        first, raw = _solve_rescaled(replace(spec, gain_bound=None), vertices, families, solver, timeout)
        return first, replace(raw, note=f"the gain bound |lambda| < {gain_radius(spec):.4g} was dropped "
                                        "(no start certified with it)")
    if not scaling or not _certifies(vertices, families, spec.region, raw) or first.T is not None \
            or first.X.value is None or solver == "SDPA":
        # SDPA: its answer carries its duality gap (at most 1e-3, lmifb/_sdpa.py); the centred
        # re-solve would double the cost for margins the point already has (see _solve_sdpa_once)
        return first, raw
    d = np.sqrt(np.clip(np.diag(first.X.value), 1e-12, None)) * first.t
    t = d / np.exp(np.mean(np.log(d)))
    # mu = gamma^2 normalized to 1 by the first optimum: the margin eps is then relative to gamma^2
    g = float(np.sqrt(raw.mu)) if "hinf" in families and raw.mu and first.g == 1.0 else first.g
    second = _problem(spec, vertices, families, t=np.clip(t, 1e-8, 1e8), performance_scale=g)
    raw2 = second.solve(spec.region, solver, timeout, backoff=_backoff(spec))
    second.build_time_s += first.build_time_s
    if not _certifies(vertices, families, spec.region, raw2):
        return first, raw
    return second, replace(raw2, solve_time_s=raw.solve_time_s + raw2.solve_time_s,
                           setup_time_s=raw.setup_time_s + raw2.setup_time_s, K=None, note=raw.note)


def _retry_scalings(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
                    solver: str, timeout: float | None, first: LmiProblem, raw: RawSolution
                    ) -> tuple[LmiProblem, RawSolution]:
    """Other starting scalings when the balanced one fails numerically: balancing cannot see the scale
    of augmented states that couple only through ``B_aug`` (e.g. a plant in millimetres with forces in
    newtons), and the H-inf output scaling ``xi`` may be off by orders of magnitude. The first answer
    that passes the self-check wins; it is certified like any other."""
    starts = [None, riccati_scaling(vertices)]
    for t in starts:
        for factor in ((1e-3, 1e3) if t is None else (1.0, 1e-3, 1e3)):
            if "hinf" not in families and factor != 1.0:
                continue
            try:
                retry = _problem(spec, vertices, families, scaling=True, t=t, xi_factor=factor)
            except ValueError:
                continue
            again = retry.solve(spec.region, solver, timeout, backoff=0.0)
            if _certifies(vertices, families, spec.region, again):
                return retry, again
    g = performance_scale(vertices) if "hinf" in families else 1.0
    if g > 10.0:   # gamma is at least the static gain: keep mu = gamma^2 near 1 for the solver
        retry = _problem(spec, vertices, families, scaling=True, performance_scale=g)
        again = retry.solve(spec.region, solver, timeout, backoff=_backoff(spec))
        if _certifies(vertices, families, spec.region, again):
            return retry, again
    return _solve_transformed(spec, vertices, families, solver, timeout, first, raw)


def _solve_transformed(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
                       solver: str, timeout: float | None, first: LmiProblem, raw: RawSolution
                       ) -> tuple[LmiProblem, RawSolution]:
    """Last starts: full congruences in which a decay-rate certificate is ``X_hat = I``, the Riccati
    one of the alpha-shifted system (:func:`riccati_transform`) and the shift-and-normalize Gramian
    (:func:`mirror_transform`, for a large ``alpha``), each with the margins stated in the solver's and
    then in the original coordinates (``original_margins``). A nearly uncontrollable augmented mode
    (velocity feedback, small ``det(A)``) or a decay rate far beyond the plant's speeds needs a Lyapunov
    matrix far too ill-conditioned for any diagonal scaling; in these coordinates it is near ``I``. ``min-gain``
    that fails in every start is solved once more as ``feasible`` (same LMIs, no gain objective; the
    solver note says so): the claim does not depend on the objective."""
    g = performance_scale(vertices) if "hinf" in families else 1.0
    alpha = spec.region.alpha or 0.0
    objectives = [spec.objective] + ([Objective.FEASIBLE] if spec.objective is Objective.MIN_GAIN else [])
    for objective in objectives:
        starts = [(T, original) for T in (riccati_transform(vertices, alpha), mirror_transform(vertices, alpha))
                  if T is not None and np.all(np.isfinite(T)) for original in (False, True)]
        for T, original in starts:
            try:
                retry = _problem(spec, vertices, families, scaling=True, transform=T, objective=objective,
                                 performance_scale=g if g > 10.0 else 1.0, original_margins=original)
            except (ValueError, np.linalg.LinAlgError):
                continue
            again = retry.solve(spec.region, solver, timeout, backoff=_backoff(spec))
            if _certifies(vertices, families, spec.region, again):
                if objective is not spec.objective:
                    again = replace(again, note=f"'{spec.objective.value}' failed numerically in every "
                                                f"scaling; this point solves '{objective.value}'")
                return retry, again
    return first, raw


def conditioning(vertices: tuple[PlantVertex, ...], K: np.ndarray, X: np.ndarray | None,
                 bound: float | None) -> dict[str, float | None]:
    """What the design asks of its hardware and of the checker (results.json ``conditioning``,
    informational, recomputed by nobody's proof): ``||K||_2``, the largest closed-loop ``|lambda|`` and
    eigenvector condition number over the vertices, ``cond(X)``, and the gain bound ``r_b`` used."""
    lam_max, kappa_v = 0.0, 1.0
    for v in vertices:
        lam, V = np.linalg.eig(v.A - v.B @ K)
        lam_max = max(lam_max, float(np.max(np.abs(lam))))
        V = V / np.linalg.norm(V, axis=0)
        kappa_v = max(kappa_v, float(np.linalg.cond(V)))
    return {"gain_norm": float(np.linalg.norm(K, 2)), "max_abs_pole": lam_max,
            "eigenvector_condition": kappa_v if np.isfinite(kappa_v) else None,
            "cond_X": None if X is None else float(np.linalg.cond(X)), "gain_bound": bound}


def audit(spec: DesignSpec) -> Design:
    """Audit mode: take the user's gain (``spec.gain``, augmented coordinates) without synthesis."""
    if spec.gain is None:
        raise ValueError("audit() needs spec.gain (design.json 'gain': {'K': ...})")
    K = np.array(spec.gain, dtype=float)
    K1, K2, K3 = split_gain(K, spec.feedback, spec.plant.q, spec.plant.m)
    return Design(spec=spec, augmented=augment(spec.plant, spec.feedback), K=K, K1=K1, K2=K2, K3=K3,
                  X=None, M=None, mu=None, epsilon=None, families=tuple(lmi_families(spec)),
                  controller=realize(K, spec.plant, spec.feedback), solver=None, scaling=None,
                  conditioning=conditioning(augment(spec.plant, spec.feedback), K, None, None))


def _raise_for_status(raw: RawSolution, spec: DesignSpec, vertices: tuple[PlantVertex, ...],
                      families: list[str], solver: str, scaling: np.ndarray | None = None) -> None:
    """Infeasible only with a proof: a dual (Farkas) certificate of the homogeneous system
    (:mod:`lmifb._farkas`), attached to the :class:`InfeasibleError`. A solver's 'infeasible' without
    one, 'infeasible_inaccurate', a numerical failure, or "without X it solves" are
    :class:`SolverError` (inconclusive)."""
    if raw.status == "optimal" and raw.X is not None:
        return
    if raw.status in _INFEASIBLE or raw.status.startswith("solver_error"):
        certificate = None
        for start in (state_scaling(vertices), scaling, None):   # balanced first, then as solved, raw
            certificate = find_certificate(vertices, families, spec.region, start, solver="CLARABEL")
            if certificate is not None:
                break
        if certificate is not None:
            culprit = _diagnose(spec, vertices, families, solver)
            hint = f"; removing '{culprit}' makes it feasible" if culprit else ""
            doc = certificate_document(certificate, spec.plant.vertices, spec.feedback.value,
                                       spec.objective.value, spec.region)
            raise InfeasibleError(f"the LMIs of Theorems 1-2 are infeasible ({solver}: {raw.status}; "
                                  f"dual certificate over {', '.join(certificate['families'])}) for "
                                  f"region {spec.region.to_json()}{hint}", culprit=culprit,
                                  status=raw.status, certificate=doc)
    if raw.status in _INFEASIBLE:
        raise SolverError(f"the solver reported infeasibility ({solver}: {raw.status}) but no dual "
                          f"certificate was found; the design is inconclusive (not proved infeasible) for "
                          f"region {spec.region.to_json()}", status=raw.status)
    detail = raw.status
    if raw.status.startswith("solver_error") and any(f in families for f in ("alpha", "radius", "theta")):
        culprit = _diagnose(spec, vertices, families, solver)
        if culprit:
            detail += (f"; without '{culprit}' the problem solves (a hint, not an infeasibility "
                       "certificate)")
    raise SolverError(f"{solver} did not return a usable optimum (status: {detail}); the design is "
                      f"inconclusive, not certified", status=raw.status)


def _diagnose(spec: DesignSpec, vertices: tuple[PlantVertex, ...], families: list[str],
              solver: str) -> str | None:
    """Re-solve without theta, radius, alpha in turn; the first removal that helps is the culprit."""
    for fam in ("theta", "radius", "alpha"):
        if fam not in families:
            continue
        fewer = [f for f in families if f != fam]
        if not fewer:
            return fam
        region = replace(spec.region, **{"theta_deg" if fam == "theta" else fam: None})
        try:
            raw = LmiProblem(vertices, spec.objective, fewer, spec.solver.epsilon,
                             spec.solver.scaling, input_limits=input_limit_set(spec)).solve(region, solver)
        except Exception:  # noqa: BLE001 - diagnosis must never mask the original failure
            continue
        if raw.status == "optimal":
            return fam
    return None


def lmi_matrices(v: PlantVertex, families: list[str] | tuple[str, ...], region: Region,
                 X: np.ndarray, M: np.ndarray, mu: float | None) -> dict[str, np.ndarray]:
    """The numeric LMI matrices of Theorems 1-2 at one design vertex (for self-check and reports)."""
    out = {}
    if "hinf" in families:
        out["hinf"] = np.block(hinf_blocks(v.A, v.B, v.H, v.C, v.D, v.G, X, M, mu))
    if "alpha" in families:
        out["alpha"] = np.block(alpha_blocks(v.A, v.B, X, M, region.alpha))
    if "radius" in families:
        out["radius"] = np.block(radius_blocks(v.A, v.B, X, M, region.radius))
    if "theta" in families:
        assert region.theta_deg is not None        # the family is only listed when the region has it
        t = np.deg2rad(region.theta_deg)
        out["theta"] = np.block(theta_blocks(v.A, v.B, X, M, np.sin(t), np.cos(t)))
    return out


def jacobi_scaled(L: np.ndarray) -> np.ndarray:
    """``D L D`` with ``D = diag(2^k)`` closest to ``|L_ii|^{-1/2}``: a congruence (definiteness is
    unchanged) that is exact in floating point, and makes eigenvalue margins independent of units."""
    d = np.sqrt(np.abs(np.diag(L)))
    k = np.round(-np.log2(np.where(d > 0, d, 1.0)))
    D = np.exp2(k)
    return L * D[:, None] * D[None, :]


def _self_check(vertices: tuple[PlantVertex, ...], families: list[str], region: Region,
                raw: RawSolution, what: str = "") -> float:
    """Largest relative eigenvalue over all (Jacobi-scaled) LMIs; raise SolverError if any LMI is not
    negative definite. The solver's 'optimal' is a claim; this is the first check of it."""
    assert raw.X is not None and raw.M is not None     # only called on an optimal solution
    worst = -np.inf
    lam_x = np.linalg.eigvalsh(raw.X)
    if lam_x[0] <= 0:
        raise SolverError(f"solver returned '{raw.status}' but X is not positive definite "
                          f"(min eigenvalue {lam_x[0]:.3g})", status=raw.status)
    for i, v in enumerate(vertices):
        for fam, L in lmi_matrices(v, families, region, raw.X, raw.M, raw.mu).items():
            S = jacobi_scaled(0.5 * (L + L.T))
            top = np.linalg.eigvalsh(S)[-1] / max(np.linalg.norm(S, 2), 1e-300)
            worst = max(worst, top)
            if top >= 0:
                via = f" with {what} (M = K X)" if what else ""
                raise SolverError(f"solver returned '{raw.status}' but LMI '{fam}' at vertex {i + 1} is "
                                  f"violated{via} (relative max eigenvalue {top:.3g}); not certified",
                                  status=raw.status)
    if what and raw.K is not None:
        _check_poles(vertices, region, raw.K, raw.status)
    return float(worst)


def _check_poles(vertices: tuple[PlantVertex, ...], region: Region, K: np.ndarray, status: str) -> None:
    """The closed-loop poles of ``A_i - B_i K`` at the vertices must lie in ``Re s < -alpha`` (and
    ``|s| < r``): when ``X`` is too ill-conditioned for ``K = M X^-1`` to be accurate, the LMIs can
    hold to working precision while the implemented gain does not do what they promise."""
    alpha = float(region.alpha or 0.0)
    for i, v in enumerate(vertices, start=1):
        lam = np.linalg.eigvals(v.A - v.B @ K)
        slack = 1e-6 * np.maximum(1.0, np.abs(lam))     # only clear violations: the LMIs are the proof
        bad = lam.real > -alpha + slack
        if region.radius is not None:
            bad |= np.abs(lam) > region.radius + slack
        if np.any(bad):
            worst = complex(lam[np.argmax(bad)])
            raise SolverError(f"solver returned '{status}' but the gain K = M X^-1 puts a closed-loop pole "
                              f"at {worst:.4g} at vertex {i}, outside the region (X too ill-conditioned "
                              f"for K to be accurate); not certified", status=status)


def _solver_version(name: str) -> str:
    try:
        from importlib.metadata import version

        return version({"CLARABEL": "clarabel", "SCS": "scs", "CVXOPT": "cvxopt",
                        "MOSEK": "mosek", "SDPA": "sdpa-python", PLACEMENT: "scipy"}.get(name, name.lower()))
    except Exception:  # noqa: BLE001
        return "unknown"
