"""Preconditions of the paper's method, checked before any LMI is solved.

Equation numbers refer to the paper cited in README.md. Controllability is decided with the PBH test
(``sigma_min([A - lambda I, B])`` at every eigenvalue of ``A``, relative to ``||[A B]||``), not with the
rank of the Kalman matrix ``[B AB ... A^{n-1}B]``: for long spring-mass chains the Kalman matrix has
singular values spanning more than 16 decades, so its numerical rank calls a controllable chain
uncontrollable. ``proofs_check`` re-derives the same facts independently.
"""

from __future__ import annotations

import numpy as np

from .errors import AssumptionError
from .model import PolytopicPlant
from .spec import Feedback

PBH_THRESHOLD = 1e-10
DET_THRESHOLD = 1e-12


def balanced_pair(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(D^-1 A D, D^-1 B E)`` with diagonal powers of two ``D`` (states) and ``E`` (inputs) from
    LAPACK's balancing of ``[[A, B], [0, 0]]``: a change of units of the states and of the inputs,
    exact in floating point, which changes neither controllability nor det(A) != 0 but removes the
    units from the margins (a plant in micrometres is as controllable as in metres)."""
    import scipy.linalg

    n, m = B.shape
    M = np.block([[A, B], [np.zeros((m, n)), np.zeros((m, m))]])
    if not np.all(np.isfinite(M)):
        return A, B
    _, (s, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    d, e = s[:n], s[n:]
    return A / d[:, None] * d[None, :], B / d[:, None] * e[None, :]


def pbh_margin(A: np.ndarray, B: np.ndarray) -> float:
    """``min_lambda sigma_min([A - lambda I, B]) / ||[A B]||_2`` over the eigenvalues of ``A``, on the
    power-of-two balanced pair (:func:`balanced_pair`), so the margin does not depend on units."""
    A, B = balanced_pair(A, B)
    n = A.shape[0]
    scale = max(np.linalg.norm(np.hstack([A, B]), 2), np.finfo(float).tiny)
    worst = np.inf
    for lam in np.linalg.eigvals(A):
        pencil = np.hstack([A - lam * np.eye(n), B])
        worst = min(worst, np.linalg.svd(pencil, compute_uv=False)[-1])
    return float(worst / scale)


def check_preconditions(plant: PolytopicPlant, feedback: Feedback) -> dict[str, list[float]]:
    """Raise :class:`AssumptionError` unless every vertex is controllable and, for velocity feedback,
    ``det(A_i) != 0`` (Theorem 4, Remark 3). Returns the margins found."""
    margins: dict[str, list[float]] = {"pbh": [], "det": []}
    for i, v in enumerate(plant.vertices):
        margin = pbh_margin(v.A, v.B)
        margins["pbh"].append(margin)
        if margin <= PBH_THRESHOLD:
            raise AssumptionError(
                f"plant vertex {i + 1} is not controllable: the PBH margin "
                f"sigma_min([A - lambda I, B])/||[A B]|| = {margin:.3g} <= {PBH_THRESHOLD:g}; "
                f"the paper's Theorems 3 and 4 assume (A, B) controllable")
        if feedback is Feedback.VELOCITY:
            s = np.linalg.svd(balanced_pair(v.A, v.B)[0], compute_uv=False)
            rel = float(s[-1] / max(s[0], np.finfo(float).tiny))
            margins["det"].append(rel)
            if rel <= DET_THRESHOLD:
                raise AssumptionError(
                    f"velocity feedback needs det(A) != 0 at every vertex (Theorem 4, Remark 3); "
                    f"vertex {i + 1} has det(A) = 0 (sigma_min(A)/sigma_max(A) = {rel:.3g}): the plant "
                    f"cannot be stabilized when only the velocities are fed back")
    return margins
