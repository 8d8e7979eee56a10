"""Controllability of the plant and of the augmented design systems (Theorems 3 and 4, Remark 3).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

Controllability is decided with the Popov--Belevitch--Hautus (PBH) test evaluated at the eigenvalues
of ``A`` (:func:`pbh_margin`), with a stated floating-point tolerance (:func:`pbh_tolerance`).
:func:`check_controllability` turns it into checks of the families ``controllability`` and
``theorems`` for every plant vertex of a :class:`~proofs_check._data.ResultData`.

Units. A change of units of the states and inputs is a similarity ``A -> T^-1 A T``,
``B -> T^-1 B U`` with diagonal ``T``, ``U``: it does not change controllability, but it changes the
relative PBH margin arbitrarily (positions in micrometres make it 1e-12). The margin is therefore
computed on *balanced* matrices (:func:`balanced_pair`): ``T``, ``U`` are powers of two chosen by
LAPACK balancing of a matrix that transforms covariantly under such changes of units, so the balanced
matrices are exactly similar to the stored ones (no rounding) and nearly independent of the units.

Verdicts. A floating-point margin above its tolerance proves controllability (``det(A) != 0``). A
margin inside the tolerance decides nothing: the check is then settled in exact rational arithmetic
on the stored numbers (:func:`~proofs_check._rational.kalman_rank_exact`, exact determinant) when the
size allows (``n <= EXACT_MAX_STATES``), and is *inconclusive* otherwise. A check fails only when the
exact computation proves the pair uncontrollable (``det(A) = 0``).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._check import Check, Status
from ._data import ResultData
from ._rational import det_is_zero_exact, kalman_rank_exact
from .augment import augment

EPS = float(np.finfo(float).eps)

#: Largest state dimension for which an undecided floating-point margin is settled exactly. Measured
#: (the exact Kalman rank, fraction-free, on COMPleib's augmented pairs): n = 22 (CSE1) 0.04 s,
#: n = 42 (DLR2) 5.4 s, n = 49 (LAH) 15 s, n = 62 (CSE2) 35 s per vertex.
EXACT_MAX_STATES = 32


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


def _log_scaling(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integer ``log2`` scalings ``(tau, upsilon)`` fitting every off-diagonal nonzero of the scaled
    ``A`` and every nonzero of the scaled ``B`` to one common magnitude ``2^a`` (least squares).

    The equations ``log2|A_ij| + tau_j - tau_i = a`` and ``log2|B_ij| + upsilon_j - tau_i = a`` are
    translated exactly by a change of units, so their (minimum-norm) solution is covariant; it couples
    states that only meet through ``B`` (the force state of ``A_tp``), which balancing cannot see."""
    n, m = B.shape
    rows, rhs = [], []
    for (i, j), val in np.ndenumerate(A):
        if i != j and val != 0.0:
            r = np.zeros(n + m + 1)
            r[j] += 1.0
            r[i] -= 1.0
            r[-1] = -1.0
            rows.append(r)
            rhs.append(-np.log2(abs(val)))
    for (i, j), val in np.ndenumerate(B):
        if val != 0.0:
            r = np.zeros(n + m + 1)
            r[n + j] += 1.0
            r[i] -= 1.0
            r[-1] = -1.0
            rows.append(r)
            rhs.append(-np.log2(abs(val)))
    if not rows:
        return np.zeros(n), np.zeros(m)
    sol = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    sol = np.round(sol[:-1] - np.mean(sol[:n]))
    return np.clip(sol[:n], -900, 900), np.clip(sol[n:], -900, 900)


def balanced_pair(A, B) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Power-of-two balanced ``(T^-1 A T, T^-1 B U, t, u)`` with ``T = diag(t)``, ``U = diag(u)``.

    First :func:`_log_scaling` (covariant under changes of units, sees the coupling through ``B``),
    then LAPACK balancing (``permute=False``, powers of two) of

    .. math::
        Z = \\begin{bmatrix} |A| & |B| \\\\ R & 0 \\end{bmatrix}, \\qquad
        R_{ji} = c^2 / |B_{ij}| \\ (B_{ij} \\ne 0),

    with ``c`` the norm of the balanced ``|A|``. Under ``A -> T^-1 A T``, ``B -> T^-1 B U`` the
    matrix ``Z`` becomes ``P^-1 Z P``, ``P = diag(T, U)``, so the balanced pair does not depend on the
    units (up to the rounding of the scalings to powers of two); the 2-cycles ``B_ij R_ji = c^2`` keep
    the balanced ``B`` of the size of ``A``. All scalings are powers of two: the balanced matrices are
    exactly similar to the stored ones, no rounding is introduced.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    if n == 0 or not np.all(np.isfinite(A)) or not np.all(np.isfinite(B)):
        return A, B, np.ones(n), np.ones(m)
    tau, ups = _log_scaling(A, B)
    t0, u0 = np.exp2(tau), np.exp2(ups)
    A0, B0 = A * t0[None, :] / t0[:, None], B * u0[None, :] / t0[:, None]
    abs_a, abs_b = np.abs(A0), np.abs(B0)
    c = float(np.linalg.norm(scipy.linalg.matrix_balance(abs_a, permute=False)[0], 2))
    c = c if c > 0.0 else 1.0
    with np.errstate(divide="ignore", over="ignore"):
        R = np.where(abs_b > 0, c * c / np.where(abs_b > 0, abs_b, 1.0), 0.0).T
    if not np.all(np.isfinite(R)):
        return A0, B0, t0, u0
    Z = np.block([[abs_a, abs_b], [R, np.zeros((m, m))]])
    _, (scale, _) = scipy.linalg.matrix_balance(Z, permute=False, separate=True)
    t = t0 * np.exp2(np.round(np.log2(scale[:n])))
    u = u0 * np.exp2(np.round(np.log2(scale[n:])))
    return A * t[None, :] / t[:, None], B * u[None, :] / t[:, None], t, u


