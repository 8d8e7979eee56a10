"""Benchmark tasks 3-6: DPP re-solve, exact H-infinity norm (``hinf_suite.py``), gridded eigenvalues, exact LDL^T.

Equation numbers refer to the paper cited in README.md. Every function returns plain records, each
with its own baseline measured in the same call (medians over ``repeats``).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SUSPENSION = ROOT / "examples" / "quanser_suspension_position.json"


def _median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


# -- task 3 -------------------------------------------------------------------------------------

def dpp_sweep(n_alpha: int = 20) -> dict[str, Any]:
    """One :class:`LmiProblem` re-solved for ``n_alpha`` alphas vs a fresh problem (and a fresh
    ``synthesize``) per alpha, on the Quanser suspension (position feedback, r = 48)."""
    from lmifb._problem import LmiProblem
    from lmifb.augment import augment
    from lmifb.design_file import load_design
    from lmifb.synthesis import lmi_families, synthesize

    spec = load_design(SUSPENSION)
    alphas = np.linspace(2.0, 10.0, n_alpha)
    specs = [replace(spec, region=replace(spec.region, alpha=float(a))) for a in alphas]
    verts, fam = augment(spec.plant, spec.feedback), lmi_families(spec)
    eps, scaling = spec.solver.epsilon, spec.solver.scaling

    def run(make: Callable[[Any], Any]) -> tuple[list[float], list[float | None]]:
        times, gammas = [], []
        for s in specs:
            t0 = time.perf_counter()
            gammas.append(make(s))
            times.append(time.perf_counter() - t0)
        return times, gammas

    def gamma_of(s: Any, problem: Any = None) -> float | None:
        try:
            return synthesize(s, problem=problem).gamma
        except Exception:  # noqa: BLE001 - an infeasible alpha is a result of the sweep
            return None

    t0 = time.perf_counter()
    shared = LmiProblem(verts, spec.objective, fam, eps, scaling)
    build = time.perf_counter() - t0
    reuse_t, reuse_g = run(lambda s: gamma_of(s, shared))
    fresh_t, fresh_g = run(lambda s: gamma_of(s, LmiProblem(verts, spec.objective, fam, eps, scaling)))
    full_t, full_g = run(gamma_of)
    med = statistics.median
    return {"alphas": alphas.tolist(), "build_once_s": build,
            "reuse_s": reuse_t, "fresh_problem_s": fresh_t, "fresh_synthesize_s": full_t,
            "reuse_gamma": reuse_g, "fresh_gamma": fresh_g, "synthesize_gamma": full_g,
            "median_reuse_s": med(reuse_t[1:]) if len(reuse_t) > 1 else reuse_t[0],
            "median_fresh_problem_s": med(fresh_t), "median_fresh_synthesize_s": med(full_t),
            "first_reuse_s": reuse_t[0]}


# -- task 4 -------------------------------------------------------------------------------------

def hinf_cases(per_row: int = 25, repeats: int = 3, baseline_rev: str | None = None) -> dict[str, Any]:
    """Exact H-infinity norm against AB13DD and one Hamiltonian eigenvalue computation, four
    families at n = 10 ... 100 (``per_row`` systems each, 500 by default): :mod:`hinf_suite`; with
    ``baseline_rev`` (a git revision) the checker of that revision is timed in the same loop."""
    import hinf_suite

    return hinf_suite.suite(per_row=per_row, repeats=repeats, baseline_rev=baseline_rev)


def hinf_certificate_cost(baseline_rev: str | None = None) -> dict[str, Any]:
    """A certificate's H-infinity checks (:func:`hinf_suite.certificate_cost`) at n = 10, 20, 40."""
    import hinf_suite

    return hinf_suite.certificate_cost(baseline_rev=baseline_rev)


# -- task 5 -------------------------------------------------------------------------------------

def grid_eigs(n: int, points: int = 10_000, vertices: int = 4, seed: int = 0) -> dict[str, Any]:
    """Closed-loop-like matrices ``A(beta) = sum beta_i A_i`` on ``points`` simplex points."""
    from proofs_check.poles import simplex_grid

    rng = np.random.default_rng(seed)
    Av = rng.standard_normal((vertices, n, n))
    beta = simplex_grid(vertices, points, seed=seed)[:points]
    stack = np.einsum("kv,vij->kij", beta, Av)
    t_vec, e_vec = _median_time(lambda: np.linalg.eigvals(stack), 1)
    t_loop, e_loop = _median_time(lambda: [np.linalg.eigvals(a) for a in stack], 1)
    agree = float(np.max(np.abs(np.sort_complex(e_vec[0]) - np.sort_complex(e_loop[0]))))
    k = stack.shape[0]
    return {"n": n, "points": k, "vectorized_s": t_vec, "loop_s": t_loop,
            "vectorized_pps": k / t_vec, "loop_pps": k / t_loop, "speedup": t_loop / t_vec,
            "max_abs_diff_first_point": agree}


# -- task 6 -------------------------------------------------------------------------------------

def exact_ldl(n: int, repeats: int = 3, seed: int = 0) -> dict[str, Any]:
    """Exact Bareiss LDL^T proof of negative definiteness of an n x n float block (an LMI (14)-like
    matrix ``He(A X) + 2 alpha X`` with a random stable A and X > 0, entries full 53-bit floats)."""
    from proofs_check.exact import Dyadic, prove_negative_definite

    rng = np.random.default_rng(seed)
    R = rng.standard_normal((n, n))
    X = R @ R.T / n + np.eye(n)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + 1.0) * np.eye(n)
    L = A @ X + X @ A.T
    w = np.linalg.eigvalsh(L)
    if w[-1] >= 0:
        L -= (w[-1] + 1.0) * np.eye(n)
    block = Dyadic.from_float(0.5 * (L + L.T))
    t_exact, (status, evidence) = _median_time(lambda: prove_negative_definite([block]), repeats)
    t_float, _ = _median_time(lambda: np.linalg.eigvalsh(L), max(repeats, 5))
    return {"n": n, "exact_s": t_exact, "eigvalsh_s": t_float, "ratio": t_exact / t_float,
            "status": status.value, "bits": int(max(abs(int(x)) for x in block.N.flat).bit_length())}
