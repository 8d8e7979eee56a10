"""Exact H-infinity norm: proofs_check.hinf.hinf_norm against slycot AB13DD (ISSUE 14, first target).

Equation numbers refer to the paper in ``../shared/paper/`` (none are used here). Four families at each
order ``n``: random stable systems (1 x 1 and 4 x 4) and lightly damped mass--spring chains (1 x 1 and
4 x 4, random masses and springs in ``[0.5, 2]``, light Rayleigh damping). For every system the three
timings are taken side by side in the same loop (medians over ``repeats``): ``hinf_norm`` with its
certified bracket, AB13DD (``tol = 1e-10``), and one dense eigenvalue computation of the ``2n x 2n``
Hamiltonian at the level of the norm (``numpy.linalg.eigvals``), the floor of any Hamiltonian
method; interleaved, minimum over ``repeats`` rounds. Where the two norms differ by more than 1e-9,
mpmath evaluates sigma_max at both frequencies and decides. Run with one BLAS thread. With a
``baseline`` revision, proofs_check as of that git revision (:func:`baseline_from_git`) is timed in the
same interleaved loop, so that before and after are compared on the same load.
"""

from __future__ import annotations

import importlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

FAMILIES = ("random 1x1", "random 4x4", "chain 1x1", "chain 4x4")


def random_system(n: int, seed: int, io: int) -> tuple[np.ndarray, ...]:
    """Gaussian ``A`` shifted so that ``max Re lambda = -(0.1 + U(0, 1))``; ``io`` inputs and outputs."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + 0.1 + rng.uniform()) * np.eye(n)
    return A, rng.standard_normal((n, io)), rng.standard_normal((io, n)), np.zeros((io, io))


def chain_system(n: int, seed: int, io: int) -> tuple[np.ndarray, ...]:
    """``q = n / 2`` masses in a chain tied to a wall; damping ``c K`` with ``c`` log-uniform in
    ``[1e-4, 1e-2]`` (modal damping ``c w / 2``); forces at and positions of ``io`` spread masses."""
    rng = np.random.default_rng(seed)
    q = n // 2
    k = rng.uniform(0.5, 2.0, q)
    K = np.diag(k + np.append(k[1:], 0.0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    minv = 1.0 / rng.uniform(0.5, 2.0, q)
    c = 10 ** rng.uniform(-4, -2)
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-minv[:, None] * K, -c * minv[:, None] * K]])
    at = np.unique(np.linspace(0, q - 1, io).round().astype(int))
    B = np.zeros((n, at.size))
    B[q + at, np.arange(at.size)] = minv[at]
    C = np.zeros((at.size, n))
    C[np.arange(at.size), at[::-1]] = 1.0
    return A, B, C, np.zeros((at.size, at.size))


def system(family: str, n: int, seed: int) -> tuple[np.ndarray, ...]:
    kind, io = family.split()
    make = random_system if kind == "random" else chain_system
    return make(n, seed, int(io.split("x")[0]))


def ab13dd(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> tuple[float, float]:
    """AB13DD's peak gain and its frequency."""
    import slycot

    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    gpeak, fpeak = slycot.ab13dd("C", "I", "N", "Z", n, m, p, A, np.eye(n), B, C, D, tol=1e-10)
    return float(gpeak), float(fpeak)


def mp_sigma_max(A, B, C, D, w: float, digits: int = 30) -> float:
    """sigma_max(G(jw)) of the float matrices in mpmath (the referee when the two methods disagree)."""
    import mpmath

    with mpmath.workdps(digits):
        n = A.shape[0]
        M = mpmath.matrix(n, n)
        for i in range(n):
            for j in range(n):
                M[i, j] = -mpmath.mpf(float(A[i, j]))
            M[i, i] += mpmath.mpc(0, w)
        X = mpmath.matrix(n, B.shape[1])
        for k in range(B.shape[1]):
            x = mpmath.lu_solve(M, mpmath.matrix(B[:, k].tolist()))
            for i in range(n):
                X[i, k] = x[i]
        G = mpmath.matrix(C.tolist()) * X + mpmath.matrix(D.tolist())
        if G.rows == 1 or G.cols == 1:
            return float(mpmath.sqrt(mpmath.fsum(abs(G[i, j]) ** 2 for i in range(G.rows)
                                                 for j in range(G.cols))))
        return float(mpmath.sqrt(max(mpmath.re(e) for e in mpmath.eighe(G.H * G, eigvals_only=True))))


def _hamiltonian_eig(A: np.ndarray, B: np.ndarray, C: np.ndarray, gamma: float) -> Callable[[], Any]:
    """One dense eigenvalue computation of the Hamiltonian at the level of the norm."""
    Hm = np.block([[A, B @ B.T / gamma**2], [-C.T @ C, -A.T]])
    return lambda: np.linalg.eigvals(Hm)


def _timed(fns: list[Callable[[], Any]], repeats: int) -> tuple[list[float], list[Any]]:
    """Minimum over ``repeats`` rounds, the functions interleaved within each round (the machine is
    shared: preemption hits all three alike, and the minimum is the least disturbed run)."""
    best, outs = [float("inf")] * len(fns), [None] * len(fns)
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            outs[k] = fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best, outs


