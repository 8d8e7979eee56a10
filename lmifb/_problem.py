"""The LMI problem of Theorems 1-2 stated once in cvxpy, with the region as DPP parameters.

Equation numbers refer to the paper in ``../shared/paper/``. Steps, each with its inverse:

* **scale** (:func:`state_scaling`, or a given ``t``): ``x = T x_hat`` with a diagonal ``T`` from
  balancing the vertex matrices, an H-inf output scaling ``xi`` (:func:`output_scaling`), and region LMIs
  divided by ``s = max_i ||A_hat_i||``. A congruence maps every LMI of the scaled problem onto the
  original one, so ``X = xi T X_hat T``, ``M = xi M_hat T`` (``K = K_hat T^{-1}``).
  :func:`riccati_scaling` is a second starting point used by the synthesis when balancing fails.
* **state** (:class:`LmiProblem`): common ``X``, ``M`` over the vertices; each LMI ``<= -eps I`` with an
  explicit margin ``eps`` larger than the solver tolerance; ``X >= eps I`` (``X >= I`` for ``min-gain``
  and ``feasible``, whose LMIs are homogeneous in ``(X, M)``). ``gain_radius`` adds LMI (15) at that
  radius for the mean vertex (the gain bound of docs/design-format.md; it shapes the design and is not
  a claim).
* **solve** (:meth:`LmiProblem.solve`): phase 1 reaches the optimum; phase 2 moves to the analytic centre
  of {objective <= (1 + backoff) optimum}, or, when that log-det problem is inaccurate, to the point of
  largest common LMI margin there (kept only if it is at least as good a certificate). The
  region values are ``cp.Parameter`` s, so a sweep over alpha or r re-uses the compiled problems (DPP).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import scipy.linalg

from ._sdpa import SdpaRun, solve_sdpa
from .lmis import alpha_blocks, hinf_blocks, radius_blocks, theta_blocks
from .lmis.input_limits import InputLimitSet
from .lmis.input_limits import constraints as input_limit_constraints
from .model import PlantVertex
from .spec import Objective, Region


def state_scaling(vertices: tuple[PlantVertex, ...]) -> np.ndarray:
    """Diagonal scaling ``t`` (``x = diag(t) x_hat``) from balancing the couplings of ``A``, ``B``,
    ``H`` and ``C`` (``|A| + |B||B|^T + |H||H|^T + |C|^T|C|``, each weighted to the size of ``A``)."""
    n = vertices[0].A.shape[0]
    acc = np.zeros((n, n))
    for v in vertices:
        a = max(float(np.linalg.norm(v.A, 2)), 1e-300)
        acc += np.abs(v.A)
        for F in (v.B, v.H):
            if F.size and np.any(F):
                f = np.abs(F)
                acc += (f @ f.T) * (a / np.linalg.norm(F, 2) ** 2)
        if v.C.size and np.any(v.C):
            c = np.abs(v.C)
            acc += (c.T @ c) * (a / np.linalg.norm(v.C, 2) ** 2)
    acc += 1e-12 * max(acc.max(), 1.0) * np.ones((n, n))
    _, (scale, _) = scipy.linalg.matrix_balance(acc, permute=False, separate=True)
    return np.clip(scale, 1e-6, 1e6)


def riccati_scaling(vertices: tuple[PlantVertex, ...]) -> np.ndarray | None:
    """Scaling ``t_i = sqrt(X_ii)`` from an LQR-like Lyapunov matrix of the first vertex.

    ``X = P^{-1}`` with ``P`` the stabilizing solution of ``A'P + PA - P B B' P + Q = 0``
    (``Q = C'C`` plus a small multiple of the identity, each term normalized): a Lyapunov matrix of a
    stabilized loop has the magnitudes the LMI solution will need, in whatever units the states are,
    so this starting point is insensitive to the units (metres vs millimetres) that defeat balancing.
    """
    v = vertices[0]
    n = v.A.shape[0]
    C = v.C if v.C.size else np.zeros((0, n))
    Q = C.T @ C / max(float(np.linalg.norm(C, 2)) ** 2, 1e-300) + 1e-3 * np.eye(n)
    try:
        P = scipy.linalg.solve_continuous_are(v.A, v.B, Q, np.eye(v.B.shape[1]))
        X = np.linalg.inv(0.5 * (P + P.T))
    except (np.linalg.LinAlgError, ValueError):
        return None
    d = np.sqrt(np.clip(np.diag(X), 1e-300, None))
    if not np.all(np.isfinite(d)):
        return None
    t = d / np.exp(np.mean(np.log(d)))
    return np.clip(t, 1e-8, 1e8)


def riccati_transform(vertices: tuple[PlantVertex, ...], alpha: float) -> np.ndarray | None:
    """Full congruence ``T`` (``x = T x_hat``) in which a decay-rate certificate is ``X_hat = I``.

    ``P`` is the stabilizing solution of the Riccati equation of the *shifted* mean vertex,
    ``(A + a I)' P + P (A + a I) - P B B' P + Q = 0`` (``a = alpha`` plus a small fraction of
    ``||A||``, ``Q`` a small multiple of the identity, in balanced coordinates): with ``K = B'P`` the
    pair ``(X, M) = (P^-1, K P^-1)`` satisfies LMI (14) strictly at that vertex. Nearly uncontrollable
    modes (velocity feedback with a small ``det(A)``, Theorem 4) need a Lyapunov matrix with a
    condition number of ``1e10`` and more; in the coordinates ``T = V sqrt(L)`` (``P^-1 = V L V'``)
    the solver starts from a well-centred point instead. ``None`` if the Riccati equation fails."""
    t = state_scaling(vertices)
    scaled = [scale_vertex(v, t) for v in vertices]
    A = cast(np.ndarray, sum(v.A for v in scaled) / len(scaled))
    B = cast(np.ndarray, sum(v.B for v in scaled) / len(scaled))
    n = A.shape[0]
    norm_a = max(float(np.linalg.norm(A, 2)), 1e-300)
    shift = float(alpha or 0.0) + 1e-3 * norm_a
    Bn = B / max(float(np.linalg.norm(B, 2)), 1e-300) * np.sqrt(norm_a)
    try:
        P = scipy.linalg.solve_continuous_are(A + shift * np.eye(n), Bn, 1e-3 * norm_a * np.eye(n),
                                              np.eye(B.shape[1]))
    except (np.linalg.LinAlgError, ValueError):
        return None
    lam, V = np.linalg.eigh(0.5 * (P + P.T))
    if not np.all(np.isfinite(lam)) or lam[0] <= 0:
        return None
    T = V / np.sqrt(lam)[None, :]                          # T T' = P^-1
    T = T / np.exp(np.mean(np.log(np.abs(np.linalg.eigvals(T)))))   # |det T| = 1
    return t[:, None] * T


def mirror_transform(vertices: tuple[PlantVertex, ...], alpha: float) -> np.ndarray | None:
    """Full congruence ``T`` (``x = T x_hat``) in which ``X_hat = I`` satisfies the decay-rate LMI (14)
    of the mean vertex with a margin, built from one Lyapunov equation (no Riccati equation).

    With ``s > alpha`` and ``A + s I`` anti-stable, ``X0`` solving ``(A + sI) X0 + X0 (A + sI)' = B B'``
    is the controllability Gramian of ``-(A + sI)`` (positive definite iff ``(A, B)`` is controllable),
    and ``M = B'`` gives ``He{(A + alpha I) X0 - B M} = -B B' - 2 (s - alpha) X0 < 0``: the closed loop
    ``A - B B' X0^-1`` mirrors the shifted spectrum. This is the shift-and-normalize start for a large
    ``alpha`` (``alpha >> ||A||``), where the Riccati equation of :func:`riccati_transform` has a solution
    of size ``1e16`` and fails; ``None`` if ``X0`` is not positive definite."""
    t = state_scaling(vertices)
    scaled = [scale_vertex(v, t) for v in vertices]
    A = cast(np.ndarray, sum(v.A for v in scaled) / len(scaled))
    B = cast(np.ndarray, sum(v.B for v in scaled) / len(scaled))
    n = A.shape[0]
    speed = max(float(alpha or 0.0), float(np.max(-np.linalg.eigvals(A).real)),
                1e-3 * float(np.linalg.norm(A, 2)))
    if not speed > 0:
        return None
    shifted = (A + 1.5 * speed * np.eye(n)) / (1.5 * speed)     # normalized: spectrum near 1
    Bn = B / max(float(np.linalg.norm(B, 2)), 1e-300)
    try:
        X0 = scipy.linalg.solve_continuous_lyapunov(shifted, Bn @ Bn.T)
    except (np.linalg.LinAlgError, ValueError):
        return None
    lam, V = np.linalg.eigh(0.5 * (X0 + X0.T))
    if not np.all(np.isfinite(lam)) or lam[0] <= 1e-14 * lam[-1]:
        return None
    T = V * np.sqrt(lam)[None, :]                          # T T' = X0
    T = T / np.exp(np.mean(np.log(np.abs(np.linalg.eigvals(T)))))   # |det T| = 1
    return t[:, None] * T


def performance_scale(vertices: tuple[PlantVertex, ...]) -> float:
    """Size of the open-loop static gain ``||G - C A^+ H||`` (largest over the vertices, ``>= 1``): with
    velocity feedback the static gain cannot be changed (``v = 0`` at rest), so ``gamma`` is at least
    this, and ``mu = gamma^2`` can be ``1e12`` for a soft plant; scaling the performance output by it
    keeps ``mu`` near 1 for the solver."""
    best = 1.0
    for v in vertices:
        if not v.H.size or not v.C.size:
            continue
        try:   # pinv: the augmented A has the (decoupled) integrator of the input
            dc = v.G - v.C @ np.linalg.pinv(v.A) @ v.H
        except np.linalg.LinAlgError:
            continue
        if np.all(np.isfinite(dc)):
            best = max(best, float(np.linalg.norm(dc, 2)))
    return best


def scale_vertex(v: PlantVertex, t: np.ndarray, xi: float = 1.0) -> PlantVertex:
    """``A_hat = T^-1 A T``, ``B_hat = T^-1 B``, ``H_hat = T^-1 H / sqrt(xi)``, ``C_hat = C T sqrt(xi)``.

    With ``X = xi T X_hat T`` and ``M = xi M_hat T`` LMI (12) for the hatted data is a congruence of the
    original one (blocks scaled by ``diag(T^-1/sqrt(xi), I, I)``), and (14)-(16) are homogeneous."""
    r = np.sqrt(xi)
    return PlantVertex(A=v.A * t[None, :] / t[:, None], B=v.B / t[:, None], H=v.H / t[:, None] / r,
                       C=v.C * t[None, :] * r, D=v.D * r, G=v.G)


def transform_vertex(v: PlantVertex, T: np.ndarray, xi: float = 1.0) -> PlantVertex:
    """:func:`scale_vertex` for a full ``T``: ``A_hat = T^-1 A T``, ``B_hat = T^-1 B``, ... With
    ``X = xi T X_hat T'`` and ``M = xi M_hat T'`` every LMI is a congruence of the original one."""
    r = np.sqrt(xi)
    solve = np.linalg.solve
    return PlantVertex(A=solve(T, v.A @ T), B=solve(T, v.B), H=solve(T, v.H) / r, C=v.C @ T * r,
                       D=v.D * r, G=v.G)


def output_scaling(vertices: tuple[PlantVertex, ...], t: np.ndarray) -> float:
    """``xi`` balancing ``||H_hat||`` against ``||[C_hat D]||`` (1 when either is absent)."""
    h = max(np.linalg.norm(v.H / t[:, None], 2) if v.H.size else 0.0 for v in vertices)
    c = max(np.linalg.norm(np.hstack([v.C * t[None, :], v.D]), 2) if v.C.size else 0.0 for v in vertices)
    return float(h / c) if h > 0 and c > 0 else 1.0


CENTRE_MAX_SIZE = 40   # log-det centring costs O(n^3) exponential cones; skipped above this size


@dataclass(frozen=True)
class RawSolution:
    status: str
    X: np.ndarray | None
    M: np.ndarray | None
    mu: float | None
    objective_value: float | None
    solve_time_s: float
    setup_time_s: float
    solver: str
    K: np.ndarray | None = None     # gain computed in the solver's coordinates (full transforms)
    note: str | None = None         # how the point was found, when it is not the plain optimum
    X_factor: np.ndarray | None = None   # X = V V^T exactly (lmifb/_placement.py), X its rounding


def _sym(L: Any) -> Any:
    return 0.5 * (L + L.T)


class LmiProblem:
    """LMIs (12), (14)-(16) at every design vertex, stated once; solve it for any region values."""

    def __init__(self, vertices: tuple[PlantVertex, ...], objective: Objective, families: list[str],
                 epsilon: float = 1e-6, scaling: bool = True, t: np.ndarray | None = None,
                 xi_factor: float = 1.0, transform: np.ndarray | None = None,
                 performance_scale: float = 1.0, input_limits: InputLimitSet | None = None,
                 gain_radius: float | None = None, original_margins: bool = False) -> None:
        import cvxpy as cp

        t0 = time.perf_counter()
        # performance output y / g (H-inf only): (X, M, mu) is feasible for the plant iff
        # (g^2 X, g^2 M, mu / g^2) is for the scaled output (congruence blkdiag(g I, I / g, I)).
        self.g = float(performance_scale) if "hinf" in families else 1.0
        if self.g != 1.0:
            vertices = tuple(PlantVertex(A=v.A, B=v.B, H=v.H, C=v.C / self.g, D=v.D / self.g,
                                         G=v.G / self.g) for v in vertices)
        self.T = None if transform is None else np.asarray(transform, dtype=float)
        if self.T is not None:
            self.t = np.sqrt(np.sum(self.T ** 2, axis=1))     # reported scale of each state
        elif t is not None:
            self.t = np.asarray(t, dtype=float)
        else:
            self.t = state_scaling(vertices) if scaling else np.ones(vertices[0].A.shape[0])
        self.xi = (output_scaling(vertices, self.t) * xi_factor) if scaling and "hinf" in families else 1.0
        if self.T is not None:
            scaled = tuple(transform_vertex(v, self.T, self.xi) for v in vertices)
        else:
            scaled = tuple(scale_vertex(v, self.t, self.xi) for v in vertices)
        self.scaled_vertices = scaled
        self.s = max(1.0, max(float(np.linalg.norm(v.A, 2)) for v in scaled))
        self.objective, self.families, self.epsilon = objective, list(families), epsilon
        self.gain_radius = None if gain_radius is None else float(gain_radius)
        self.original_margins = bool(original_margins) and self.T is not None
        n, m = scaled[0].B.shape
        self.X = cp.Variable((n, n), symmetric=True, name="X")
        self.M = cp.Variable((m, n), name="M")
        self.mu = cp.Variable(nonneg=True, name="mu") if "hinf" in families else None
        self.input_limits = None if input_limits is None else input_limits.in_coordinates(   # X = kappa T X_hat T'
            self.T if self.T is not None else np.diag(self.t), self.xi / self.g ** 2, self.g ** 2)
        self.alpha = cp.Parameter(nonneg=True, name="alpha")
        self.radius = cp.Parameter(nonneg=True, name="radius")
        self.sin_t = cp.Parameter(nonneg=True, name="sin_theta")
        self.cos_t = cp.Parameter(nonneg=True, name="cos_theta")
        self.cap = cp.Parameter(nonneg=True, name="objective_cap")
        self.x_cap = cp.Parameter(nonneg=True, name="x_cap")
        self._lmi_list = self._lmis(scaled, cp)
        cons = self._base(cp) + [L << -eps_i for L, eps_i in self._lmi_list]
        self.goal = self._objective(cons, cp)
        self.problem = cp.Problem(cp.Minimize(self.goal), cons)
        self._gain_constraint = cons[-1] if objective is Objective.MIN_GAIN else None
        self.centre: Any = None
        self.build_time_s = time.perf_counter() - t0

    def _weight(self) -> np.ndarray:
        """Margin shape ``W`` of the state blocks (``I``: the margin is stated in the solver's
        coordinates; the self-check and the certificate judge it in the original ones).

        With ``original_margins`` and a full transform ``T`` the margin is stated in the original
        coordinates instead, Jacobi-shaped like the self-check: ``W = T^-1 diag(T T') T^-T`` (largest
        eigenvalue 1), i.e. ``L <= -eps diag(T T')``. When ``cond(T)`` is large, a margin ``eps I`` in
        the solver's coordinates shrinks to ``eps / cond(T)^2`` in the weakest original direction, below
        the rounding of forming ``X = T X_hat T'``, and the self-check fails by 1e-10."""
        if not self.original_margins:
            return np.eye(self.X.shape[0])
        T = cast(np.ndarray, self.T)
        W = np.linalg.solve(T, np.linalg.solve(T, np.diag(np.sum(T ** 2, axis=1))).T)
        W = 0.5 * (W + W.T)
        return cast(np.ndarray, W / np.linalg.eigvalsh(W)[-1])

    def _base(self, cp: Any) -> list[Any]:
        # the input limits are homogeneous in (X, M) too unless a disturbance energy fixes the level
        homogeneous = self.objective is not Objective.HINF and (self.input_limits is None
                                                                 or self.input_limits.energy == 0)
        W = self._weight()
        limits = [] if self.input_limits is None else input_limit_constraints(self.input_limits, self.X,
                                                                                self.M, self.mu)
        return [self.X >> (W if homogeneous else self.epsilon * W)] + limits

    def _lmis(self, scaled: tuple[PlantVertex, ...], cp: Any) -> list[tuple[Any, np.ndarray]]:
        """Every LMI (symmetrized) with its required margin ``eps I``."""
        eps, s, X, M = self.epsilon, self.s, self.X, self.M
        W = self._weight()
        n = W.shape[0]
        out = []
        for v in scaled:
            A, B = v.A / s, v.B / s
            blocks = []
            if "hinf" in self.families:   # Eq. (12) (not divided by s: its -I block fixes the scale)
                blocks.append((hinf_blocks(v.A, v.B, v.H, v.C, v.D, v.G, X, M, self.mu), 1))
            if "alpha" in self.families:  # Eqs. (14)-(16) divided by s (homogeneous)
                blocks.append((alpha_blocks(A, B, X, M, self.alpha / s), 1))
            if "radius" in self.families:
                blocks.append((radius_blocks(A, B, X, M, self.radius / s), 2))
            if "theta" in self.families:
                blocks.append((theta_blocks(A, B, X, M, self.sin_t, self.cos_t), 2))
            for b, copies in blocks:
                L = cp.bmat(b)
                E = np.eye(L.shape[0])
                for j in range(copies):                 # W on the state blocks, I elsewhere
                    E[j * n:(j + 1) * n, j * n:(j + 1) * n] = W
                out.append((_sym(L), eps * E))
        if self.gain_radius is not None:
            # the gain bound (a design device, not part of the claim): LMI (15) at r_b for the polytope's
            # centre, the mean of the vertices (a plant of the polytope), once: it bounds the X-weighted
            # size of A_c - B_c K, hence K, at a quarter of the cost of one disk per vertex (v4 chains)
            A = cast(np.ndarray, sum(v.A for v in scaled) / len(scaled)) / s
            B = cast(np.ndarray, sum(v.B for v in scaled) / len(scaled)) / s
            L = cp.bmat(radius_blocks(A, B, X, M, self.gain_radius / s))
            E = np.eye(L.shape[0])
            E[:n, :n], E[n:, n:] = W, W
            out.append((_sym(L), eps * E))
        return out

    def _objective(self, cons: list[Any], cp: Any) -> Any:
        if self.objective is Objective.HINF:
            return self.mu
        if self.objective is Objective.MIN_GAIN:
            self.kappa = cp.Variable(nonneg=True, name="kappa")
            m, n = self.M.shape
            cons.append(cp.bmat([[self.kappa * np.eye(n), self.M.T], [self.M, self.kappa * np.eye(m)]]) >> 0)
            return self.kappa
        return cp.trace(self.X) / self.X.shape[0]

    def solve(self, region: Region, solver: str = "CLARABEL", timeout_s: float | None = None,
              backoff: float = 0.01) -> RawSolution:
        """Solve for ``region`` (phase 1: optimum; phase 2: centre within ``backoff``); the solution
        is returned in ORIGINAL coordinates (unscaled)."""
        import cvxpy as cp

        self.alpha.value = float(region.alpha or 0.0)
        self.radius.value = float(region.radius or 1.0)
        theta = np.deg2rad(region.theta_deg if region.theta_deg is not None else 45.0)
        self.sin_t.value, self.cos_t.value = float(np.sin(theta)), float(np.cos(theta))
        opts = _solver_options(solver, timeout_s)
        t0 = time.perf_counter()
        solve_time = 0.0
        self.solver_note: str | None = None
        try:
            with warnings.catch_warnings():   # "inaccurate" is handled through the status
                warnings.simplefilter("ignore", UserWarning)
                if solver == "SDPA":
                    sdpa = solve_sdpa(self.problem, opts)
                else:
                    self.problem.solve(solver=solver, **opts)
        except cp.error.SolverError as exc:
            return RawSolution(f"solver_error: {exc}", None, None, None, None,
                               time.perf_counter() - t0, 0.0, solver)
        status, value = self.problem.status, self.problem.value
        if solver == "SDPA":
            solve_time, status = sdpa.wall_s, self._sdpa_status(sdpa, status)
        else:
            solve_time = _stat_time(self.problem)
        # SDPA solves no exponential cone (the log-det centre): its phase-1 point stands
        if status == "optimal" and backoff > 0 and self.X.value is not None and solver != "SDPA":
            solve_time += self._centre(value, backoff, solver, opts)
        total = time.perf_counter() - t0
        return self._unscaled(status, solve_time, max(total - solve_time, 0.0), solver, value)

    def _sdpa_status(self, run: SdpaRun, status: str) -> str:
        """cvxpy's status, or ``optimal`` for an SDPA stop short of ``pdOPT`` that is within
        :data:`lmifb._sdpa.GAP_TOLERANCE` of the dual bound and satisfies every LMI margin here (the
        synthesis self-check and proofs_check judge it again); ``solver_note`` says which it was."""
        if status != "optimal_inaccurate" or not run.near_optimal() or self.X.value is None:
            self.solver_note = None if status == "optimal" else run.describe()
            return status
        if not self._margins_hold():
            self.solver_note = run.describe() + "; an LMI margin is violated at its point"
            return status
        self.solver_note = run.describe() + "; accepted as optimal to that gap (every LMI margin holds)"
        return "optimal"

    def _centre_problem(self, cp: Any) -> Any:
        """Phase 2, the analytic centre: maximize ``sum log det(-L_k) + log det(X)`` with the
        objective within ``cap`` and ``X <= x_cap I``. Built on first use, then re-used (DPP)."""
        if self.centre is None:
            n = self.X.shape[0]
            terms = [cp.log_det(-L) for L, _ in self._lmi_list] + [cp.log_det(self.X)]
            cons = self._base(cp) + [self.goal <= self.cap, self.X << self.x_cap * np.eye(n)]
            if self._gain_constraint is not None:
                cons.append(self._gain_constraint)
            self.centre = cp.Problem(cp.Maximize(sum(terms)), cons)
        return self.centre

    def _margin_problem(self, cp: Any) -> Any:
        """Phase 2 without exponential cones (the fallback when the log-det centre is inaccurate):
        maximize the common extra margin ``t`` of every LMI, ``L_k + eps_k <= -t E_k``, within the same
        objective cap and ``X <= x_cap I``. A linear SDP; built on first use, then re-used (DPP)."""
        if getattr(self, "margin_problem", None) is None:
            n = self.X.shape[0]
            self.extra = cp.Variable(nonneg=True, name="extra_margin")
            cons = self._base(cp) + [self.goal <= self.cap, self.X << self.x_cap * np.eye(n)]
            cons += [L + self.extra * (eps_i / self.epsilon) << -eps_i for L, eps_i in self._lmi_list]
            if self._gain_constraint is not None:
                cons.append(self._gain_constraint)
            self.margin_problem = cp.Problem(cp.Maximize(self.extra), cons)
        return self.margin_problem

    def _centre(self, value: float, backoff: float, solver: str, opts: dict[str, Any]) -> float:
        """Move the phase-1 point to the analytic centre of {objective <= (1 + backoff) optimum}, so
        that the certificate does not sit on the boundary of the feasible set. If the solver cannot
        (status not optimal, or the centre violates the phase-1 margins), the phase-1 point is
        restored: centring may only improve the certificate, never replace it."""
        import cvxpy as cp

        if self.X.shape[0] > CENTRE_MAX_SIZE:
            return 0.0
        keep = {v: v.value.copy() if isinstance(v.value, np.ndarray) else v.value
                for v in self.problem.variables()}
        self.cap.value = max(float(value), 0.0) * (1 + backoff) + 1e-12
        assert self.X.value is not None                   # only called after an optimal phase 1
        self.x_cap.value = 10.0 * float(np.linalg.eigvalsh(self.X.value)[-1])
        spent = 0.0
        for build in (self._centre_problem, self._margin_problem):   # log-det centre, then max margin
            centre = build(cp)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)   # an inaccurate centre is discarded
                    centre.solve(solver=solver, **opts)
                ok = centre.status == "optimal" and self._margins_hold()
            except cp.error.SolverError:
                ok = False
            if ok:
                return spent + _stat_time(centre)
            spent += _stat_time(centre)
            for var, val in keep.items():
                var.value = val
        return 0.0

    def _margins_hold(self) -> bool:
        for L, eps_i in self._lmi_list:
            val = L.value
            if val is None or np.linalg.eigvalsh(val + eps_i)[-1] > 0:
                return False
        return True

    def _unscaled(self, status: str, solve_time: float, setup: float, solver: str,
                  value: float | None) -> RawSolution:
        if self.X.value is None or self.M.value is None:
            return RawSolution(status, None, None, None, None, solve_time, setup, solver)
        Xh, Mh = 0.5 * (self.X.value + self.X.value.T), self.M.value
        if self.T is not None:
            T = self.T
            X, M = self.xi * (T @ Xh @ T.T), self.xi * (Mh @ T.T)
            K = np.linalg.solve(T.T, np.linalg.solve(Xh, Mh.T)).T    # K = K_hat T^-1, no X^-1
        else:
            t = self.t
            X, M = self.xi * Xh * np.outer(t, t), self.xi * Mh * t[None, :]
            K = None
        X = 0.5 * (X + X.T) / self.g ** 2
        M = M / self.g ** 2
        mu = None if self.mu is None else float(cast(np.ndarray, self.mu.value)) * self.g ** 2
        if value is not None and self.objective is Objective.HINF:
            value = float(value) * self.g ** 2
        return RawSolution(status, X, M, mu, None if value is None else float(value), solve_time,
                           setup, solver, K)


def _stat_time(problem: Any) -> float:
    stats = problem.solver_stats
    return float(stats.solve_time) if stats and stats.solve_time is not None else 0.0


def _solver_options(solver: str, timeout_s: float | None) -> dict[str, Any]:
    if solver == "CLARABEL":
        # Clarabel's default tolerances (1e-8): tightening them to 1e-9 turns many easy problems into
        # 'optimal_inaccurate'. The strictness margin epsilon (1e-6) is what certifies, not the gap.
        opts: dict[str, Any] = {"max_iter": 400}
        if timeout_s:
            opts["time_limit"] = float(timeout_s)
        return opts
    if solver == "SDPA":
        # the "fast" parameters of the SDPA manual (betaStar, betaBar, gammaStar): on the chain H-inf
        # LMIs they stop within 2e-3 of the dual bound where the defaults stop at a gap of 0.2-0.3
        # (benchmarks/NOTES.md). SDPA has no time limit; one thread, the machine is shared.
        return {"maxIteration": 100, "betaStar": 0.01, "betaBar": 0.02, "gammaStar": 0.95,
                "epsilonStar": 1e-7, "epsilonDash": 1e-7, "numThreads": 1, "print": "no"}
    if solver == "SCS":
        # SCS is the fallback: first-order, rarely accurate enough to certify, so it gets a bounded
        # effort (at most 30 s, or the caller's timeout) rather than the 20-60 s it can spend.
        opts = {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 20000,
                "time_limit_secs": float(min(timeout_s, 30.0) if timeout_s else 30.0)}
        return opts
    return {}
