"""Synthesis that does not give up: random controllable mechanical plants, every verdict certified.

Equation numbers refer to the paper cited in README.md. Two parts (issue 11, "Synthesis that does not
give up"):

* **robustness**: random nominal mechanical plants (``q = 1..5``, ``m = 1..2``, one disturbance force),
  every objective (``hinf``, ``min-gain``, ``feasible``), position / velocity / state feedback, regions
  ``alpha in {0.3, 10, 100} rho`` (``rho = max(1, max |lambda(A)|)``) alone or with a disk and a sector.
  One vertex, so the pair is controllable and every region is reachable by pole placement: every problem
  is feasible, and "infeasible" is always wrong. Each design is certified by ``proofs_check.verify`` on
  its plain JSON; the record keeps the verdict (or the error class) and the conditioning.
* **Riccati**: nominal state-feedback H-infinity (no region, ``z = [C1 x; 0.1 u]``, regular), ``gamma``
  of ``synthesize`` against ``gamma*``, the infimum from bisection on the H-infinity Riccati equation
  (the Hamiltonian ``[[A, H H'/g^2 - B R^-1 B'], [-C1'C1, -A']]`` has no imaginary eigenvalue and a
  stable invariant subspace with ``P = X2 X1^-1 >= 0``), computed here with scipy only, independently of
  the LMI code; with ``gain_bound`` null (the synthesis itself) and "auto" (its price).

* **gain bound**: the free-free two-mass plant of issue 11 (``benchmarks/data/free_free_two_mass_position.json``)
  and the chains "v4 end position" of :mod:`chains` (q = 2..5), each with ``gain_bound`` "auto" and
  null: verdict, ``gamma``, ``||K||`` and the largest closed-loop ``|lambda|`` (the price of the bound).

``python benchmarks/riccati_campaign.py [--plants N] [--out results/riccati_campaign.json]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

RESULTS = Path(__file__).resolve().parent / "results" / "riccati_campaign.json"
ALPHA_FACTORS = (0.3, 10.0, 100.0)


def _spd(rng: np.random.Generator, q: int, lo: float, hi: float) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(q, q)))
    return (Q * np.exp(rng.uniform(np.log(lo), np.log(hi), q))) @ Q.T


def random_plant(seed: int) -> dict[str, Any]:
    """``M q'' + D q' + K q = F u + E_w w`` (tests/strategies.py's caps: eig M in [0.1, 10], K in
    [0.1, 100], D in [0.01, 10]), canonical ``[d; v]``, performance output ``[d_1; 0.1 u]``."""
    rng = np.random.default_rng(seed)
    q, m = int(rng.integers(1, 6)), int(rng.integers(1, 3))
    M, K, Dmp = _spd(rng, q, 0.1, 10.0), _spd(rng, q, 0.1, 100.0), _spd(rng, q, 1e-2, 10.0)
    F, Ew = rng.uniform(-2, 2, (q, m)), rng.uniform(-2, 2, (q, 1))
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-Minv @ K, -Minv @ Dmp]])
    B, H = np.vstack([np.zeros((q, m)), Minv @ F]), np.vstack([np.zeros((q, 1)), Minv @ Ew])
    C = np.zeros((1 + m, 2 * q))
    C[0, 0] = 1.0
    D = np.vstack([np.zeros((1, m)), 0.1 * np.eye(m)])
    return {"A": A, "B": B, "H": H, "C": C, "D": D, "G": np.zeros((1 + m, 1)), "q": q, "m": m, "seed": seed}


def _has_hinf_solution(A: np.ndarray, B: np.ndarray, H: np.ndarray, Q: np.ndarray, R: np.ndarray,
                       gamma: float) -> bool:
    n = A.shape[0]
    Ham = np.block([[A, H @ H.T / gamma**2 - B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    lam = np.linalg.eigvals(Ham)
    if np.min(np.abs(lam.real)) < 1e-9 * max(1.0, float(np.max(np.abs(lam)))):
        return False
    T, Z, sdim = scipy.linalg.schur(Ham, sort="lhp")
    if sdim != n:
        return False
    X1, X2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(X1) > 1e12:
        return False
    P = np.linalg.solve(X1.T, X2.T).T
    P = 0.5 * (P + P.T)
    return bool(np.linalg.eigvalsh(P)[0] >= -1e-9 * max(1.0, float(np.abs(P).max())))


def riccati_gamma(pl: dict[str, Any], rel_tol: float = 1e-7) -> float:
    """``gamma*`` of the state-feedback H-inf problem by bisection (``D' C = 0``, ``G = 0``)."""
    A, B, H, C, D = pl["A"], pl["B"], pl["H"], pl["C"], pl["D"]
    Q, R = C.T @ C, D.T @ D
    hi = 1.0
    while not _has_hinf_solution(A, B, H, Q, R, hi):
        hi *= 2.0
    lo = hi / 2.0
    while lo > 1e-12 and _has_hinf_solution(A, B, H, Q, R, lo):
        hi, lo = lo, lo / 2.0
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _has_hinf_solution(A, B, H, Q, R, mid) else (mid, hi)
    return hi


def _spec(pl: dict[str, Any], feedback: str, objective: str, region: dict[str, Any],
          gain_bound: Any = "auto") -> Any:
    from lmifb import DesignSpec, Feedback, Objective, Region, plant_from_vertices

    vertex = {k: pl[k] for k in ("A", "B", "H", "C", "D", "G")}
    plant = plant_from_vertices([vertex], positions=pl["q"])
    return DesignSpec(name=f"campaign-{pl['seed']}", plant=plant, feedback=Feedback(feedback),
                      region=Region(**region), objective=Objective(objective), gain_bound=gain_bound)


def pbh_margin(A: np.ndarray, B: np.ndarray) -> float:
    """``min over lambda(A) of sigma_min([A - lambda I, B]) / ||[A B]||``: how far from uncontrollable."""
    n, scale = A.shape[0], float(np.linalg.norm(np.hstack([A, B]), 2))
    return min(float(np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)[-1])
               for lam in np.linalg.eigvals(A)) / scale


