"""Benchmark tasks 3-6: DPP re-solve, exact H-infinity norm, gridded eigenvalues, exact LDL^T.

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

def random_stable(n: int, seed: int, m: int = 2, p: int = 2) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + 0.1 + rng.uniform()) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), np.zeros((p, m))


def damped_chain(q: int, damping: float = 1e-3) -> tuple[np.ndarray, ...]:
    from chains import chain_matrices

    mats = chain_matrices(np.ones(q), "end")
    A = mats["A"].copy()
    A[q:, q:] *= damping / 0.05   # lighter than the synthesis chains (modal damping ~ damping * w / 2)
    return A, mats["H"], mats["C"][:1], np.zeros((1, 1))


def ab13dd(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> float:
    import slycot

    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    gpeak, _ = slycot.ab13dd("C", "I", "N", "Z", n, m, p, A, np.eye(n), B, C, D, tol=1e-10)
    return float(gpeak)


def hinf_case(label: str, system: tuple[np.ndarray, ...], repeats: int = 3) -> dict[str, Any]:
    from proofs_check.hinf import hinf_norm

    t_ours, ours = _median_time(lambda: hinf_norm(*system), repeats)
    t_ref, ref = _median_time(lambda: ab13dd(*system), repeats)
    rel = abs(ours.value - ref) / max(abs(ref), 1e-300)
    return {"system": label, "n": system[0].shape[0], "ours": ours.value, "ab13dd": ref,
            "rel_diff": rel, "ours_s": t_ours, "ab13dd_s": t_ref, "ratio": t_ours / t_ref,
            "iterations": ours.iterations, "method": ours.method}


def hinf_cases(sizes: tuple[int, ...] = (4, 10, 20, 50, 100), seeds: int = 3,
               chain_q: tuple[int, ...] = (2, 5, 10, 25, 50), repeats: int = 3) -> list[dict[str, Any]]:
    out = [hinf_case(f"random n={n} seed={s}", random_stable(n, s), repeats)
           for n in sizes for s in range(seeds)]
    out += [hinf_case(f"chain q={q} zeta~1e-3", damped_chain(q), repeats) for q in chain_q]
    return out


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