def det_margin(A) -> float:
    """:math:`\\sigma_{\\min}(A) / \\|A\\|_2`: relative distance of ``A`` to the singular matrices."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    s = np.linalg.svd(A, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


def det_tolerance(A) -> float:
    """SVD is backward stable: :math:`\\sigma_{\\min}` has absolute error :math:`\\le 10 n \\epsilon \\|A\\|`."""
    return 10 * np.atleast_2d(A).shape[0] * EPS


def _settled(id_: str, title: str, margin: float, tol: float, evidence: dict,
             exact_holds) -> Check:
    """A float margin above ``tol`` passes; otherwise the exact test decides (``exact_holds()``:
    True, False, or None when too large), and without it the check is inconclusive."""
    check = Check.from_margin(id_, "controllability", title, margin, tol, evidence)
    if check.status is Status.PASS:
        return check
    verdict = exact_holds()
    if verdict is None:
        return check
    evidence = {**evidence, "decided_by": "exact rational arithmetic on the stored numbers"}
    status = Status.PASS if verdict else Status.FAIL
    exact_margin = max(margin, math.ulp(0.0)) if verdict else -math.inf
    return Check(id=id_, family="controllability", title=title, status=status, margin=exact_margin,
                 tolerance=0.0, evidence=evidence)


def _pbh_check(id_, title, A, B):
    """Claim: ``(A, B)`` controllable; PBH on the balanced pair, exact Kalman rank when undecided."""
    Ab, Bb, t, u = balanced_pair(A, B)
    margin, lam = pbh_margin(Ab, Bb)
    tol = pbh_tolerance(Ab, Bb)
    evidence = {"pbh_margin": margin, "worst_eigenvalue": lam, "balanced": True,
                "state_scaling_log2": np.log2(t), "input_scaling_log2": np.log2(u)}
    n = Ab.shape[0]

    def exact():
        return None if n > EXACT_MAX_STATES else kalman_rank_exact(A, B) == n
    return _settled(id_, title, margin, tol, evidence, exact)


def _det_check(i: int, A) -> Check:
    """Claim: ``det(A) != 0``; relative smallest singular value of the balanced ``A``."""
    Ab = balanced_pair(A, np.zeros((A.shape[0], 0)))[0]
    dm, dt = det_margin(Ab), det_tolerance(Ab)
    evidence = {"sigma_min_over_norm": dm, "det": float(np.linalg.det(A)), "balanced": True}
    n = Ab.shape[0]

    def exact():
        return None if n > EXACT_MAX_STATES else not det_is_zero_exact(A)
    return _settled(f"det.v{i}", f"vertex {i}: velocity feedback needs det(A) != 0 (Theorem 4, "
                    "Remark 3)", dm, dt, evidence, exact)


def _implication(id_, title, hypotheses, conclusion):
    """``P1 and ... => Q`` as ``(not P1) or ... or Q``, decided on the statuses.

    It passes if a hypothesis fails or the conclusion passes, fails if every hypothesis passes and
    the conclusion fails, and is inconclusive otherwise. The margin and tolerance reported are those
    of the deciding term (``-margin`` for a hypothesis).
    """
    if conclusion.status is Status.PASS:
        status, decided = Status.PASS, conclusion
    elif any(c.status is Status.FAIL for c in hypotheses):
        status, decided = Status.PASS, next(c for c in hypotheses if c.status is Status.FAIL)
    elif conclusion.status is Status.FAIL and all(c.status is Status.PASS for c in hypotheses):
        status, decided = Status.FAIL, conclusion
    else:
        status, decided = Status.INCONCLUSIVE, conclusion
    sign = 1.0 if decided is conclusion else -1.0
    evidence = {"hypotheses": {c.id: c.status.value for c in hypotheses},
                "conclusion": {conclusion.id: conclusion.status.value}, "decided_by": decided.id}
    return Check(id=id_, family="theorems", title=title, status=status,
                 margin=sign * decided.margin, tolerance=decided.tolerance, evidence=evidence)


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
    det = _det_check(i, v.A)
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


__all__ = ["EXACT_MAX_STATES", "balanced_pair", "check_controllability", "det_margin", "det_tolerance",
           "eigenvalue_error_bound", "pbh_margin", "pbh_tolerance"]
