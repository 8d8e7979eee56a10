"""Certified bounds of a fixed gain from the analysis LMIs of :mod:`lmifb._pdlf_lmis`.

Equation numbers refer to the paper cited in README.md. Each bound is the best level (decay rate
alpha, disk radius r, sector angle theta, or mu = gamma^2) for which a certificate was found (by
bisection for the regions, by minimization for mu) AND proved by :mod:`proofs_check.pdlf` on the plain
results document (floating point with rigorous bounds and exact rational arithmetic). A
parameter-dependent bound is never worse than the quadratic one: the quadratic certificate ``P`` is
also a parameter-dependent one with ``P_i = P`` and the multipliers of :func:`embedded` (see
``docs/proofs.md``), which is proved the same way and kept when it is better.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ._pdlf_lmis import Loop, balancing, hinf_certificate, region_certificate, region_matrices

Verifier = Callable[[dict[str, Any]], bool]
_ITERATIONS = 22
_RTOL = 1e-4


def _bracket(family: str, worst: float) -> tuple[float, float, bool]:
    """``(feasible-side start, infeasible-side start, larger is better)`` of the bisection."""
    if family == "alpha":
        return 0.0, max(worst, 0.0), True
    if family == "radius":
        return 4.0 * max(worst, 1e-300), worst, False
    return 89.99, worst, False


def bisect_region(loops: list[Loop], family: str, worst: float, kind: str, verify: Verifier
                  ) -> tuple[float, dict[str, Any]] | None:
    """Best proved level of ``family`` for the gain (``worst``: the sampled worst value, a bound the
    certificate cannot pass); None when not even the loosest level could be certified."""
    T = balancing(loops)
    good, bad, larger = _bracket(family, worst)
    found = region_certificate(loops, family, good, kind, "closed-loop", T)
    if found is None and family == "radius":
        good *= 16.0
        found = region_certificate(loops, family, good, kind, "closed-loop", T)
    if found is None:
        return None
    history = [(good, found[1])]
    for _ in range(_ITERATIONS):
        if abs(good - bad) <= _RTOL * max(abs(good), abs(bad), 1e-12):
            break
        mid = (good + bad) / 2
        attempt = region_certificate(loops, family, mid, kind, "closed-loop", T)
        if attempt is None:
            bad = mid
        else:
            good = mid
            history.append((mid, attempt[1]))
    for level, cert in reversed(history[-4:] if len(history) > 1 else history):
        if verify(cert):
            return level, cert
    return None


def certify_hinf(loops: list[Loop], kind: str, verify: Verifier) -> tuple[float, dict[str, Any]] | None:
    """Smallest proved ``mu`` (the stored level is raised by at most 1e-3 relative until proved)."""
    found = hinf_certificate(loops, kind, "closed-loop", balancing(loops, output=True))
    if found is None:
        return None
    mu, cert = found
    for factor in (1.0, 1.00001, 1.0001, 1.001):
        trial = {**cert, "param": mu * factor}
        if verify(trial):
            return mu * factor, trial
    return None


def embedded(cert: dict[str, Any], loops: list[Loop], epsilon: float) -> dict[str, Any]:
    """The quadratic certificate ``cert`` as a parameter-dependent one: ``P_i = P``, ``F = M (x) P``
    (``F = P``, ``J = 0`` for hinf) and ``G = epsilon (I (x) P)``."""
    P = np.array(cert["P"][0], dtype=float)
    if cert["family"] == "hinf":
        k, F = 1, P
        J = np.zeros((loops[0][1].shape[1], P.shape[0]))
    else:
        _, M = region_matrices(cert["family"], cert["param"])
        k, F, J = M.shape[0], np.kron(M, P), None
    G = epsilon * np.kron(np.eye(k), P)
    return {**cert, "kind": "parameter-dependent", "P": [P.tolist()] * len(loops), "F": F.tolist(),
            "G": G.tolist(), "J": None if J is None else J.tolist()}


def embedded_epsilons(cert: dict[str, Any], loops: list[Loop]) -> list[float]:
    """Candidate ``epsilon`` for :func:`embedded`, relative to ``||A^T P A|| / ||P||`` of the loops."""
    P = np.array(cert["P"][0], dtype=float)
    worst = max(float(np.linalg.norm(A, 2)) for A, *_ in loops)
    base = 1.0 / max(worst, 1e-300)
    return [base * f for f in (1e-1, 1e-3, 1e-5)] if np.all(np.isfinite(P)) else []


def best_parameter_dependent(quadratic: tuple[float, dict[str, Any]] | None,
                             searched: tuple[float, dict[str, Any]] | None, loops: list[Loop],
                             larger_is_better: bool, verify: Verifier
                             ) -> tuple[float, dict[str, Any]] | None:
    """The searched parameter-dependent bound, or the embedded quadratic one when that is better."""
    def better(a: float, b: float) -> bool:
        return a > b if larger_is_better else a < b

    if quadratic is None or (searched is not None and not better(quadratic[0], searched[0])):
        return searched
    for epsilon in embedded_epsilons(quadratic[1], loops):
        cert = embedded(quadratic[1], loops, epsilon)
        if verify(cert):
            return quadratic[0], cert
    return searched


def finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)
