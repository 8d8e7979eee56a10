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


def test_certificate_for_decimal_alpha_rounding_up_is_refused() -> None:
    checks = {c.id: c for c in check_infeasibility(_doc(0.1))}
    assert checks["infeasibility.certificate"].status is not Status.PASS


# The same rounding with an integer (exact binary64) plant: the radius 9007199254740990.4 rounds DOWN to
# the integer k = 9007199254740990, the modulus of the uncontrollable mode -k; the disk LMI (15) is
# infeasible at float(r) = k (boundary) and feasible at the decimal r > k.
KBIG = 9007199254740990
R_TEXT = "9007199254740990.4"


def _disk_plant() -> tuple[list[list[int]], list[list[int]]]:
    """Mass 1 actuated (double integrator); mass 2 unactuated, s^2 + (k+1) s + k: modes -1, -k."""
    A = [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [0, -KBIG, 0, -(KBIG + 1)]]
    B = [[0], [0], [1], [0]]
    return A, B


def _matmul(P, Q):
    return [[sum((P[i][t] * Q[t][j] for t in range(len(Q))), Fraction(0)) for j in range(len(Q[0]))]
            for i in range(len(P))]


def _transpose(P):
    return [list(r) for r in zip(*P, strict=True)]


def test_disk_problem_is_feasible_at_the_decimal_radius() -> None:
    """Independent: K = [2 0 3 0] puts mass 1 at -1, -2; with X = T T^T (T the rational eigenvectors of
    A - B K) the disk LMI (15) at r = 9007199254740990.4 is r^2 X - A_cl X A_cl^T > 0 (Schur), true."""
    A, B = _disk_plant()
    K = [2, 0, 3, 0]
    Acl = [[Fraction(A[i][j] - B[i][0] * K[j]) for j in range(4)] for i in range(4)]
    # eigenvectors (columns): mass 1 modes -1, -2 on (d1, v1); mass 2 modes -1, -k on (d2, v2)
    T = [[1, 1, 0, 0], [0, 0, 1, 1], [-1, -2, 0, 0], [0, 0, -1, -KBIG]]
    T = [[Fraction(x) for x in row] for row in T]
    X = _matmul(T, _transpose(T))
    r = Fraction(R_TEXT)
    lhs = [[r * r * X[i][j] - v for j, v in enumerate(row)] for i, row in enumerate(_matmul(_matmul(Acl, X),
                                                                                        _transpose(Acl)))]
    assert _leading_minors_negative_definite([[-x for x in row] for row in lhs])     # r^2 X - A X A^T > 0
    assert _leading_minors_negative_definite([[-x for x in row] for row in X])       # X > 0
    assert Fraction(float(R_TEXT)) == KBIG < r                                        # rounds down to k


def _disk_doc(radius: float) -> dict:
    A, B = _disk_plant()
    w = np.array([0.0, 1.0, 0.0, 1.0])        # left eigenvector of -k: w^T A = -k w^T
    W = np.outer(w, w)
    Z = np.block([[W, -W], [-W, W]])           # Y = Z12^T = -W: G_X = 2(k - r) W = 0 at r = k
    cert = {"families": ["radius"], "vertices": [1], "Z0": np.zeros((4, 4)).tolist(),
            "blocks": [{"family": "radius", "vertex": 1, "Z": Z.tolist()}]}
    return {"schema": SCHEMA, "feedback": "state", "objective": "feasible",
            "region": {"alpha": None, "radius": radius, "theta_deg": None},
            "plant": {"vertices": [{"A": A, "B": B}]}, "certificate": cert}


def test_disk_certificate_is_genuine_at_a_smaller_radius() -> None:
    """Control: at r = k / 2 (infeasible in exact arithmetic too) the certificate is proved."""
    checks = {c.id: c for c in check_infeasibility(_disk_doc(KBIG / 2))}
    assert checks["infeasibility.certificate"].status is Status.PASS


def test_disk_certificate_for_decimal_radius_rounding_down_is_refused() -> None:
    import json
    doc = json.loads(json.dumps(_disk_doc(0.0)).replace('"radius": 0.0', '"radius": ' + R_TEXT))
    checks = {c.id: c for c in check_infeasibility(doc)}
    assert checks["infeasibility.certificate"].status is not Status.PASS
