"""One design, one setting, one record: the unit of benchmark tasks 1 and 2.

Equation numbers refer to the paper cited in README.md. A *setting* is how the LMIs of Theorems 1-2
are solved:

* ``lmifb-default``: ``synthesize(spec)`` as shipped (Clarabel at its own tolerances, balanced then
  rescaled solves, analytic centre, retry scalings, SCS fallback when Clarabel fails numerically);
* ``lmifb-clarabel``: the same pinned to Clarabel (no SCS fallback);
* ``lmifb-scs``, ``lmifb-cvxopt``, ``lmifb-sdpa``: lmifb's formulation with that solver;
* ``naive-clarabel`` (the baseline), ``naive-scs``, ``naive-sdpa``: :mod:`naive`, a fresh unscaled
  cvxpy problem (``naive-sdpa`` is the side-by-side formulation of the scale issue: plain cvxpy, SDPA).

Every design that comes back is certified by ``proofs_check.verify`` on its plain JSON.
"""

from __future__ import annotations

import json
import time
from typing import Any

from _capped import run_capped

CAP_S = 60.0
CERTIFY_S = 60.0   # proofs_check's own budget on top of the design's (about 30 s at n = 41 here)
SETTINGS = ("lmifb-default", "lmifb-clarabel", "lmifb-scs", "lmifb-cvxopt", "lmifb-sdpa",
            "naive-clarabel", "naive-scs", "naive-sdpa")


def _lmifb(spec: Any, setting: str, cap_s: float) -> tuple[Any, dict[str, Any]]:
    from lmifb.errors import AssumptionError, InfeasibleError, SolverError
    from lmifb.synthesis import synthesize

    solver = {"lmifb-default": None, "lmifb-scs": "SCS", "lmifb-cvxopt": "CVXOPT",
              "lmifb-sdpa": "SDPA"}.get(setting, "CLARABEL")
    try:
        design = synthesize(spec, solver=solver, timeout_s=cap_s)
    except AssumptionError as exc:
        return None, {"status": "refused", "why": str(exc)[:160]}
    except InfeasibleError as exc:
        kind = "infeasible (certificate)" if exc.status in ("infeasible", "infeasible_inaccurate") \
            else "infeasible (diagnosed after numerical failure)"
        return None, {"status": kind, "solver_status": exc.status, "why": str(exc)[:160]}
    except SolverError as exc:
        return None, {"status": "numerical", "solver_status": exc.status, "why": str(exc)[:160]}
    rep = design.solver
    return design, {"status": "optimal", "solver_status": rep.status, "solver": rep.name,
                    "note": rep.note, "solve_s": rep.solve_time_s, "build_s": rep.setup_time_s}


def _naive(spec: Any, setting: str, cap_s: float) -> tuple[Any, dict[str, Any]]:
    from naive import naive_solve

    out = naive_solve(spec, setting.removeprefix("naive-").upper(), cap_s)
    ok = out["design"] is not None
    return out["design"], {"status": "optimal" if ok else "numerical", "solver_status": out["status"],
                           "solve_s": out["solve_s"], "build_s": out["build_s"]}


def certify(design: Any) -> dict[str, Any]:
    import proofs_check

    t0 = time.perf_counter()
    cert = proofs_check.verify(json.loads(json.dumps(design.to_json())))
    bad = [c for c in cert.checks if not c.passed]
    why = "; ".join(f"{c.id} ({c.status.value})" for c in bad[:3])
    return {"verdict": cert.verdict.value, "certify_s": time.perf_counter() - t0, "why": why}


def design_record(doc: dict[str, Any], setting: str, cap_s: float = CAP_S) -> dict[str, Any]:
    """Load ``doc``, solve it with ``setting`` and certify (in the calling process)."""
    from lmifb.design_file import load_design

    t0, c0 = time.perf_counter(), time.process_time()
    spec = load_design(doc)
    run = _naive if setting.startswith("naive") else _lmifb
    design, rec = run(spec, setting, cap_s)
    rec["total_s"] = time.perf_counter() - t0
    # CPU time of the design in this process: on the shared machine the wall time is several times it
    rec["cpu_s"] = time.process_time() - c0
    rec["gamma"] = None if design is None else design.gamma
    rec["verdict"] = "not-run"
    if design is not None:
        rec.update(certify(design))
    return rec


def _preload() -> None:
    """Import the packages once in the parent, so that no forked child spends its budget importing
    them (several seconds on a loaded machine: not a cost of synthesis)."""
    import importlib.util

    import cvxpy  # noqa: F401

    import lmifb.synthesis  # noqa: F401
    import proofs_check  # noqa: F401

    if importlib.util.find_spec("sdpap") is not None:
        import sdpap  # noqa: F401


def capped_record(doc: dict[str, Any], setting: str, cap_s: float = CAP_S) -> dict[str, Any]:
    """:func:`design_record` in a forked child killed after ``cap_s`` (+ :data:`CERTIFY_S` for
    certification); the record keeps its budget as ``cap_s``."""
    _preload()
    rec = run_capped(design_record, (doc, setting, cap_s), cap_s + CERTIFY_S)
    if rec.get("total_s", 0.0) > cap_s and rec["status"] == "optimal":
        rec["status"] = f"optimal (over the {cap_s:.0f} s budget)"
    rec["cap_s"] = cap_s
    return rec


def certified(rec: dict[str, Any]) -> bool:
    """Certified by proofs_check, the design within its budget (``cap_s``, 60 s unless recorded)."""
    return rec.get("verdict") == "certified" and rec.get("total_s", 1e9) <= rec.get("cap_s", CAP_S)