def baseline_module(rev: str) -> Any:
    """``proofs_check.hinf`` as of git revision ``rev``, exported to a temporary directory and
    imported as ``proofs_check_at_<rev>.hinf`` (its relative imports stay inside it)."""
    name = "proofs_check_at_" + "".join(c for c in rev if c.isalnum())
    if name not in sys.modules:
        root = Path(__file__).resolve().parent.parent
        folder = Path(tempfile.mkdtemp(prefix="hinf-baseline-"))
        archive = subprocess.run(["git", "-C", str(root), "archive", rev, "proofs_check"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
        (folder / "proofs_check").rename(folder / name)
        sys.path.insert(0, str(folder))
    return importlib.import_module(f"{name}.hinf")


def baseline_from_git(rev: str) -> Callable[..., Any]:
    """``hinf_norm`` of the ``proofs_check`` package as of git revision ``rev``
    (:func:`baseline_module`)."""
    return baseline_module(rev).hinf_norm


def certificate_systems(family: str, n: int, seed: int, vertices: int = 4,
                        points: int = 50) -> tuple[list[tuple], list[tuple]]:
    """A certificate's H-infinity workload: ``vertices`` systems ``s_k A - d_k a I`` (the family's
    ``A`` with its time scale changed by ``s_k`` in [0.8, 1.2] and its damping raised by ``d_k`` in
    [0, 0.5] times its decay rate ``a``; the same B, C, D), and ``points`` systems on the simplex of
    those vertices. Every point is stable: a convex combination is again ``s A - d a I``."""
    A, B, C, D = system(family, n, seed)
    rng = np.random.default_rng(seed + 7)
    decay = -float(np.linalg.eigvals(A).real.max())
    verts = [(s * A - d * decay * np.eye(n), B, C, D)
             for s, d in zip(rng.uniform(0.8, 1.2, vertices), rng.uniform(0.0, 0.5, vertices),
                             strict=True)]
    beta = rng.dirichlet(np.ones(vertices), points)
    grid = [(sum(b * v[0] for b, v in zip(row, verts, strict=True)), B, C, D) for row in beta]
    return verts, grid


def certificate_cost(sizes: tuple[int, ...] = (10, 20, 40), families: tuple[str, ...] = (
        "random 1x1", "chain 4x4"), seeds: int = 3, repeats: int = 3,
        baseline_rev: str | None = None) -> dict[str, Any]:
    """What a certificate pays for its H-infinity checks: ``check_hinf`` on 4 vertices (the certified
    bracket per vertex, Theorem 1, and the grid lower bound of ``hinf-grid``) plus ``hinf_norm_many``
    on 50 simplex points, against AB13DD on the same 54 systems (one norm each, no second method);
    with ``baseline_rev``, proofs_check of that revision in the same interleaved loop."""
    from proofs_check import hinf

    base = baseline_module(baseline_rev) if baseline_rev else None
    rows = []
    for n in sizes:
        for family in families:
            times: dict[str, list[float]] = defaultdict(list)
            for seed in range(seeds):
                verts, grid = certificate_systems(family, n, seed)
                worst = max(ab13dd(*v)[0] for v in verts + grid)
                gamma = 1.05 * worst

                def run(mod, verts=verts, grid=grid, gamma=gamma):
                    mod.check_hinf(verts, gamma)
                    mod.hinf_norm_many(grid)

                every = verts + grid
                fns = [lambda: run(hinf), lambda every=every: [ab13dd(*v) for v in every]]
                if base is not None:
                    fns.append(lambda: run(base))
                best, _ = _timed(fns, repeats)
                times["ours"].append(best[0])
                times["ab13dd"].append(best[1])
                if base is not None:
                    times["baseline"].append(best[2])
            med = statistics.median
            row = {"n": n, "family": family, "seeds": seeds,
                   "ours_ms": 1e3 * med(times["ours"]), "ab13dd_ms": 1e3 * med(times["ab13dd"]),
                   "ratio_ab13dd": med(a / b for a, b in zip(times["ours"], times["ab13dd"],
                                                             strict=True))}
            if base is not None:
                row.update(baseline_ms=1e3 * med(times["baseline"]),
                           speedup=med(b / a for a, b in zip(times["ours"], times["baseline"],
                                                             strict=True)))
            rows.append(row)
    return {"rows": rows, "baseline_rev": baseline_rev,
            "run": {"start_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                    "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "repeats": repeats}}


def one_case(family: str, n: int, seed: int, repeats: int = 5,
             baseline: Callable[..., Any] | None = None) -> dict[str, Any]:
    from proofs_check.hinf import hinf_norm

    A, B, C, D = system(family, n, seed)
    record: dict[str, Any] = {"family": family, "n": n, "seed": seed}
    try:
        h = hinf_norm(A, B, C, D)
    except Exception as exc:  # noqa: BLE001 - a crash is a failure of the run, recorded
        return {**record, "failure": f"hinf_norm raised {exc!r}"}
    fns = [lambda: hinf_norm(A, B, C, D), lambda: ab13dd(A, B, C, D),
           _hamiltonian_eig(A, B, C, max(h.value, 1e-300))]
    if baseline is not None:
        fns.append(lambda: baseline(A, B, C, D))
    times, outs = _timed(fns, repeats)
    (t_ours, t_ref, t_eig), (ref, f_ref) = times[:3], outs[1]
    if baseline is not None:
        record.update(baseline_s=times[3], baseline_value=outs[3].value)
    rel = abs(h.value - ref) / max(abs(ref), 1e-300)
    failure, referee = None, None
    if h.stability != "stable" or not np.isfinite(h.value):
        failure = f"stability {h.stability}"
    elif h.rtol > 1e-9 * (1 + 1e-6):
        failure = f"bracket {h.rtol:.2g} wider than 1e-9"
    elif rel > 1e-9:   # the referee: sigma_max in mpmath at both frequencies
        ours_true, ref_true = mp_sigma_max(A, B, C, D, h.frequency), mp_sigma_max(A, B, C, D, f_ref)
        referee = {"ours_true": ours_true, "ab13dd_true": ref_true,
                   "ab13dd_error": (ref - ref_true) / ref_true}
        if h.value > ours_true * (1 + 1e-13):
            failure = "value above sigma_max at its own frequency (mpmath)"
        elif ref_true > h.value * (1 + h.rtol) * (1 + 1e-13):
            failure = "AB13DD's frequency gives more than the certified upper bound (mpmath)"
    return {**record, "ours": h.value, "rtol": h.rtol, "ab13dd": ref, "ab13dd_frequency": f_ref,
            "rel_diff": rel, "referee": referee, "ours_s": t_ours, "ab13dd_s": t_ref,
            "eig_s": t_eig, "iterations": h.iterations, "method": h.method, "failure": failure}


def suite(sizes: tuple[int, ...] = (10, 20, 40, 60, 100), per_row: int = 25,
          repeats: int = 5, baseline_rev: str | None = None) -> dict[str, Any]:
    """Every family at every size, ``per_row`` seeds each (500 systems by default); with
    ``baseline_rev``, the checker of that git revision is timed alongside."""
    baseline = baseline_from_git(baseline_rev) if baseline_rev else None
    run = {"start_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "repeats": repeats,
           "load_average_start": os.getloadavg()[0], "baseline_rev": baseline_rev,
           "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS")}
    records = [one_case(f, n, s, repeats, baseline) for n in sizes for f in FAMILIES
               for s in range(per_row)]
    run["load_average_end"] = os.getloadavg()[0]
    return {"records": records, "rows": summarize(records), "run": run}


def _refereed(r: dict[str, Any]) -> float:
    """Relative difference to the norm where mpmath refereed (AB13DD's own evaluation error
    removed: sigma_max at AB13DD's frequency, evaluated exactly), else to AB13DD's value."""
    if r.get("referee"):
        true = max(r["referee"]["ab13dd_true"], r["referee"]["ours_true"])
        return abs(r["ours"] - true) / true
    return r["rel_diff"]


def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Median times and ratios per (family, n); failures and the worst agreement."""
    rows = []
    keys = sorted({(r["n"], r["family"]) for r in records}, key=lambda k: (k[0], FAMILIES.index(k[1])))
    for n, family in keys:
        group = [r for r in records if r["n"] == n and r["family"] == family]
        ok = [r for r in group if "ours_s" in r]
        med = statistics.median
        rows.append({"n": n, "family": family, "systems": len(group),
                     "failures": sum(r.get("failure") is not None for r in group),
                     "ours_ms": 1e3 * med(r["ours_s"] for r in ok),
                     "ab13dd_ms": 1e3 * med(r["ab13dd_s"] for r in ok),
                     "eig_ms": 1e3 * med(r["eig_s"] for r in ok),
                     "ratio_ab13dd": med(r["ours_s"] / r["ab13dd_s"] for r in ok),
                     "ratio_eig": med(r["ours_s"] / r["eig_s"] for r in ok),
                     "worst_rel_diff": max(r["rel_diff"] for r in ok),
                     "worst_rel_diff_refereed": max(_refereed(r) for r in ok),
                     "worst_rtol": max(r["rtol"] for r in ok),
                     "max_iterations": max(r["iterations"] for r in ok)})
        if all("baseline_s" in r for r in ok):
            rows[-1].update(baseline_ms=1e3 * med(r["baseline_s"] for r in ok),
                            ratio_baseline=med(r["baseline_s"] / r["ours_s"] for r in ok))
    return rows


if __name__ == "__main__":  # quick look: python benchmarks/hinf_suite.py [per_row [baseline_rev]]
    out = suite(per_row=int(sys.argv[1]) if len(sys.argv) > 1 else 5,
                baseline_rev=sys.argv[2] if len(sys.argv) > 2 else None)
    for row in out["rows"]:
        print("  ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))
    for r in out["records"]:
        if r.get("failure"):
            print("FAIL", r["family"], r["n"], r["seed"], r["failure"])
