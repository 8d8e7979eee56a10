"""Controllability of the plant and of the augmented design systems (Theorems 3 and 4, Remark 3).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

Controllability is decided with the Popov--Belevitch--Hautus (PBH) test evaluated at the eigenvalues
of ``A`` (:func:`pbh_margin`), with a stated floating-point tolerance (:func:`pbh_tolerance`).
:func:`check_controllability` turns it into checks of the families ``controllability`` and
``theorems`` for every plant vertex of a :class:`~proofs_check._data.ResultData`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._check import Check
from ._data import ResultData
from .augment import augment

EPS = float(np.finfo(float).eps)

#: A pair (or matrix) whose relative margin is within ``REQUIRED_FACTOR`` rounding-error bounds of
#: zero is indistinguishable, at working precision, from an uncontrollable pair (a singular
#: matrix). The checks therefore claim ``margin > REQUIRED_FACTOR * tol`` and are classified with
#: tolerance ``tol``: pass if ``margin > 3 tol``, fail if ``margin < tol``, inconclusive between.
#: Without this shift a non-negative margin could never fail.
REQUIRED_FACTOR = 2.0


def pbh_margin(A, B) -> tuple[float, complex]:
    """Relative PBH margin of the pair ``(A, B)``.

    .. math::
        m(A, B) = \\min_{\\lambda \\in \\Lambda(A)}
        \\frac{\\sigma_{\\min}([A - \\lambda I,\\; B])}{\\|[A\\; B]\\|_2}

    ``(A, B)`` is controllable iff :math:`m > 0` (PBH). The Kalman rank of
    :math:`[B, AB, \\dots, A^{n-1}B]` is not used: its columns grow like
    :math:`\\|A\\|^{k}` and for a spring--mass chain actuated at one end its singular values decay
    geometrically, so with 20 states ``numpy.linalg.matrix_rank`` reports rank deficiency for a
    perfectly controllable chain. The PBH matrices have entries of the size of ``A`` and ``B``
    only, so their smallest singular value is computed to absolute accuracy
    :math:`O(\\epsilon \\|[A\\; B]\\|)`.

    Returns
    -------
    tuple
        ``(margin, worst_eigenvalue)``; ``(0.0, lambda)`` if ``B`` has no columns.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    scale = np.linalg.norm(np.hstack([A, B]), 2)
    if B.shape[1] == 0 or scale == 0.0:
        return 0.0, complex(lam[0]) if n else 0j
    pencils = np.concatenate([A[None] - lam[:, None, None] * np.eye(n)[None],
                              np.broadcast_to(B.astype(complex), (n,) + B.shape)], axis=2)
    smin = np.linalg.svd(pencils, compute_uv=False)[:, -1]
    j = int(np.argmin(smin))
    return float(smin[j] / scale), complex(lam[j])


def eigenvalue_error_bound(A) -> float:
    """Stated bound of the distance from each true eigenvalue of ``A`` to a computed one.

    The computed eigenvalues are exact for :math:`A + E`, :math:`\\|E\\| \\le c\\,n\\,\\epsilon
    \\|A\\|` (``c = 10``). We take the smaller of the first-order bound
    :math:`\\kappa_{\\max}\\|E\\|` (eigenvalue condition numbers
    :math:`\\kappa_i = \\|x_i\\|\\|y_i\\| / |y_i^H x_i|`, first order only) and Elsner's
    rigorous bound :math:`(\\|A\\| + \\|A + E\\|)^{1 - 1/n}\\|E\\|^{1/n}`, which also covers
    Jordan blocks (rigid-body modes) where :math:`\\kappa` is infinite.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    norm_a = np.linalg.norm(A, 2)
    if n == 0 or norm_a == 0.0:
        return 0.0
    e = 10 * n * EPS * norm_a
    _, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    inner = np.abs(np.sum(vl.conj() * vr, axis=0))
    with np.errstate(divide="ignore"):
        kappa = np.where(inner > 0, np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / inner,
                         np.inf)
    first_order = float(np.max(kappa)) * e
    elsner = (2 * norm_a + e) ** (1 - 1 / n) * e ** (1 / n)
    return float(min(first_order, elsner))


def pbh_tolerance(A, B) -> float:
    """Stated bound of the floating-point error of :func:`pbh_margin`.

    :math:`\\sigma_{\\min}([A - zI, B])` is 1-Lipschitz in :math:`z`, so evaluating it at a computed
    eigenvalue :math:`\\hat\\lambda` instead of the true :math:`\\lambda` changes it by at most
    :math:`|\\hat\\lambda - \\lambda| \\le \\delta` (:func:`eigenvalue_error_bound`); the SVD adds
    :math:`10\\,(n+m)\\,\\epsilon\\,(\\|[A\\;B]\\| + |\\lambda|)`. The tolerance is the sum divided by
    :math:`\\|[A\\;B]\\|_2`, capped at 1.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    scale = np.linalg.norm(np.hstack([A, B]), 2)
    if scale == 0.0:
        return 1.0
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    svd_err = 10 * (A.shape[0] + B.shape[1]) * EPS * (scale + rho)
    return float(min((eigenvalue_error_bound(A) + svd_err) / scale, 1.0))