def run_one(pl: dict[str, Any], feedback: str, objective: str, region: dict[str, Any],
            gain_bound: Any = "auto") -> dict[str, Any]:
    """Synthesize, certify, record the outcome (never raises)."""
    import proofs_check
    from lmifb import synthesize
    from lmifb.errors import InfeasibleError, LmifbError

    rec: dict[str, Any] = {"seed": pl["seed"], "q": pl["q"], "m": pl["m"], "feedback": feedback,
                           "objective": objective, "region": region, "gain_bound": gain_bound,
                           "pbh": pbh_margin(pl["A"], pl["B"]), "alpha_over_rho": _alpha_over_rho(pl, region)}
    t0 = time.perf_counter()
    try:
        design = synthesize(_spec(pl, feedback, objective, region, gain_bound), solver="CLARABEL")
    except InfeasibleError as exc:
        rec.update(outcome="infeasible", why=str(exc)[:200])
    except LmifbError as exc:
        rec.update(outcome=type(exc).__name__, why=str(exc)[:200])
    else:
        rec["gamma"] = design.gamma
        rec["conditioning"] = design.conditioning
        rec["solver"] = None if design.solver is None else design.solver.name
        cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
        rec["outcome"] = cert.verdict.value
        rec["why"] = "; ".join(f"{c.id} ({c.status.value})" for c in cert.checks if not c.passed)[:200]
    rec["time_s"] = time.perf_counter() - t0
    if rec["outcome"] != "certified":
        rec["placement_reaches"] = placement_reaches(pl, feedback, region)
    return rec


def placement_reaches(pl: dict[str, Any], feedback: str, region: dict[str, Any]) -> bool:
    """Whether an independent pole placement (``scipy.signal.place_poles``, method YT, three spreads of
    real poles beyond ``alpha`` and inside the disk) gives a binary64 gain whose numpy closed-loop poles
    lie in the region: the measured cause when no design is found (no LMI code involved)."""
    import warnings

    from scipy.signal import place_poles

    from lmifb.augment import augment

    spec = _spec(pl, feedback, "feasible", region)
    v = augment(spec.plant, spec.feedback)[0]
    n, alpha, radius = v.A.shape[0], float(region.get("alpha") or 0.0), region.get("radius")
    theta = region.get("theta_deg")
    for lo, hi in ((1.2, 2.0), (1.5, 3.0), (1.1, 1.6)):
        base = max(alpha, 1.0)
        top = hi * base if radius is None else min(hi * base, 0.9 * radius)
        if not top > lo * base:
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                K = place_poles(v.A, v.B, -np.linspace(lo * base, top, n), method="YT", maxiter=100).gain_matrix
        except (ValueError, np.linalg.LinAlgError):
            continue
        lam = np.linalg.eigvals(v.A - v.B @ K)
        ok = lam.real < -alpha
        if radius is not None:
            ok &= np.abs(lam) < radius
        if theta is not None:
            ok &= np.abs(lam.imag) < -lam.real * np.tan(np.radians(theta))
        if np.all(ok):
            return True
    return False


