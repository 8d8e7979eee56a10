"""Exact rational proof of the LMIs of Theorems 1 and 2 (family ``lmi-exact``).

Equation numbers refer to the paper in ``../shared/paper/``.

Rounding choice: every stored float (X, M, mu, alpha, r, plant entries, K) IS a dyadic rational
``N / 2^k``; it is converted exactly (``float.as_integer_ratio``, the same value as
``fractions.Fraction(x)``), never through ``limit_denominator``. The certificate is therefore about
exactly the stored numbers. ``X`` is replaced by ``(X + X^T) / 2`` exactly (the LMIs need a symmetric X).
Sums and products of dyadic rationals are dyadic, so each LMI block is held as an integer matrix with one
common power-of-two denominator (:class:`Dyadic`) and no gcd is ever computed.

Negative definiteness of a block ``L`` is proved by Sylvester's criterion on ``-L``: fraction-free
(Bareiss) elimination yields the leading principal minors as its pivots; all of them are strictly
positive iff ``-L`` is positive definite, i.e. iff all pivots of the exact ``LDL^T`` of ``-L`` are
positive. The sector LMI (16) contains ``sin(theta), cos(theta)``, which are irrational: dividing by
``sin(theta) > 0`` leaves ``cot(theta)``, which is enclosed in a dyadic interval ``[t_lo, t_hi]`` (the
float value widened by ``1e-12 (1 + |t| + 1/sin^2 theta)``, many orders of magnitude above the error of
the float computation); the block is affine in ``t``, so negative definiteness at both ends proves it
on the whole interval.

``lmi-exact.gain`` certifies the gain that is implemented: with ``M' = K X`` (exact product of the
stored float K and the rational X) the LMIs in ``(X, M')`` are those of ``A_cl = A - B K`` itself.

Timing (one core, a position-feedback spring chain, entries of about 175 bits after scaling):

===========  ==========  ===========  ======================
n_aug        alpha (n)   radius (2n)  theta (2n, two blocks)
===========  ==========  ===========  ======================
5            < 1 ms      1 ms         2 ms
11           1 ms        14 ms        49 ms
17           5 ms        0.11 s       0.34 s
21           11 ms       0.26 s       0.88 s
===========  ==========  ===========  ======================

Cost grows roughly like size^4 (size^3 operations on integers whose length grows like size). Blocks
larger than :data:`MAX_SIZE` = 64 (about 2.5 s each) are not attempted: the check is inconclusive with
that reason. ``lmi-exact.gain`` repeats every LMI once more with ``M' = K X``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ._check import Check, Status
from ._data import ResultData, Vertex
from .augment import augment
from .lmi import (
    Tracked,
    _power_of_two_scaling,
    augmented_radii,
    lmi_block,
    region_families,
    tracked_X,
)

MAX_SIZE = 64


@dataclass(frozen=True)
class Dyadic:
    """An exact matrix ``N / 2^shift`` with ``N`` an object array of Python ints."""

    N: np.ndarray
    shift: int

    @classmethod
    def from_float(cls, a) -> Dyadic:
        a = np.atleast_2d(np.asarray(a, dtype=float)) if np.ndim(a) else np.array([[float(a)]])
        ratios = [[float(x).as_integer_ratio() for x in row] for row in a]
        shift = max((d.bit_length() - 1 for row in ratios for _, d in row), default=0)
        N = np.array([[num << (shift - (den.bit_length() - 1)) for num, den in row] for row in ratios],
                     dtype=object).reshape(a.shape)
        return cls(N, shift)

    @property
    def T(self) -> Dyadic:
        return Dyadic(self.N.T, self.shift)

    def at(self, shift: int) -> np.ndarray:
        return self.N * (1 << (shift - self.shift))

    def __matmul__(self, other: Dyadic) -> Dyadic:
        if self.N.shape[1] == 0:
            return Dyadic(np.zeros((self.N.shape[0], other.N.shape[1]), dtype=object), 0)
        return Dyadic(np.dot(self.N, other.N), self.shift + other.shift)

    def __add__(self, other: Dyadic) -> Dyadic:
        s = max(self.shift, other.shift)
        return Dyadic(self.at(s) + other.at(s), s)

    def __sub__(self, other: Dyadic) -> Dyadic:
        s = max(self.shift, other.shift)
        return Dyadic(self.at(s) - other.at(s), s)

    def __neg__(self) -> Dyadic:
        return Dyadic(-self.N, self.shift)

    def times(self, c: float) -> Dyadic:
        """Multiply by the exact value of the float ``c``."""
        num, den = float(c).as_integer_ratio()
        return Dyadic(self.N * num, self.shift + den.bit_length() - 1)


def _eye(k: int, c: float) -> Dyadic:
    E = np.zeros((k, k), dtype=object)
    for i in range(k):
        E[i, i] = 1
    return Dyadic(E, 0).times(c)


def dyadic_block(rows: list[list[Dyadic]]) -> Dyadic:
    s = max(b.shift for r in rows for b in r)
    return Dyadic(np.block([[b.at(s) for b in r] for r in rows]).astype(object), s)


def leading_minors_positive(N: np.ndarray) -> tuple[bool, int, list[int]]:
    """Bareiss elimination on the integer matrix ``N``: (all leading minors > 0, size reached, minors)."""
    A = N.copy()
    n = A.shape[0]
    prev, minors = 1, []
    for k in range(n):
        piv = A[k, k]
        minors.append(piv)
        if piv <= 0:
            return False, k, minors
        if k < n - 1:
            A[k + 1:, k + 1:] = (A[k + 1:, k + 1:] * piv - np.outer(A[k + 1:, k], A[k, k + 1:])) // prev
        prev = piv
    return True, n, minors


def _min_pivot(minors: list[int], shift: int) -> float:
    """Smallest LDL^T pivot D_k / D_{k-1} of the scaled matrix, as a float in the original units."""
    ratios = [minors[0]] + [a / b if b else math.inf for a, b in zip(minors[1:], minors[:-1], strict=False)]
    return min(math.ldexp(float(r), -shift) for r in ratios)


def blocks_exact(name: str, param: float | None, v: Vertex, X: Dyadic, M: Dyadic) -> list[Dyadic]:
    """The exact LMI block(s) of family ``name``; theta gives two (interval ends of cot(theta))."""
    A, B = Dyadic.from_float(v.A), Dyadic.from_float(v.B)
    W = A @ X - B @ M
    He = W + W.T
    if name == "hinf":  # LMI (12)
        p, ny = v.H.shape[1], v.C.shape[0]
        Z = Dyadic.from_float(v.C) @ X - Dyadic.from_float(v.D) @ M
        H, G = Dyadic.from_float(v.H), Dyadic.from_float(v.G)
        return [dyadic_block([[He, H, Z.T], [H.T, _eye(p, -float(param or 0.0)), G.T],
                              [Z, G, _eye(ny, -1.0)]])]
    if name == "alpha":  # LMI (14)
        return [He + X.times(2.0 * float(param or 0.0))]
    if name == "radius":  # LMI (15)
        rX = -X.times(float(param or 0.0))
        return [dyadic_block([[rX, W], [W.T, rX]])]
    if name == "theta":  # LMI (16) divided by sin(theta) > 0
        t = math.radians(float(param or 0.0))
        cot = math.cos(t) / math.sin(t)
        width = 1e-12 * (1 + abs(cot) + 1 / math.sin(t) ** 2)
        skew = W - W.T
        return [dyadic_block([[He, skew.times(c)], [skew.T.times(c), He]])
                for c in (cot - width, cot + width)]
    raise ValueError(f"unknown LMI family {name!r}")


def prove_negative_definite(blocks: list[Dyadic]) -> tuple[Status, dict]:
    """PASS iff every block is exactly negative definite; FAIL as soon as one is not."""
    start, worst = time.perf_counter(), math.inf
    for L in blocks:
        size = L.N.shape[0]
        if size > MAX_SIZE:
            return Status.INCONCLUSIVE, {"reason": f"block size {size} > MAX_SIZE = {MAX_SIZE}"}
        if size == 0:
            continue
        ok, reached, minors = leading_minors_positive(-L.N)
        if not ok:
            return Status.FAIL, {"reason": f"leading minor of order {reached + 1} of -L is not positive",
                                 "size": size, "seconds": time.perf_counter() - start}
        worst = min(worst, _min_pivot(minors, L.shift))
    return Status.PASS, {"min_ldl_pivot": worst, "seconds": time.perf_counter() - start,
                         "size": max(b.N.shape[0] for b in blocks)}


def _check(cid: str, title: str, status: Status, evidence: dict) -> Check:
    margin = {Status.PASS: evidence.get("min_ldl_pivot", math.inf), Status.FAIL: -math.inf,
              Status.INCONCLUSIVE: math.nan}[status]
    return Check(id=cid, family="lmi-exact", title=title, status=status, margin=float(margin),
                 tolerance=0.0, evidence=evidence)


Entry = tuple[str, int, list[Dyadic], list[Dyadic] | None]


def _all_blocks(data: ResultData, X: Dyadic, M: Dyadic, M_float: np.ndarray | None) -> list[Entry]:
    """``(family, vertex, blocks to prove negative definite, blocks whose failure refutes)``.

    Exact vertices: the blocks themselves (both roles). Vertices known to within the scope's radii:
    with ``D`` the power-of-two Jacobi scaling and ``tau`` of :func:`enclosure_shift`,
    ``D L D + tau I < 0`` proves the LMI for every plant within the radii, and ``D L D - tau I`` not
    negative definite refutes it for every such plant; in between the check is inconclusive."""
    assert data.X is not None and M_float is not None   # the callers check for a stored X, M
    aug = [augment(data.feedback, v) for v in data.vertices]
    radii = augmented_radii(data)
    out: list[Entry] = []
    for name, param in region_families(data):
        if param is None:
            continue
        for i, (v, r) in enumerate(zip(aug, radii, strict=True), start=1):
            blocks = blocks_exact(name, param, v, X, M)
            if r is None:
                out.append((name, i, blocks, None))
                continue
            d, tau = enclosure_shift(name, param, v, r, tracked_X(data), M_float)
            scaled = [congruence(b, d) for b in blocks]
            out.append((name, i, [b + _eye(b.N.shape[0], tau) for b in scaled],
                        [b - _eye(b.N.shape[0], tau) for b in scaled]))
    return out


def congruence(B: Dyadic, d: np.ndarray) -> Dyadic:
    """``D B D`` exactly, for ``D = diag(d)`` with powers of two ``d``."""
    e = [int(round(math.log2(float(x)))) for x in d]
    lo = min(e, default=0)
    k = len(e)
    N = B.N.copy()
    for a in range(k):
        for b in range(k):
            N[a, b] = N[a, b] << ((e[a] - lo) + (e[b] - lo))
    shift = B.shift - 2 * lo
    if shift < 0:
        N, shift = N * (1 << -shift), 0
    return Dyadic(N, shift)


def decide(entry: Entry) -> tuple[Status, dict]:
    """PASS if the proving blocks are negative definite; FAIL if the refuting ones are not; else
    INCONCLUSIVE (the enclosure is too wide to decide)."""
    _, _, prove, refute = entry
    status, ev = prove_negative_definite(prove)
    if status is not Status.FAIL or refute is None:
        return status, ev
    status2, ev2 = prove_negative_definite(refute)
    if status2 is Status.PASS:
        return Status.INCONCLUSIVE, {**ev, "reason": "not decided within the enclosure radii of the "
                                     "vertex plants (L + tau I not < 0, L - tau I < 0)"}
    return status2, ev2


def enclosure_shift(name: str, param: float, v: Vertex, r: Vertex, X: Tracked, M: np.ndarray
                    ) -> tuple[np.ndarray, float]:
    """The Jacobi scaling ``d`` (powers of two) and an upper bound ``tau`` of ``||D (L(P) - L(v)) D||_2``
    over every plant ``|P - v| <= r`` (entrywise).

    From the rigorous forming-error bound ``E`` of :func:`proofs_check.lmi.lmi_block` started at the
    radii: ``|L(P) - L_float| <= E`` and ``|L(v) - L_float| <= E``, so ``2 ||D E D||_F`` bounds it. Proving
    ``D L(v) D + tau I < 0`` exactly then proves ``L(P) < 0`` for every such plant (a congruence).
    The sector block is divided by ``sin(theta)`` here (see :func:`blocks_exact`), so is ``tau``."""
    L = lmi_block(name, param, v, X, Tracked.exact(M), r)
    d = _power_of_two_scaling(L.value)
    tau = 2.0 * float(np.linalg.norm(L.error * d[:, None] * d[None, :], "fro")) * (1 + 1e-9) + 1e-300
    if name == "theta":
        tau /= math.sin(math.radians(float(param))) * (1 - 1e-12)
    return d, tau


def exact_X(data: ResultData) -> Dyadic:
    """The Lyapunov matrix every exact check uses: ``V V^T`` for a stored factor ``lmi.X_factor``
    (exactly, whatever the stored ``X``), else ``(X + X^T) / 2`` of the stored ``X``."""
    if data.X_factor is not None:
        V = Dyadic.from_float(data.X_factor)
        return V @ V.T
    assert data.X is not None
    Xf = Dyadic.from_float(data.X)
    return Dyadic(Xf.N + Xf.N.T, Xf.shift + 1)  # (X + X^T) / 2, exact


def check_lmis_exact(data: ResultData) -> list[Check]:
    """Family ``lmi-exact``: the LMIs in exact arithmetic for ``(X, M)`` and for ``(X, K X)``."""
    if data.X is None or data.M is None:
        return []
    X = exact_X(data)
    status, ev = prove_negative_definite([-X])
    checks = [_check("lmi-exact.X", "X > 0 (exact)", status, ev)]
    # with a factor, M is K V V^T exactly (the stored M, a rounding of it, is not used by any proof)
    M, M_float = ((Dyadic.from_float(data.K) @ X, data.K @ data.X) if data.X_factor is not None
                  else (Dyadic.from_float(data.M), data.M))
    for entry in _all_blocks(data, X, M, M_float):
        name, i = entry[0], entry[1]
        status, ev = decide(entry)
        checks.append(_check(f"lmi-exact.{name}.v{i}", f"{name} LMI at vertex {i} (exact)", status, ev))
    checks.append(_gain_check(data, X))
    return checks


def _gain_check(data: ResultData, X: Dyadic) -> Check:
    """The stored K satisfies the LMIs with the stored X and M' = K X (exact)."""
    M_gain = Dyadic.from_float(data.K) @ X
    assert data.X is not None
    M_float = data.K @ ((data.X + data.X.T) / 2)
    statuses, evidence = [], {}
    for entry in _all_blocks(data, X, M_gain, M_float):
        name, i = entry[0], entry[1]
        status, ev = decide(entry)
        statuses.append(status)
        evidence[f"{name}.v{i}"] = ev
        if status is Status.FAIL:
            break
    overall = (Status.FAIL if Status.FAIL in statuses else
               Status.INCONCLUSIVE if Status.INCONCLUSIVE in statuses else Status.PASS)
    pivots = [e.get("min_ldl_pivot", math.inf) for e in evidence.values()]
    return _check("lmi-exact.gain", "the stored gain K satisfies the LMIs with X and M' = K X (exact)",
                  overall, {"per_lmi": evidence, "min_ldl_pivot": min(pivots, default=math.inf)})