def det_margin(A) -> float:
    """:math:`\\sigma_{\\min}(A) / \\|A\\|_2`: relative distance of ``A`` to the singular matrices."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    s = np.linalg.svd(A, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def det_tolerance(A) -> float:
    """SVD is backward stable: :math:`\\sigma_{\\min}` has absolute error :math:`\\le 10 n \\epsilon \\|A\\|`."""
    return 10 * np.atleast_2d(A).shape[0] * EPS


def _pbh_check(id_, title, A, B):
    """Claim: PBH margin exceeds ``REQUIRED_FACTOR * tol`` (see :data:`REQUIRED_FACTOR`)."""
    margin, lam = pbh_margin(A, B)
    tol = pbh_tolerance(A, B)
    evidence = {"pbh_margin": margin, "worst_eigenvalue": lam, "required": REQUIRED_FACTOR * tol}
    return Check.from_margin(id_, "controllability", title, margin - REQUIRED_FACTOR * tol, tol,
                             evidence)


def _implication(id_, title, hypotheses, conclusion):
    """``P1 and ... => Q`` as ``(not P1) or ... or Q``.

    The margins live in different units, so the disjunction takes the term with the largest
    margin-to-tolerance ratio (``-margin`` for a hypothesis) and reports its margin and
    tolerance: it passes if a hypothesis fails or the conclusion passes, fails if every
    hypothesis passes and the conclusion fails, and is inconclusive otherwise.
    """
    terms = [(-c.margin, c.tolerance, c.id) for c in hypotheses]
    terms.append((conclusion.margin, conclusion.tolerance, conclusion.id))
    margin, tol, decided_by = max(terms, key=lambda t: t[0] / t[1])
    evidence = {"hypotheses": {c.id: c.margin for c in hypotheses},
                "conclusion": {conclusion.id: conclusion.margin}, "decided_by": decided_by}
    return Check.from_margin(id_, "theorems", title, margin, tol, evidence)


def _vertex_checks(data: ResultData, i: int) -> list[Check]:
    v = data.vertices[i - 1]
    plant = _pbh_check(f"ctrb.plant.v{i}", f"vertex {i}: plant (A, B) controllable (PBH)",
                       v.A, v.B)
    checks = [plant]
    if data.feedback == "state":
        return checks
    aug = augment(data.feedback, v)
    name = "tp" if data.feedback == "position" else "tv"
    augmented = _pbh_check(f"ctrb.{data.feedback}.v{i}",
                           f"vertex {i}: augmented (A_{name}, B_{name}) controllable (PBH)",
                           aug.A, aug.B)
    checks.append(augmented)
    if data.feedback == "position":
        checks.append(_implication(
            f"theorem3.v{i}", f"vertex {i}: Theorem 3, (A, B) controllable => (A_tp, B_tp) "
            "controllable", [plant], augmented))
        return checks
    dm, dt = det_margin(v.A), det_tolerance(v.A)
    det = Check.from_margin(
        f"det.v{i}", "controllability", f"vertex {i}: velocity feedback needs det(A) != 0 "
        "(Theorem 4, Remark 3)", dm - REQUIRED_FACTOR * dt, dt,
        {"sigma_min_over_norm": dm, "det": float(np.linalg.det(v.A)),
         "required": REQUIRED_FACTOR * dt})
    checks.append(det)
    checks.append(_implication(
        f"theorem4.v{i}", f"vertex {i}: Theorem 4, (A, B) controllable and det(A) != 0 => "
        "(A_tv, B_tv) controllable", [plant, det], augmented))
    return checks


def check_controllability(data: ResultData) -> list[Check]:
    """Controllability checks at every plant vertex.

    Per vertex ``i`` (1-based): ``ctrb.plant.v{i}``; for position/velocity feedback the augmented
    system of Eqs. (19)-(20) / (37)-(38) (``ctrb.position.v{i}`` / ``ctrb.velocity.v{i}``); for
    velocity feedback ``det.v{i}`` (Theorem 4, Remark 3); and a ``theorems`` check
    (``theorem3.v{i}`` / ``theorem4.v{i}``) that the paper's implication holds on this vertex.
    """
    checks: list[Check] = []
    for i in range(1, len(data.vertices) + 1):
        checks.extend(_vertex_checks(data, i))
    return checks


__all__ = ["REQUIRED_FACTOR", "check_controllability", "det_margin", "det_tolerance", "eigenvalue_error_bound",
           "pbh_margin", "pbh_tolerance"]