def _alpha_over_rho(pl: dict[str, Any], region: dict[str, Any]) -> float | None:
    rho = max(1.0, float(np.max(np.abs(np.linalg.eigvals(pl["A"])))))
    return None if region.get("alpha") is None else round(region["alpha"] / rho, 6)


def robustness_cases(seeds: list[int]) -> list[tuple[dict[str, Any], str, str, dict[str, Any]]]:
    out = []
    for seed in seeds:
        pl = random_plant(seed)
        rho = max(1.0, float(np.max(np.abs(np.linalg.eigvals(pl["A"])))))
        for k, factor in enumerate(ALPHA_FACTORS):
            alpha = factor * rho
            objective = ("hinf", "min-gain", "feasible")[(seed + k) % 3]
            feedback = ("position", "velocity", "state")[(seed + 2 * k) % 3]
            out.append((pl, feedback, objective, {"alpha": alpha}))
            out.append((pl, feedback, objective, {"alpha": alpha, "radius": 4 * alpha + 2 * rho,
                                                  "theta_deg": 60.0}))
        out.append((pl, ("position", "velocity", "state")[seed % 3], "hinf", {}))
    return out


def gain_bound_records() -> list[dict[str, Any]]:
    """Free-free plant and v4 end-position chains, with and without the default gain bound."""
    from chains import chain_design

    import proofs_check
    from lmifb import load_design, synthesize
    from lmifb.errors import LmifbError

    root = Path(__file__).resolve().parents[1]
    docs = [("free-free two-mass", json.loads((root / "benchmarks" / "data" / "free_free_two_mass_position.json")
                                               .read_text()))]
    docs += [(f"chain v4 end position q={q}", chain_design(q, 4, "end", "position", timeout_s=None))
             for q in (2, 3, 4, 5)]
    out = []
    for name, doc in docs:
        for bound in ("auto", None):
            rec: dict[str, Any] = {"case": name, "gain_bound": bound}
            t0 = time.perf_counter()
            try:
                design = synthesize(load_design({**doc, "gain_bound": bound}), solver="CLARABEL")
            except LmifbError as exc:
                rec.update(outcome=type(exc).__name__, why=str(exc)[:160])
            else:
                cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
                rec.update(outcome=cert.verdict.value, gamma=design.gamma, conditioning=design.conditioning,
                           why="; ".join(c.id for c in cert.checks if not c.passed)[:160])
            rec["time_s"] = time.perf_counter() - t0
            out.append(rec)
            print(f"  {name} bound={bound}: {rec['outcome']} gamma={rec.get('gamma')} "
                  f"{rec.get('conditioning')}", file=sys.stderr)
    return out


def summarize(robust: list[dict[str, Any]], riccati: list[dict[str, Any]]) -> dict[str, Any]:
    certified = sum(r["outcome"] == "certified" for r in robust)
    ratios = [r["ratio"] for r in riccati if r.get("ratio") is not None]
    bounded = [r["ratio_auto"] for r in riccati if r.get("ratio_auto") is not None]
    return {"cases": len(robust), "certified": certified,
            "infeasible": sum(r["outcome"] == "infeasible" for r in robust),
            "outcomes": {o: sum(r["outcome"] == o for r in robust) for o in sorted({r["outcome"] for r in robust})},
            "by_alpha": {str(f): [sum(r["outcome"] == "certified" for r in robust if r["alpha_over_rho"] == f),
                                  sum(r["alpha_over_rho"] == f for r in robust)]
                         for f in sorted({r["alpha_over_rho"] for r in robust if r["alpha_over_rho"] is not None})},
            "by_q": {str(q): [sum(r["outcome"] == "certified" for r in robust if r["q"] == q),
                              sum(r["q"] == q for r in robust)] for q in sorted({r["q"] for r in robust})},
            "riccati_plants": len(riccati), "riccati_designed": len(ratios),
            "ratio_median": statistics.median(ratios) if ratios else None,
            "ratio_max": max(ratios) if ratios else None,
            "ratio_auto_median": statistics.median(bounded) if bounded else None,
            "ratio_auto_max": max(bounded) if bounded else None}


def _pct(a: int, b: int) -> str:
    return f"{a} / {b} ({100 * a / b:.0f} %)" if b else "–"


