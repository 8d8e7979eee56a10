"""Dual (Farkas) certificates of infeasibility of the design LMIs of Theorems 1-2.

Equation numbers refer to the paper in ``../shared/paper/``. The design LMIs are infeasible iff their
homogeneous part is (docs/proofs.md, "Proved infeasibility"): ``X > 0`` and, at every design vertex
``i`` and for every family ``k`` of the region, ``L_{k,i}(X, M) < 0`` (LMIs (14), (15), (16)), plus the
stability block ``He(A_i X - B_i M) < 0`` that LMI (12) contains when the objective is H-inf. By the
theorem of alternatives for strict homogeneous LMIs, that system is infeasible iff there are
``Z_0 >= 0`` and ``Z_{k,i} >= 0``, not all zero, with

.. math::
    -Z_0 + \\sum_{k,i} \\bigl(A_i^T Y_{k,i}^T + Y_{k,i} A_i + P_{k,i}\\bigr) = 0, \\qquad
    \\sum_{k,i} B_i^T Y_{k,i}^T = 0,

the adjoint of ``(X, M) -> (-X, L_{k,i}(X, M))`` applied to the ``Z``'s (every LMI is
``2 tr(Y W) + tr(P X)`` in ``W = A X - B M``):

=========  =============================================  ========================
family     ``Y``                                          ``P``
=========  =============================================  ========================
stability  ``Z``                                          ``0``
alpha      ``Z``                                          ``2 alpha Z``
radius     ``Z_12^T``                                     ``-r (Z_11 + Z_22)``
theta      ``s (Z_11 + Z_22) + c (Z_12^T - Z_12)``         ``0``
=========  =============================================  ========================

(``s = sin theta``, ``c = cos theta``). :func:`find_certificate` solves that SDP (normalised by
``sum tr Z = 1``) in power-of-two balanced coordinates and maps the ``Z``'s back exactly. The result is
plain JSON for ``proofs_check.check_infeasibility``, which proves it in exact arithmetic.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from .model import PlantVertex
from .spec import Region

SCHEMA = "lmifb/infeasibility/v1"


def homogeneous_families(families: list[str] | tuple[str, ...]) -> list[str]:
    """The families of the homogeneous part: the region's, and ``stability`` for LMI (12)."""
    out = [f for f in ("alpha", "radius", "theta") if f in families]
    return (["stability"] if "hinf" in families else []) + out


def _block_size(family: str, n: int) -> int:
    return 2 * n if family in ("radius", "theta") else n


def adjoint_terms(family: str, Z: Any, n: int, region: Region) -> tuple[Any, Any]:
    """``(Y, P)`` of one block (numpy or cvxpy ``Z``); see the module table."""
    if family in ("stability", "alpha"):
        return Z, (2.0 * float(region.alpha or 0.0)) * Z if family == "alpha" else 0 * Z
    Z11, Z12, Z22 = Z[:n, :n], Z[:n, n:], Z[n:, n:]
    if family == "radius":
        assert region.radius is not None          # the family is only listed when the region has it
        return Z12.T, -float(region.radius) * (Z11 + Z22)
    assert region.theta_deg is not None
    theta = np.deg2rad(float(region.theta_deg))
    return np.sin(theta) * (Z11 + Z22) + np.cos(theta) * (Z12.T - Z12), 0 * Z11


def adjoint(vertices: tuple[PlantVertex, ...], blocks: list[tuple[str, int, Any]], Z0: Any,
            region: Region) -> tuple[Any, Any]:
    """``(G_X, G_M)``: the coefficients of ``X`` and ``M`` in ``sum <Z, L(X, M)>``."""
    n = vertices[0].A.shape[0]
    GX, GM = -Z0, 0
    for family, i, Z in blocks:
        A, B = vertices[i].A, vertices[i].B
        Y, P = adjoint_terms(family, Z, n, region)
        GX = GX + A.T @ Y.T + Y @ A + P
        GM = GM - 2 * B.T @ Y.T
    return GX, GM


def _powers_of_two(t: np.ndarray) -> np.ndarray:
    return np.exp2(np.round(np.log2(np.clip(np.asarray(t, dtype=float), 1e-300, None))))


