"""Exact rational linear algebra on stored floats: rank, determinant, PSD test, consistent solves.

Equation numbers in this package refer to the paper in ``../shared/paper/``. Every float is a dyadic
rational and is converted exactly (``fractions.Fraction(x)``); nothing here rounds. Integer matrices are
eliminated fraction-free (Bareiss), so the only growth is that of the true minors.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def integer_matrix(a) -> list[list[int]]:
    """``a * 2^k`` as Python ints, for the smallest ``k`` making every entry an integer (rank,
    null space and the sign of minors are those of ``a``)."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    ratios = [[float(x).as_integer_ratio() for x in row] for row in a]
    shift = max((d.bit_length() - 1 for row in ratios for _, d in row), default=0)
    return [[num << (shift - (den.bit_length() - 1)) for num, den in row] for row in ratios]


def _matmul(X: list[list[int]], Y: list[list[int]]) -> list[list[int]]:
    cols = list(zip(*Y, strict=True)) if Y else []
    return [[sum(x * y for x, y in zip(row, col, strict=True)) for col in cols] for row in X]


def rank_exact(rows: list[list[int]]) -> int:
    """Exact rank of an integer matrix (fraction-free elimination with row pivoting)."""
    M = [list(r) for r in rows]
    if not M or not M[0]:
        return 0
    nrows, ncols = len(M), len(M[0])
    rank, prev = 0, 1
    for col in range(ncols):
        pivot = next((r for r in range(rank, nrows) if M[r][col] != 0), None)
        if pivot is None:
            continue
        M[rank], M[pivot] = M[pivot], M[rank]
        p = M[rank][col]
        for r in range(rank + 1, nrows):
            f = M[r][col]
            M[r] = [(p * M[r][c] - f * M[rank][c]) // prev for c in range(ncols)]
        prev = p
        rank += 1
        if rank == nrows:
            break
    return rank


def kalman_rank_exact(A, B) -> int:
    """Exact rank of :math:`[B, AB, \\dots, A^{n-1}B]` for the stored (dyadic) ``A``, ``B``.

    Block ``k`` is :math:`N_A^k N_B / 2^{k s_A + s_B}`; column scalings by powers of two do not change
    the rank, so the integer blocks :math:`N_A^k N_B` are used directly."""
    NA, NB = integer_matrix(A), integer_matrix(B)
    n = len(NA)
    blocks, P = [], NB
    for _ in range(n):
        blocks.append(P)
        P = _matmul(NA, P)
    rows = [sum((blk[i] for blk in blocks), []) for i in range(n)]
    return rank_exact(rows)


def det_is_zero_exact(A) -> bool:
    """``det(A) == 0`` exactly for the stored ``A``."""
    N = integer_matrix(A)
    return rank_exact(N) < len(N)


def psd_exact(S: list[list[Fraction]]) -> tuple[bool, Fraction | None]:
    """Exact positive semidefiniteness of a symmetric rational matrix (``LDL^T`` with diagonal pivoting).

    A symmetric matrix is PSD iff elimination with the largest remaining diagonal pivot never meets a
    negative diagonal and, once every remaining diagonal is zero, the remaining block is zero (a zero
    diagonal entry of a PSD matrix has a zero row). Returns ``(psd, smallest positive pivot)``.
    """
    M = [list(r) for r in S]
    left = list(range(len(M)))
    smallest: Fraction | None = None
    while left:
        k = max(left, key=lambda i: M[i][i])
        piv = M[k][k]
        if piv < 0:
            return False, smallest
        if piv == 0:
            return all(M[i][j] == 0 for i in left for j in left), smallest
        smallest = piv if smallest is None else min(smallest, piv)
        left.remove(k)
        for i in left:
            f = M[i][k] / piv
            if f:
                for j in left:
                    M[i][j] -= f * M[k][j]
    return True, smallest


def solve_consistent(G: list[list[Fraction]], b: list[Fraction]) -> list[Fraction] | None:
    """One exact solution of ``G y = b`` (free variables 0), or ``None`` if the system is inconsistent."""
    n = len(G)
    rows = [list(G[i]) + [b[i]] for i in range(n)]
    ncols = len(G[0]) if n else 0
    pivots, r = [], 0
    for c in range(ncols):
        p = next((i for i in range(r, n) if rows[i][c] != 0), None)
        if p is None:
            continue
        rows[r], rows[p] = rows[p], rows[r]
        inv = 1 / rows[r][c]
        rows[r] = [x * inv for x in rows[r]]
        for i in range(n):
            if i != r and rows[i][c] != 0:
                f = rows[i][c]
                rows[i] = [x - f * y for x, y in zip(rows[i], rows[r], strict=True)]
        pivots.append(c)
        r += 1
    if any(rows[i][-1] != 0 for i in range(r, n)):
        return None
    y = [Fraction(0)] * ncols
    for i, c in enumerate(pivots):
        y[c] = rows[i][-1]
    return y


def project_onto_null_space(rows: list[list[Fraction]], z: list[Fraction]) -> list[Fraction]:
    """Exact orthogonal projection of ``z`` onto ``{x : rows x = 0}``: ``z - R^T (R R^T)^-1 R z`` over
    a maximal independent subset ``R`` of the rows (the others are combinations of them, so they
    vanish too). Integer arithmetic throughout (rows scaled to integers, which changes neither the
    null space nor the projector; Bareiss elimination of the SPD ``R R^T``); Fractions only in the
    final back substitution."""
    ints = []
    for r in rows:
        scale = math.lcm(*(x.denominator for x in r)) if r else 1
        ints.append([int(x * scale) for x in r])
    chosen = _independent_rows(ints)
    if not chosen:
        return list(z)
    R = [ints[i] for i in chosen]
    den = math.lcm(*(x.denominator for x in z)) if z else 1
    zi = [int(x * den) for x in z]
    m = len(R)
    G = [[sum(a * b for a, b in zip(R[i], R[k], strict=True)) for k in range(m)] for i in range(m)]
    rhs = [sum(a * b for a, b in zip(R[i], zi, strict=True)) for i in range(m)]
    y = _solve_spd_exact(G, rhs)
    out = []
    for j in range(len(z)):
        corr = sum((R[k][j] * y[k] for k in range(m) if R[k][j]), Fraction(0))
        out.append((zi[j] - corr) / den)
    return out


def _independent_rows(rows: list[list[int]]) -> list[int]:
    """Indices of a maximal linearly independent subset of integer rows (fraction-free)."""
    chosen: list[int] = []
    basis: list[tuple[int, list[int]]] = []          # (pivot column, reduced row)
    for idx, r in enumerate(rows):
        v = list(r)
        for col, b in basis:
            if v[col]:
                f, p = v[col], b[col]
                v = [p * x - f * y for x, y in zip(v, b, strict=True)]
                g = math.gcd(*v) if any(v) else 1
                v = [x // g for x in v] if g > 1 else v
        nz = next((c for c, x in enumerate(v) if x), None)
        if nz is not None:
            basis.append((nz, v))
            chosen.append(idx)
    return chosen


def _solve_spd_exact(G: list[list[int]], b: list[int]) -> list[Fraction]:
    """``G y = b`` for a nonsingular symmetric positive definite integer ``G`` (Bareiss forward
    elimination without pivoting -- the pivots are the leading minors, all positive -- then back
    substitution)."""
    m = len(G)
    A = [list(G[i]) + [b[i]] for i in range(m)]
    prev = 1
    for k in range(m):
        p = A[k][k]
        if p <= 0:
            raise ArithmeticError("R R^T is not positive definite: dependent rows were kept")
        for i in range(k + 1, m):
            A[i] = [(p * A[i][j] - A[i][k] * A[k][j]) // prev if j > k else 0 for j in range(m + 1)]
        prev = p
    y = [Fraction(0)] * m
    for i in range(m - 1, -1, -1):
        s = Fraction(A[i][m]) - sum((A[i][j] * y[j] for j in range(i + 1, m) if A[i][j]), Fraction(0))
        y[i] = s / A[i][i]
    return y
