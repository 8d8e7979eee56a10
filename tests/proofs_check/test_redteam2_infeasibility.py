"""Red team, second pass: the infeasibility certificate (proofs_check/infeasibility.py).

Which Farkas certificate is accepted for a region that is in fact feasible? The region parameters are
decimal text (alpha = 0.1); the checker proves the certificate at the binary64 alpha, which is above
0.1. A plant whose slowest uncontrollable mode decays at a rate c with 0.1 < c < float(0.1) is
infeasible at float(0.1) and feasible at alpha = 0.1. The feasibility at 0.1 is shown here with an
explicit (X, M) in exact rational arithmetic (Sylvester's criterion), independent of the checker.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from proofs_check import Status, check_infeasibility
from proofs_check.infeasibility import SCHEMA

F = 0.1                      # the binary64 number nearest to 0.1; Fraction(F) > 1/10
E = 2.0 ** -60               # c = F - E lies strictly between 1/10 and F


def _plant() -> tuple[list[list[float]], list[list[float]]]:
    """State 1 actuated (A11 = 0, B = 1); states 2-3 uncoupled, eigenvalues -F + E and -F - E."""
    A = [[0.0, 0.0, 0.0], [0.0, -F, E], [0.0, E, -F]]
    B = [[1.0], [0.0], [0.0]]
    return A, B


def _leading_minors_negative_definite(L: list[list[Fraction]]) -> bool:
    n = len(L)
    for k in range(1, n + 1):
        M = [row[:k] for row in L[:k]]
        det = _det(M)
        if not ((det < 0) if k % 2 else (det > 0)):
            return False
    return True


def _det(M: list[list[Fraction]]) -> Fraction:
    M = [row[:] for row in M]
    n, det = len(M), Fraction(1)
    for i in range(n):
        piv = next((r for r in range(i, n) if M[r][i] != 0), None)
        if piv is None:
            return Fraction(0)
        if piv != i:
            M[i], M[piv], det = M[piv], M[i], -det
        det *= M[i][i]
        for r in range(i + 1, n):
            f = M[r][i] / M[i][i]
            M[r] = [a - f * b for a, b in zip(M[r], M[i], strict=True)]
    return det


def test_problem_is_feasible_at_the_decimal_alpha() -> None:
    """Independent: X = I, M = [1 0 0] satisfy He(A X - B M) + 2 alpha X < 0 at alpha = 1/10 exactly,
    and the mode -F + E is too slow for alpha = float(0.1) (so the binary64 problem is infeasible)."""
    A, B = _plant()
    Aq = [[Fraction(x) for x in row] for row in A]
    Mq = [Fraction(1), Fraction(0), Fraction(0)]
    W = [[Aq[i][j] - Fraction(B[i][0]) * Mq[j] for j in range(3)] for i in range(3)]
    alpha = Fraction(1, 10)
    L = [[W[i][j] + W[j][i] + (2 * alpha if i == j else 0) for j in range(3)] for i in range(3)]
    assert _leading_minors_negative_definite(L)
    slowest = -Fraction(F) + Fraction(E)
    assert -Fraction(F) < slowest < -alpha          # decays faster than 1/10, slower than float(0.1)


def _certificate() -> dict:
    w = np.array([0.0, 1.0, 1.0])                    # left eigenvector of the mode -F + E
    return {"families": ["alpha"], "vertices": [1], "Z0": np.zeros((3, 3)).tolist(),
            "blocks": [{"family": "alpha", "vertex": 1, "Z": np.outer(w, w).tolist()}]}


def _doc(alpha: float) -> dict:
    A, B = _plant()
    return {"schema": SCHEMA, "feedback": "state", "objective": "feasible",
            "region": {"alpha": alpha, "radius": None, "theta_deg": None},
            "plant": {"vertices": [{"A": A, "B": B}]}, "certificate": _certificate()}


def test_certificate_is_genuine_at_a_larger_alpha() -> None:
    """Control: at alpha = 0.2 (infeasible in exact arithmetic too) the certificate is proved."""
    checks = {c.id: c for c in check_infeasibility(_doc(0.2))}
    assert checks["infeasibility.certificate"].status is Status.PASS


@pytest.mark.xfail(strict=True, reason="soundness hole: infeasibility._parameters reads alpha as "
                   "Fraction(float(alpha)); the decimal 0.1 rounds UP, so a certificate of the harder "
                   "problem alpha = float(0.1) is accepted for alpha = 0.1, which is feasible")
def test_certificate_for_decimal_alpha_rounding_up_is_refused() -> None:
    checks = {c.id: c for c in check_infeasibility(_doc(0.1))}
    assert checks["infeasibility.certificate"].status is not Status.PASS