def find_certificate(vertices: tuple[PlantVertex, ...], families: list[str] | tuple[str, ...],
                     region: Region, scaling: np.ndarray | None = None,
                     solver: str = "CLARABEL") -> dict[str, Any] | None:
    """A Farkas certificate of the homogeneous system at the design ``vertices``, or ``None``.

    Solved in the coordinates ``x = D x_hat`` (``D`` = ``scaling`` rounded to powers of two):
    ``A_hat = D^-1 A D``, ``B_hat = D^-1 B``; a certificate ``Z_hat`` there is mapped back exactly
    (powers of two) by ``Z = D^-1 Z_hat D^-1`` (``blkdiag(D^-1, D^-1)`` for the 2n-blocks), since
    ``L(X, M) = D L_hat(X_hat, M_hat) D`` with ``X = D X_hat D``, ``M = M_hat D``."""
    import cvxpy as cp

    fams = homogeneous_families(families)
    if not fams:
        return None
    n = vertices[0].A.shape[0]
    d = _powers_of_two(scaling) if scaling is not None else np.ones(n)
    hat = tuple(PlantVertex(A=v.A * d[None, :] / d[:, None], B=v.B / d[:, None], H=v.H, C=v.C, D=v.D,
                            G=v.G) for v in vertices)
    Z0 = cp.Variable((n, n), PSD=True)
    blocks = [(f, i, cp.Variable((_block_size(f, n),) * 2, PSD=True))
              for i in range(len(hat)) for f in fams]
    GX, GM = adjoint(hat, blocks, Z0, region)
    total = cp.trace(Z0) + sum(cp.trace(Z) for _, _, Z in blocks)
    problem = cp.Problem(cp.Minimize(0), [GX == 0, GM == 0, total == 1])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=solver)
    except cp.error.SolverError:
        return None
    if problem.status != "optimal" or Z0.value is None or not _accurate(hat, blocks, Z0, region):
        return None
    inv = 1.0 / d
    out_blocks = []
    for f, i, Z in blocks:
        w = np.tile(inv, _block_size(f, n) // n)
        Zv = Z.value
        assert Zv is not None                     # an optimal solve sets every variable
        out_blocks.append({"family": f, "vertex": i + 1, "Z": _sym(Zv * np.outer(w, w)).tolist()})
    return {"schema": SCHEMA, "families": fams, "vertices": list(range(1, len(vertices) + 1)),
            "Z0": _sym(Z0.value * np.outer(inv, inv)).tolist(), "blocks": out_blocks,
            "solver": solver, "coordinates": "original (mapped back from power-of-two balanced)"}


#: Largest relative residual ``||(G_X, G_M)|| / sum ||Z||`` of an accepted certificate. A genuine
#: certificate (the alternative system is feasible) is solved to about 1e-15; the "optimal" answer
#: to an alternative that is only nearly feasible -- a feasible but ill-conditioned design problem --
#: stops at the solver tolerance (1e-9). This is a plausibility filter; the proof is the exact check of
#: ``proofs_check.check_infeasibility``, which the CLI requires before it reports "infeasible".
MAX_RESIDUAL = 1e-11


def _accurate(vertices: tuple[PlantVertex, ...], blocks: list[tuple[str, int, Any]], Z0: Any,
              region: Region) -> bool:
    values = [(f, i, _sym(np.asarray(Z.value))) for f, i, Z in blocks]
    GX, GM = adjoint(vertices, values, _sym(np.asarray(Z0.value)), region)
    size = np.linalg.norm(Z0.value) + sum(np.linalg.norm(Z) for _, _, Z in values)
    residual = float(np.linalg.norm(GX) + np.linalg.norm(GM)) / max(float(size), 1e-300)
    return bool(np.isfinite(residual) and residual <= MAX_RESIDUAL)


def _sym(Z: np.ndarray) -> np.ndarray:
    return 0.5 * (Z + Z.T)


def certificate_document(certificate: dict[str, Any], plant_vertices: tuple[PlantVertex, ...],
                         feedback: str, objective: str, region: Region) -> dict[str, Any]:
    """The plain JSON ``proofs_check.check_infeasibility`` reads: the PLANT vertices (the checker
    augments them itself), the feedback kind, the objective, the region and the certificate."""
    return {"schema": SCHEMA, "feedback": feedback, "objective": objective, "region": region.to_json(),
            "plant": {"vertices": [{"A": v.A.tolist(), "B": v.B.tolist()} for v in plant_vertices]},
            "certificate": certificate}
