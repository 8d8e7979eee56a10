"""Synthesis with a parameter-dependent Lyapunov function (``"certificate": "parameter-dependent"``).

Equation numbers refer to the paper cited in README.md; the conditions are the dual form of those of
``docs/proofs.md`` ("Parameter-dependent certificates"): (R-PD) and (H-PD) applied to the transposed
closed loop ``A_cl^T = (A_i - B_i K)^T`` with ``P_i = X_i`` (one per vertex) and the structured
multipliers ``F = M (x) W^T``, ``G = epsilon (I (x) W^T)`` (H-infinity: ``F = W^T``,
``G = epsilon W^T``, ``J = 0``), common to all vertices and all LMIs. With ``Z = K W`` every block is
linear in ``(X_i, W, Z, mu)`` for a fixed scalar ``epsilon``:

.. math::

    \\begin{bmatrix} L \\otimes X_i + \\mathrm{He}(M \\otimes Y_i^T) &
    M \\otimes (X_i - W^T) + \\epsilon\\, I \\otimes Y_i \\\\ * &
    -\\epsilon\\, I \\otimes (W + W^T) \\end{bmatrix} < 0, \\qquad Y_i = A_i W - B_i Z,

and for H-infinity ``[[He(Y_i), X_i - W^T + eps Y_i, (C_i W - D_i Z)^T, H_i], [*, -eps He(W),
eps (C_i W - D_i Z)^T, 0], [*, *, -mu I, G_i], [*, *, *, -I]] < 0``. The gain is ``K = Z W^{-1}``, realized
by the same position-only / velocity-only change of variables (Eqs. (31)-(34), Fig. 5). ``epsilon`` is
found by a line search; ``W = X``, ``X_i = X`` with ``epsilon -> 0`` is the common-X design, so the
search starts from the common-X design's scale and keeps it when nothing is better. The gain is then
certified like any other (:mod:`lmifb._pdlf_bounds`, proved by :mod:`proofs_check.pdlf`).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ._pdlf_lmis import region_matrices
from .model import PlantVertex

_EPS = 1e-7
_LINE = (1e-3, 1e-2, 3e-2, 1e-1, 3e-1, 1.0)


def _transform(vertices: tuple[PlantVertex, ...], X: np.ndarray) -> tuple[np.ndarray, list[PlantVertex]]:
    """``T`` with ``X = T T^T`` and the vertices in the coordinates ``x = T x_hat``."""
    w, V = np.linalg.eigh((X + X.T) / 2)
    T = V * np.sqrt(np.clip(w, 1e-300, None))[None, :]
    Ti = np.linalg.inv(T)
    return T, [PlantVertex(A=Ti @ v.A @ T, B=Ti @ v.B, H=Ti @ v.H, C=v.C @ T, D=v.D, G=v.G)
               for v in vertices]


def _region_blocks(cp, v: PlantVertex, Xi, W, Z, family: str, param: float, eps: float):
    L, M = region_matrices(family, param)
    k = L.shape[0]
    Y = v.A @ W - v.B @ Z
    MY = cp.kron(M, Y.T)
    top = cp.kron(L, Xi) + MY + MY.T
    off = cp.kron(M, Xi - W.T) + eps * cp.kron(np.eye(k), Y)
    return cp.bmat([[top, off], [off.T, -eps * cp.kron(np.eye(k), W + W.T)]])


def _hinf_block(cp, v: PlantVertex, Xi, W, Z, mu, eps: float):
    n, p, ny = v.A.shape[0], v.H.shape[1], v.C.shape[0]
    Y, CW = v.A @ W - v.B @ Z, v.C @ W - v.D @ Z
    return cp.bmat([[Y + Y.T, Xi - W.T + eps * Y, CW.T, v.H],
                    [(Xi - W.T + eps * Y).T, -eps * (W + W.T), eps * CW.T, np.zeros((n, p))],
                    [CW, eps * CW, -mu * np.eye(ny), v.G],
                    [v.H.T, np.zeros((p, n)), v.G.T, -np.eye(p)]])


def _solve_line_point(vertices: list[PlantVertex], families: list[tuple[str, float]], eps: float,
                      solver: str) -> tuple[float, np.ndarray] | None:
    """``(mu, K_hat)`` of the LMIs at one ``epsilon`` (scaled coordinates), or None."""
    import cvxpy as cp

    n, m = vertices[0].A.shape[0], vertices[0].B.shape[1]
    W, Z, mu = cp.Variable((n, n)), cp.Variable((m, n)), cp.Variable(nonneg=True)
    Xs = [cp.Variable((n, n), symmetric=True) for _ in vertices]
    cons = [Xi >> _EPS * np.eye(n) for Xi in Xs]
    for v, Xi in zip(vertices, Xs, strict=True):
        for family, param in families:
            E = (_hinf_block(cp, v, Xi, W, Z, mu, eps) if family == "hinf"
                 else _region_blocks(cp, v, Xi, W, Z, family, param, eps))
            cons.append((E + E.T) / 2 << -_EPS * np.eye(E.shape[0]))
    if not any(f == "hinf" for f, _ in families):
        # region only: minimize kappa >= ||Z||; with W + W^T >= 2 I, ||W^-1|| <= 1 so ||K_hat|| <= kappa
        # (the common-X min-gain design, X >= I and ||M|| <= kappa, is W = X, Z = M)
        cons += [W + W.T >> 2 * np.eye(n), cp.bmat([[mu * np.eye(m), Z], [Z.T, mu * np.eye(n)]]) >> 0]
    problem = cp.Problem(cp.Minimize(mu), cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.solve(solver=solver)
    except Exception:  # noqa: BLE001 - a failed line point is skipped, never a crash
        return None
    Wv, Zv = W.value, Z.value
    if problem.status not in ("optimal", "optimal_inaccurate") or Wv is None or Zv is None:
        return None
    K_hat = np.linalg.solve(np.asarray(Wv).T, np.asarray(Zv).T).T     # K = Z W^-1
    return float(mu.value or 0.0), K_hat


def parameter_dependent_gain(vertices: tuple[PlantVertex, ...], families: list[tuple[str, float]],
                             X_common: np.ndarray, K_common: np.ndarray, solver: str = "CLARABEL"
                             ) -> tuple[np.ndarray, dict[str, Any]]:
    """The gain of the line search over ``epsilon`` with the smallest ``mu`` (region-only designs: the
    smallest gain bound ``kappa``), in the original coordinates, and a report of the search."""
    T, scaled = _transform(vertices, X_common)
    K_hat_common = K_common @ T
    rate = max(float(np.linalg.norm(v.A - v.B @ K_hat_common, 2)) for v in scaled)
    best: tuple[float, np.ndarray, float] | None = None
    tried = []
    for f in _LINE:
        eps = f / max(rate, 1e-300)
        found = _solve_line_point(scaled, families, eps, solver)
        tried.append({"epsilon": eps, "mu": None if found is None else found[0]})
        if found is not None and (best is None or found[0] < best[0]):
            best = (found[0], found[1], eps)
    if best is None:
        return K_common, {"line_search": tried, "epsilon": None, "mu": None, "fallback": "common-X gain"}
    K = best[1] @ np.linalg.inv(T)
    return K, {"line_search": tried, "epsilon": best[2], "mu": best[0],
               "gamma": math.sqrt(best[0]) if best[0] else None, "fallback": None}


def _families(spec, base) -> list[tuple[str, float]]:
    params = {"hinf": 0.0, "alpha": spec.region.alpha or 0.0, "radius": spec.region.radius,
              "theta": spec.region.theta_deg}
    names = list(base.families) or ["alpha"]
    if not {"hinf", "alpha", "theta"} & set(names):
        names.append("alpha")                      # stability itself is always certified
    return [(name, float(params[name])) for name in names if params[name] is not None]


def _stored_gamma(level: float) -> tuple[float, float]:
    """``(mu, gamma)`` to store for a proved level: ``gamma^2 >= level`` exactly, ``mu = level``."""
    from fractions import Fraction

    gamma = math.sqrt(level)
    while Fraction(gamma) ** 2 < Fraction(level):
        gamma = math.nextafter(gamma, math.inf)
    return level, gamma


def certify_gain(base, K: np.ndarray, families: list[tuple[str, float]]
                 ) -> tuple[float | None, list[dict[str, Any]]] | None:
    """Parameter-dependent certificates of ``K`` for every family at the design's own levels, proved
    by :mod:`proofs_check.pdlf` (None if one is not); returns the proved mu (hinf) and the entries."""
    from proofs_check.pdlf import verify_certificates

    from ._pdlf_bounds import certify_hinf
    from ._pdlf_lmis import balancing, region_certificate

    doc = base.to_json()
    doc["gain"]["K"] = K.tolist()

    def verify(cert: dict[str, Any]) -> bool:
        return all(c.passed for c in verify_certificates(doc, [cert]))

    loops = [(v.A - v.B @ K, v.H, v.C - v.D @ K, v.G) for v in base.augmented]
    mu, entries = None, []
    for family, param in families:
        if family == "hinf":
            found = certify_hinf(loops, "parameter-dependent", verify)
            if found is None:
                return None
            mu = found[0]
        else:
            result = region_certificate(loops, family, param, "parameter-dependent", "closed-loop",
                                        balancing(loops))
            if result is None or not verify(result[1]):
                return None
            found = (param, result[1])
        entries.append(found[1])
    return mu, entries


def _worse(proved, K, common, K_common) -> bool:
    """Whether the line-search gain is worse: larger proved mu (hinf), else a larger ||K||_2."""
    if proved[0] is not None and common[0] is not None:
        return bool(proved[0] > common[0])
    return bool(np.linalg.norm(K, 2) > np.linalg.norm(K_common, 2))


def synthesize_parameter_dependent(spec, base, solver: str = "CLARABEL"):
    """The ``"certificate": "parameter-dependent"`` design: the line-search gain if it is certified and
    not worse than the common-X gain ``base.K`` (else ``base.K`` with parameter-dependent
    certificates), as a :class:`~lmifb.result.Design` whose ``lmi`` block carries the certificates."""
    from .realization import realize, split_gain
    from .result import Design

    families = _families(spec, base)
    K, report = parameter_dependent_gain(base.augmented, families, base.X, base.K, solver)
    proved, common = certify_gain(base, K, families), certify_gain(base, base.K, families)
    if proved is None or (common is not None and _worse(proved, K, common, base.K)):
        K, proved = base.K, common
        report = {**report, "fallback": "common-X gain with parameter-dependent certificates (the "
                                        "line-search gain was not better or not proved)"}
    if proved is None:
        from .errors import SolverError
        raise SolverError("no parameter-dependent certificate could be proved for the gain "
                          "(proofs_check.pdlf refused every candidate)")
    mu, entries = proved
    mu_gamma = _stored_gamma(mu) if mu is not None else (None, None)
    block = {"certificate": "parameter-dependent", "X": None, "M": None, "mu": mu_gamma[0],
             "gamma": mu_gamma[1], "epsilon": _EPS, "families": [f for f, _ in families],
             "scaling": None, "parameter_dependent": {"entries": entries, "synthesis": report,
                                                      "common_x_gamma": base.gamma}}
    K1, K2, K3 = split_gain(K, spec.feedback, spec.plant.q, spec.plant.m)
    return Design(spec=spec, augmented=base.augmented, K=K, K1=K1, K2=K2, K3=K3, X=None, M=None,
                  mu=mu_gamma[0], epsilon=_EPS, families=base.families,
                  controller=realize(K, spec.plant, spec.feedback), solver=base.solver, scaling=None,
                  certificate=block)
