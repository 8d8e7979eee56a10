"""The baseline of benchmark task 1: the LMIs of Theorems 1-2 stated naively in cvxpy.

Equation numbers refer to the paper cited in README.md. What a user writes from the paper: a fresh
``cp.Problem`` per design, no state scaling, no strictness margins beyond ``X >> 1e-6 I``, default
solver settings. The answer is turned into an ordinary :class:`lmifb.result.Design`, so that
``proofs_check`` certifies baseline and lmifb designs in exactly the same way.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np


def naive_solve(spec: Any, solver: str = "CLARABEL", timeout_s: float | None = None) -> dict[str, Any]:
    """Solve LMIs (12) and (14) on the augmented vertices; ``status``, times, ``design`` (or None)."""
    import cvxpy as cp

    from lmifb.augment import augment
    from lmifb.realization import realize, split_gain
    from lmifb.result import Design, SolverReport

    t0 = time.perf_counter()
    verts = augment(spec.plant, spec.feedback)
    n, m = verts[0].B.shape
    X = cp.Variable((n, n), symmetric=True)
    M = cp.Variable((m, n))
    mu = cp.Variable(nonneg=True)
    alpha = float(spec.region.alpha or 0.0)
    cons = [X >> 1e-6 * np.eye(n)]
    for v in verts:
        W = v.A @ X - v.B @ M
        p, ny = v.H.shape[1], v.C.shape[0]
        L = cp.bmat([[W + W.T, v.H, X @ v.C.T - M.T @ v.D.T],              # Eq. (12)
                     [v.H.T, -mu * np.eye(p), v.G.T],
                     [v.C @ X - v.D @ M, v.G, -np.eye(ny)]])
        cons.append(0.5 * (L + L.T) << 0)
        cons.append(W + W.T + 2 * alpha * X << 0)                          # Eq. (14)
    problem = cp.Problem(cp.Minimize(mu), cons)
    opts: dict[str, Any] = {}
    if timeout_s and solver == "CLARABEL":
        opts["time_limit"] = float(timeout_s)
    if timeout_s and solver == "SCS":
        opts["time_limit_secs"] = float(timeout_s)
    try:
        problem.solve(solver=solver, **opts)
        status = problem.status
    except cp.error.SolverError as exc:
        status = f"solver_error: {str(exc)[:100]}"
    total = time.perf_counter() - t0
    stats = problem.solver_stats
    solve_time = float(stats.solve_time) if stats is not None and stats.solve_time else float("nan")
    out: dict[str, Any] = {"status": status, "total_s": total, "solve_s": solve_time,
                           "build_s": total - solve_time, "design": None, "gamma": None}
    if status in ("optimal", "optimal_inaccurate") and X.value is not None and M.value is not None:
        Xv = 0.5 * (X.value + X.value.T)
        if np.linalg.eigvalsh(Xv)[0] <= 0:
            return out
        K = np.linalg.solve(Xv, M.value.T).T
        K1, K2, K3 = split_gain(K, spec.feedback, spec.plant.q, spec.plant.m)
        report = SolverReport(name=solver, version="", status=status, solve_time_s=solve_time,
                              setup_time_s=total - solve_time, total_time_s=total,
                              objective_value=float(mu.value), note="naive baseline")
        out["gamma"] = float(np.sqrt(mu.value))
        out["design"] = Design(spec=spec, augmented=verts, K=K, K1=K1, K2=K2, K3=K3, X=Xv,
                               M=M.value, mu=float(mu.value), epsilon=1e-6, families=("hinf", "alpha"),
                               controller=realize(K, spec.plant, spec.feedback), solver=report,
                               scaling=None)
    return out