def section(data: dict[str, Any] | None, targets: list[list[Any]]) -> list[str]:
    """docs/benchmarks.md section 10 (``benchmarks/make_report.py``) from results/riccati_campaign.json."""
    if not data:
        return []
    s = data["summary"]
    lines = ["## 10. Synthesis that does not give up (random plants, Riccati optimum; issue 11)", "",
             "`benchmarks/riccati_campaign.py`: random nominal mechanical plants (q = 1..5, m = 1..2, one "
             "disturbance force; tests/strategies.py caps), so that every problem below is feasible. "
             "*Robustness*: per plant three decay rates alpha = (0.3, 10, 100) rho (rho = max(1, max "
             "|lambda(A)|)), each alone and with a disk and a 60 degree sector, plus H-inf alone; objective and "
             "feedback rotate; each design certified by `proofs_check.verify` (default `gain_bound`). "
             "*Riccati*: nominal state-feedback H-inf (z = [d_1; 0.1 u]) against gamma* from bisection on the "
             "H-inf Riccati equation (scipy, Hamiltonian), with `gain_bound` null and \"auto\". "
             f"Wall time {s['wall_s']:.0f} s.", ""]
    ok_pct = s["certified"] / s["cases"] if s["cases"] else 0.0
    targets.append(["11: random plants certified >= 99 %", _pct(s["certified"], s["cases"]), ok_pct >= 0.99])
    targets.append(["11: none called infeasible", f"{s['infeasible']} infeasible", s["infeasible"] == 0])
    med, worst = s["ratio_median"], s["ratio_max"]
    targets.append(["11: gamma / gamma* median <= 1.002 (no bound)", f"{med:.5f}" if med else "–",
                    med is not None and med <= 1.002])
    targets.append(["11: gamma / gamma* max <= 1.01 (no bound)", f"{worst:.5f} ({s['riccati_designed']} of "
                    f"{s['riccati_plants']} designed)" if worst else "–",
                    worst is not None and worst <= 1.01 and s["riccati_designed"] == s["riccati_plants"]])
    lines += ["**Outcomes** (robustness part)", ""]
    lines += ["| outcome | designs |", "|---|---|"] + [f"| {k} | {v} |" for k, v in s["outcomes"].items()] + [""]
    lines += ["| alpha / rho | certified |", "|---|---|"]
    lines += [f"| {k} | {_pct(*v)} |" for k, v in s["by_alpha"].items()] + [""]
    lines += ["| q | certified |", "|---|---|"] + [f"| {k} | {_pct(*v)} |" for k, v in s["by_q"].items()] + [""]
    bins = (("< 1e-3", 0.0, 1e-3), ("1e-3 .. 1e-2", 1e-3, 1e-2), (">= 1e-2", 1e-2, np.inf))
    robust = data.get("robustness", [])
    returned = [r for r in robust if r["outcome"] in ("inconclusive", "not-certified")]
    conds = [r["conditioning"]["cond_X"] for r in returned if (r.get("conditioning") or {}).get("cond_X")]
    spread = f"{min(conds):.1g} to {max(conds):.1g}" if conds else "–"
    lines += ["Against the plant's distance to uncontrollability (PBH margin: min over lambda(A) of "
              "sigma_min([A - lambda I, B]) / ||[A B]||). Moving every pole, weakly controllable modes included, "
              "beyond -alpha needs an ill-conditioned Lyapunov matrix: the designs that came back but were not "
              f"certified have cond X from {spread}, where the stored X, M, K no longer resolve the LMI margins "
              "in double precision (the checker says inconclusive, or proves an LMI violated exactly: "
              "not-certified); the others end SolverError (inconclusive, never infeasible).", "",
              "| PBH margin | certified |", "|---|---|"]
    lines += [f"| {name} | {_pct(sum(r['outcome'] == 'certified' for r in robust if lo <= r['pbh'] < hi), sum(lo <= r['pbh'] < hi for r in robust))} |"
              for name, lo, hi in bins] + [""]
    failed = [r for r in robust if r["outcome"] != "certified"]
    reach = {id(r): r["placement_reaches"] if "placement_reaches" in r else
             placement_reaches(random_plant(r["seed"]), r["feedback"], r["region"]) for r in failed}
    lines += ["**Why the others are not certified** (measured). For each design that is not certified, "
              "`placement_reaches`: does an independent pole placement (scipy `place_poles`, no LMI code) give a "
              "binary64 gain whose numpy poles lie in the region? If not, even an algorithm made for the job "
              "finds no double-precision gain that does it (evidence that the problem is beyond binary64, not "
              "a proof); if it does, the remaining cause is the SDP's numerics or the checker's. Returned "
              "designs: the first check family that is not passed.", "",
              "| outcome | designs | pole placement reaches the region | does not |", "|---|---|---|---|"]
    for oc in sorted({r["outcome"] for r in failed}):
        rs = [r for r in failed if r["outcome"] == oc]
        lines.append(f"| {oc} | {len(rs)} | {sum(reach[id(r)] for r in rs)} | {sum(not reach[id(r)] for r in rs)} |")
    blockers: dict[str, int] = {}
    for r in failed:
        if r["outcome"] in ("inconclusive", "not-certified") and r.get("why"):
            fam = r["why"].split(";")[0].split(" ")[0].split(".")[0]
            blockers[fam] = blockers.get(fam, 0) + 1
    solvers: dict[str, int] = {}
    for r in robust:
        if r["outcome"] == "certified" and r.get("solver"):
            solvers[r["solver"]] = solvers.get(r["solver"], 0) + 1
    lines += ["", "First check family not passed (returned designs): "
              + (", ".join(f"`{k}` {v}" for k, v in sorted(blockers.items(), key=lambda kv: -kv[1])) or "–")
              + ". Certified designs by the solver that answered: "
              + (", ".join(f"{k} {v}" for k, v in sorted(solvers.items())) or "– (not recorded)")
              + " (`place_poles`: the pole-placement point of lmifb/_placement.py).", ""]
    lines += [f"**Riccati**: {s['riccati_designed']} of {s['riccati_plants']} plants designed and certified "
              f"without a bound; gamma / gamma* median {s['ratio_median']:.5f}, max {s['ratio_max']:.5f}; with "
              f"the default bound median {s['ratio_auto_median']:.5f}, max {s['ratio_auto_max']:.5f} (the price "
              "of the bound).", ""]
    rows = [[r["case"], "auto" if r["gain_bound"] else "null", r["outcome"], r.get("gamma"),
             (r.get("conditioning") or {}).get("gain_norm"), (r.get("conditioning") or {}).get("max_abs_pole"),
             (r.get("conditioning") or {}).get("cond_X"), (r.get("conditioning") or {}).get("gain_bound")]
            for r in data.get("gain_bound", [])]
    lines += ["**Gain bound** (default r_b = 10 max(rho(A_i), alpha, 1), LMI (15) on the same X): the free-free "
              "two-mass plant of issue 11 and the `v4 end position` chains, with and without it.", ""]
    header = ["case", "gain_bound", "verdict", "gamma", "norm K", "max abs pole", "cond X", "r_b"]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join("–" if c is None else f"{c:.4g}" if isinstance(c, float) else str(c) for c in r)
              + " |" for r in rows]
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=30, help="random plants per part (default 30)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    bounded = gain_bound_records()
    robust = []
    for pl, fb, obj, region in robustness_cases(list(range(args.plants))):
        rec = run_one(pl, fb, obj, region)
        robust.append(rec)
        print(f"  q={rec['q']} {fb:8s} {obj:8s} {json.dumps(region):60s} {rec['outcome']:14s} "
              f"{rec['time_s']:.1f}s {rec.get('why', '')[:80]}", file=sys.stderr)
    riccati = []
    for seed in range(1000, 1000 + args.plants):
        pl = random_plant(seed)
        star = riccati_gamma(pl)
        rec = {"seed": seed, "q": pl["q"], "m": pl["m"], "gamma_star": star}
        for key, bound in (("", None), ("_auto", "auto")):
            one = run_one(pl, "state", "hinf", {}, bound)
            rec["outcome" + key], rec["gamma" + key] = one["outcome"], one.get("gamma")
            ok = one["outcome"] == "certified" and one.get("gamma") is not None
            rec["ratio" + key] = one["gamma"] / star if ok else None
        riccati.append(rec)
        print(f"  riccati seed={seed} q={pl['q']} gamma*={star:.6g} ratio={rec['ratio']} "
              f"auto={rec['ratio_auto']}", file=sys.stderr)
    summary = summarize(robust, riccati)
    summary["wall_s"] = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"summary": summary, "gain_bound": bounded, "robustness": robust,
                                    "riccati": riccati},
                                   indent=1, default=float) + "\n")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
