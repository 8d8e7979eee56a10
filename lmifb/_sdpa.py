"""SDPA (``sdpa-python``, optional) as a solver of the LMI problem, with its duality gap kept.

Equation numbers refer to the paper in ``../shared/paper/`` (none are used here). cvxpy's SDPA interface
maps every stop short of SDPA's own ``pdOPT`` (``pdFEAS``, ``dFEAS``, ``pFEAS``) to ``optimal_inaccurate``
and drops the numbers that say how short. In double precision SDPA regularly stops so on the H-inf
LMIs of chains with 15 and more masses, at a point that satisfies every LMI and whose objective is
within ``1e-3`` of SDPA's dual bound. :func:`solve_sdpa` runs cvxpy's data through ``sdpap.solve`` as
cvxpy does, and returns SDPA's phase, relative duality gap and dual feasibility error with the result,
so that :meth:`lmifb.LmiProblem.solve` can accept such a point *as optimal to that gap* (and say so),
after re-checking every LMI margin itself. SDPA is GPL-2: lmifb never imports it unless it is installed
and asked for (``pip install 'lmifb[sdpa]'``).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib.util import find_spec
from typing import Any

#: a stop short of ``pdOPT`` counts as optimal when the relative duality gap and the dual feasibility
#: error are at most these (the H-inf centring back-off on ``mu`` is 1e-3 too: not a looser claim)
GAP_TOLERANCE = 1e-3
DUAL_ERROR_TOLERANCE = 1e-5


@dataclass(frozen=True)
class SdpaRun:
    """What SDPA reported: ``phase`` (``pdOPT``, ``pdFEAS``, ...), the relative duality ``gap``, the
    dual feasibility error, SDPA's iterations and the wall time of the call."""

    phase: str
    gap: float | None
    dual_error: float | None
    iterations: int | None
    wall_s: float

    def near_optimal(self) -> bool:
        """A feasible stop within :data:`GAP_TOLERANCE` of the dual bound (``pdOPT`` always is)."""
        if self.phase == "pdOPT":
            return True
        return (self.phase in ("pdFEAS", "dFEAS", "pFEAS") and self.gap is not None
                and abs(self.gap) <= GAP_TOLERANCE and self.dual_error is not None
                and self.dual_error <= DUAL_ERROR_TOLERANCE)

    def describe(self) -> str:
        gap = "?" if self.gap is None else f"{abs(self.gap):.2g}"
        err = "?" if self.dual_error is None else f"{self.dual_error:.2g}"
        return f"SDPA stopped at '{self.phase}' after {self.iterations} iterations (relative gap {gap}, dual error {err})"


def sdpa_installed() -> bool:
    """True when ``sdpap`` (the ``sdpa-python`` package) can be imported; it is not imported here."""
    return find_spec("sdpap") is not None


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """SDPA's C++ core writes its warnings ("cholesky miss condition ...") to file descriptor 1; keep
    them out of the CLI's output (the phase and gap are reported in the solver note instead)."""
    sys.stdout.flush()
    python_level = contextlib.redirect_stdout(io.StringIO())   # sdpap's own print() calls (ARPACK ...)
    try:
        saved = os.dup(1)
    except OSError:          # no file descriptor 1 (embedded interpreter): nothing to silence
        with python_level:
            yield
        return
    try:
        with open(os.devnull, "w") as null, python_level:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                sys.stdout.flush()
                os.dup2(saved, 1)
    finally:
        os.close(saved)


def solve_sdpa(problem: Any, options: dict[str, Any]) -> SdpaRun:
    """Solve the cvxpy ``problem`` with SDPA (as ``problem.solve(solver="SDPA")`` does) and unpack the
    result into its variables; raise ``cvxpy.error.SolverError`` when SDPA gives nothing usable."""
    import cvxpy.settings as s
    import sdpap
    from cvxpy.error import SolverError
    from cvxpy.reductions.solvers.conic_solvers.conic_solver import dims_to_solver_dict
    from cvxpy.reductions.solvers.conic_solvers.sdpa_conif import SDPA

    t0 = time.perf_counter()
    data, chain, inverse_data = problem.get_problem_data(s.SDPA)
    dims = dims_to_solver_dict(data[s.DIMS])
    A, b, c = data[s.A], data[s.B], data[s.C]
    K = sdpap.SymCone(f=c.shape[0])                      # x free; A x - (-b) in J (cvxpy's form)
    J = sdpap.SymCone(f=dims["f"], l=dims["l"], s=tuple(dims["s"]))
    try:
        with _quiet_stdout(), warnings.catch_warnings():
            # sdpap re-computes the feasibility errors with ARPACK and warns when that fails; the
            # LMI margins are re-checked by the caller in any case
            warnings.simplefilter("ignore", RuntimeWarning)
            x, y, info, _, sdpa_info = sdpap.solve(A, -b, c, K, J, dict(options))
    except Exception as exc:  # noqa: BLE001 - any failure inside SDPA is a solver error
        raise SolverError(f"SDPA failed: {type(exc).__name__}: {exc}") from exc
    phase = str(info.get("phasevalue"))
    status = SDPA.STATUS_MAP.get(phase, s.SOLVER_ERROR)
    solution: dict[str, Any] = {s.STATUS: status}
    if status in s.SOLUTION_PRESENT:
        y = y.toarray()
        solution.update({s.VALUE: info["primalObj"], s.PRIMAL: x.toarray(),
                         s.EQ_DUAL: y[:dims["f"]], s.INEQ_DUAL: y[dims["f"]:]})
    problem.unpack_results(solution, chain, inverse_data)
    gap, err = info.get("dualityGap"), info.get("dualError")
    return SdpaRun(phase=phase, gap=None if gap is None else float(gap),
                   dual_error=None if err is None else float(err),
                   iterations=sdpa_info.get("iteration"), wall_s=time.perf_counter() - t0)
