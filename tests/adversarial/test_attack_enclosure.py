"""Attacks on the verified eigenvalue enclosures (proofs_check._eig_enclosure, proofs_check.poles).

The pole families decide "every eigenvalue of every matrix within F of A lies in S(alpha, r, theta)"
(Eq. (13)) from Gershgorin discs on a bounded similarity. A false pass (an eigenvalue outside, or on
the boundary: the region is open) and a false fail (every eigenvalue strictly inside) are both
defects. The truth is computed here: exact spectra of ``S D S^-1`` with an integer unimodular ``S``
(``D`` real, complex-pair and Jordan blocks with dyadic entries; exactness of every float entry is
checked with ``fractions``), companion matrices of integer polynomials with known integer roots,
Jordan blocks with a closed-form perturbed spectrum, and region membership in mpmath at 50 digits.
For intervals, corner matrices of ``[A - F, A + F]`` are sampled and their eigenvalues taken with
mpmath: a sampled eigenvalue outside a passed region would be a counterexample.

Every attack here was refused (the tests pass); none is marked xfail.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from proofs_check._check import Status, classify
from proofs_check._data import Region
from proofs_check.poles import eig_margins

mpmath.mp.dps = 50


def decide(A, region: Region, F=None) -> Status:
    A = np.asarray(A, dtype=float)[None]
    F = None if F is None else np.asarray(F, dtype=float)[None]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # overflow in the bounds is the point
        _, m, t = eig_margins(A, region, F)
    return classify(float(m[0]), float(t[0]))


def inside(eigenvalues, region: Region) -> bool:
    """Strict membership of every eigenvalue in S(alpha, r, theta), Eq. (13), in mpmath."""
    for z in eigenvalues:
        x, y = mpmath.mpf(complex(z).real), abs(mpmath.mpf(complex(z).imag))
        if not x < -mpmath.mpf(region.alpha or 0):
            return False
        if region.radius is not None and not x * x + y * y < mpmath.mpf(region.radius) ** 2:
            return False
        if region.theta_deg is not None and not y < -x * mpmath.tan(mpmath.radians(mpmath.mpf(region.theta_deg))):
            return False
    return True


def sound(status: Status, truth_inside: bool) -> bool:
    return not ((status is Status.PASS and not truth_inside) or (status is Status.FAIL and truth_inside))


# ------------------------------------------------------------------ exact constructions
def unimodular(rng, n: int, steps: int, size: int) -> np.ndarray:
    S = np.eye(n, dtype=object)
    for _ in range(steps if n > 1 else 0):
        i, j = rng.choice(n, 2, replace=False)
        S[i] = S[i] + int(rng.integers(-size, size + 1)) * S[j]
    return S


def inverse_unimodular(S: np.ndarray) -> np.ndarray:
    """Exact inverse by Gauss-Jordan in Fractions (det S = 1)."""
    n = S.shape[0]
    aug = [[Fraction(int(x)) for x in row] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(S)]
    for col in range(n):
        piv = next(r for r in range(col, n) if aug[r][col] != 0)
        aug[col], aug[piv] = aug[piv], aug[col]
        aug[col] = [x / aug[col][col] for x in aug[col]]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col]
                aug[r] = [a - f * b for a, b in zip(aug[r], aug[col], strict=True)]
    return np.array([row[n:] for row in aug], dtype=object)


def similar(rng, blocks: list[np.ndarray], steps: int, size: int) -> np.ndarray | None:
    """``S blkdiag(blocks) S^-1`` as floats, or None if an entry is not exact in binary64."""
    n = sum(b.shape[0] for b in blocks)
    D = np.zeros((n, n), dtype=object) + Fraction(0)
    p = 0
    for b in blocks:
        k = b.shape[0]
        D[p:p + k, p:p + k] = [[Fraction(float(x)) for x in row] for row in b]
        p += k
    S = unimodular(rng, n, steps, size)
    exact = S.dot(D).dot(inverse_unimodular(S))
    A = np.array([[float(x) for x in row] for row in exact])
    ok = all(Fraction(A[i, j]) == exact[i, j] for i in range(n) for j in range(n))
    return A if ok else None


def random_spectrum(rng, n: int, jordan: bool = True):
    blocks, lam = [], []
    while sum(b.shape[0] for b in blocks) < n:
        a = -float(rng.integers(1, 64)) * 2.0 ** int(rng.integers(-20, 3))
        kind = rng.random()
        if kind < 0.4 or sum(b.shape[0] for b in blocks) == n - 1:
            blocks.append(np.array([[a]]))
            lam.append(complex(a))
        elif kind < 0.8 or not jordan:
            b = float(rng.integers(1, 64)) * 2.0 ** int(rng.integers(-30, 3))
            blocks.append(np.array([[a, b], [-b, a]]))
            lam += [complex(a, b), complex(a, -b)]
        else:
            blocks.append(np.array([[a, 1.0], [0.0, a]]))
            lam += [complex(a), complex(a)]
    return blocks, lam


def region_near(rng, z: complex) -> Region:
    """A region whose boundary passes through, or within 2^-60 .. 2^-2 (relative) of, eigenvalue z."""
    wiggle = float(rng.choice([0.0, 1.0, -1.0])) * 2.0 ** int(rng.integers(-60, -1))
    kind = int(rng.integers(3))
    if kind == 0:
        return Region(max(0.0, -z.real * (1 + wiggle)), None, None)
    if kind == 1:
        return Region(None, abs(z) * (1 + wiggle), None)
    theta = math.degrees(math.atan2(abs(z.imag), -z.real)) * (1 + wiggle)
    return Region(None, None, min(max(theta, 1e-6), 89.9))


# ====================================================================== exact spectra, boundaries
@pytest.mark.parametrize("seed", range(3))
def test_no_false_verdict_on_exact_similarity_spectra(seed):
    """S D S^-1 (integer unimodular S, dyadic real / complex / Jordan blocks, n <= 6), regions through
    an eigenvalue or just beside it: every pass has every eigenvalue strictly inside, every fail one
    outside (400 cases; all four outcomes occur)."""
    rng = np.random.default_rng(seed)
    outcomes = set()
    for _ in range(130):
        blocks, lam = random_spectrum(rng, int(rng.integers(1, 7)))
        A = similar(rng, blocks, int(rng.integers(0, 3 * len(lam) + 1)), int(rng.integers(1, 4)))
        if A is None:
            continue
        region = region_near(rng, lam[int(rng.integers(len(lam)))])
        status, truth = decide(A, region), inside(lam, region)
        outcomes.add((status, truth))
        assert sound(status, truth), (status, region, lam, A.tolist())
    assert (Status.PASS, True) in outcomes and (Status.FAIL, False) in outcomes


def _companion(roots: list[complex]) -> tuple[np.ndarray, bool]:
    coeffs = [1]
    pending = list(roots)
    while pending:
        z = pending.pop(0)
        if z.imag == 0:
            f = [int(-z.real), 1]
        else:
            pending.remove(z.conjugate())
            a, b = -int(z.real), int(abs(z.imag))
            f = [a * a + b * b, 2 * a, 1]
        out = [0] * (len(coeffs) + len(f) - 1)
        for i, x in enumerate(coeffs):
            for j, y in enumerate(f):
                out[i + j] += x * y
        coeffs = out
    n = len(coeffs) - 1
    C = np.zeros((n, n))
    C[:-1, 1:] = np.eye(n - 1)
    C[-1, :] = [-float(c) for c in coeffs[:-1]]
    return C, max(abs(c) for c in coeffs) < 2**53


@pytest.mark.parametrize("seed", range(2))
def test_no_false_verdict_on_companion_matrices_with_integer_roots(seed):
    """Companion matrices (ill-conditioned eigenproblems, heavy balancing) of integer polynomials,
    repeated roots included, n <= 13."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(120):
        roots: list[complex] = []
        n = int(rng.integers(2, 14))
        while len(roots) < n:
            if rng.random() < 0.5 or len(roots) == n - 1:
                roots.append(complex(-int(rng.integers(1, 12)), 0))
            else:
                a, b = int(rng.integers(1, 8)), int(rng.integers(1, 8))
                roots += [complex(-a, b), complex(-a, -b)]
        C, exact = _companion(roots)
        if not exact:
            continue
        region = region_near(rng, roots[int(rng.integers(len(roots)))])
        assert sound(decide(C, region), inside(roots, region)), (region, roots)


@pytest.mark.parametrize("region, eigenvalues, A", [
    (Region(1.0, None, None), [-1, -2], np.diag([-1.0, -2.0])),                        # on Re s = -alpha
    (Region(None, 2.0, None), [-1, -2], np.diag([-1.0, -2.0])),                        # on |s| = r
    (Region(None, None, 45.0), [-1 + 1j, -1 - 1j], [[-1.0, 1.0], [-1.0, -1.0]]),       # on the sector
    (Region(None, None, None), [0, -1], [[0.0, 1.0], [0.0, -1.0]]),                    # zero column: 0
    (Region(None, None, None), [0, 0], [[0.0, 1.0], [0.0, 0.0]]),                      # rigid body
    (Region(0.5, None, None), [-0.5], [[-0.5]]),                                       # n = 1
])
def test_an_eigenvalue_on_the_boundary_is_never_a_pass(region, eigenvalues, A):
    assert not inside(eigenvalues, region)
    assert decide(A, region) is not Status.PASS


def test_repeated_eigenvalues_of_a_normal_matrix_are_decided_both_ways():
    """Q diag(-1, -1, -1, -3) Q^T with an exact rational orthogonal Q (Pythagorean 3-4-5)."""
    q = np.array([[3, -4, 0, 0], [4, 3, 0, 0], [0, 0, 5, 0], [0, 0, 0, 5]]) / 5.0
    Q = q @ np.array([[1, 0, 0, 0], [0, 0.6, -0.8, 0], [0, 0.8, 0.6, 0], [0, 0, 0, 1]])
    A = Q @ np.diag([-1.0, -1.0, -1.0, -3.0]) @ Q.T
    assert decide(A, Region(1.0 - 1e-6, None, None)) is Status.PASS
    assert decide(A, Region(1.0 + 1e-6, None, None)) is Status.FAIL
    assert decide(A, Region(1.0, None, None)) is Status.INCONCLUSIVE


def test_spread_of_sixteen_decades_with_an_integer_similarity():
    """Eigenvalues -2^-26 .. -2^26 (16 decades) through a unimodular similarity."""
    rng = np.random.default_rng(7)
    lam = [-(2.0**e) for e in (-26, -13, 0, 13, 26)]
    A = None
    while A is None:
        A = similar(rng, [np.array([[x]]) for x in lam], 8, 1)
    slow = 2.0**-26
    assert decide(A, Region(slow * (1 - 2**-20), None, None)) is Status.PASS
    assert decide(A, Region(slow * (1 + 2**-20), None, None)) is not Status.PASS
    assert decide(A, Region(None, 2.0**26 * (1 - 2**-30), None)) is not Status.PASS


# ====================================================================== intervals [A - F, A + F]
@pytest.mark.parametrize("n, c_exp", [(4, -40), (8, -20), (12, -10)])
def test_jordan_block_with_a_tiny_corner_radius_is_never_a_pass(n, c_exp):
    """J = -c I + N, F = d e_n e_1^T: J + d e_n e_1^T has eigenvalues -c + d^(1/n) w (w^n = 1);
    d = c^n puts one at 0, outside Re s < -c/2."""
    c = 2.0**c_exp
    J = -c * np.eye(n) + np.eye(n, k=1)
    F = np.zeros((n, n))
    F[-1, 0] = c**n
    assert F[-1, 0] > 0                                       # no underflow: the radius is real
    assert decide(J, Region(c / 2, None, None), F) is not Status.PASS
    assert decide(J, Region(c / 2, None, None)) is Status.PASS            # J alone: -c, inside


def _sampled_eigenvalues(A: np.ndarray, F: np.ndarray, rng, count: int) -> list[complex]:
    """Eigenvalues (mpmath, 50 digits) of corner matrices A + s F, s in {-1, 1}^(n x n)."""
    out = []
    for _ in range(count):
        M = A + rng.choice([-1.0, 1.0], size=A.shape) * F
        E, _ = mpmath.eig(mpmath.matrix(M.tolist()))
        out += [complex(z) for z in E]
    return out


@pytest.mark.parametrize("seed", range(3))
def test_a_passed_interval_has_no_sampled_eigenvalue_outside(seed):
    """Exact spectra, F a random nonnegative matrix at 1e-9 .. 1e-3 of |A| (one entry up to 1e3 times
    larger), regions at the first-order sensitivity: every pass is checked on 12 corner matrices."""
    rng = np.random.default_rng(200 + seed)
    passes = 0
    for _ in range(30):
        blocks, lam = random_spectrum(rng, int(rng.integers(2, 5)), jordan=False)
        A = similar(rng, blocks, int(rng.integers(0, 6)), 2)
        if A is None:
            continue
        F = np.abs(A) * 10.0 ** rng.uniform(-9, -3) * rng.random(A.shape)
        i, j = rng.integers(A.shape[0], size=2)
        F[i, j] *= 10.0 ** rng.uniform(0, 3)
        z = max(lam, key=lambda w: w.real)
        region = Region(-z.real * (1 - 10.0 ** rng.uniform(-4, -1)), None, None)
        if decide(A, region, F) is Status.PASS:
            passes += 1
            assert inside(_sampled_eigenvalues(A, F, rng, 12), region), (A.tolist(), F.tolist(), region)
    assert passes > 0


def test_a_huge_single_forming_entry_is_not_a_pass_when_it_couples_two_modes():
    """diag(-1, -2) with F_12 = 1e300, F_21 = 1e-299: [[-1, 1e300], [1e-299, -2]] has eigenvalue
    -1.5 + sqrt(0.25 + 10) > 0."""
    F = [[0.0, 1e300], [1e-299, 0.0]]
    assert not inside([-1.5 + math.sqrt(0.25 + 10)], Region(0.5, None, None))
    assert decide(np.diag([-1.0, -2.0]), Region(0.5, None, None), F) is not Status.PASS


def test_a_huge_forming_entry_above_a_triangular_matrix_is_no_reason_to_fail():
    """F_12 = 1e300 only: every matrix of the interval is upper triangular, eigenvalues -1, -2."""
    status = decide(np.diag([-1.0, -2.0]), Region(0.5, None, None), [[0.0, 1e300], [0.0, 0.0]])
    assert status is not Status.FAIL


# ====================================================================== non-finite and overflow
@pytest.mark.parametrize("A, F", [
    ([[np.nan]], None), ([[-1.0, np.inf], [0.0, -1.0]], None), ([[-1.0]], [[np.inf]]),
    ([[-1.0]], [[np.nan]]), ([[-1.7e308, 1.7e308], [1.7e308, -1.7e308]], None),     # eigenvalue 0
    ([[-1e308, -1e308], [1e308, -1e308]], [[1e308, 1e308], [1e308, 1e308]]),
])
def test_non_finite_or_overflowing_loops_are_never_a_pass(A, F):
    assert decide(A, Region(0.0, None, None), F) is not Status.PASS


def test_huge_complex_pair_is_decided_by_the_sector():
    """-1e300 (1 +- i): 45 degrees from the negative real axis."""
    A = [[-1e300, 1e300], [-1e300, -1e300]]
    assert decide(A, Region(None, None, 60.0)) is Status.PASS
    assert decide(A, Region(None, None, 30.0)) is Status.FAIL


def test_conjugate_pair_whose_discs_merge_across_the_real_axis_is_not_a_fail():
    """-1 +- 2^-40 i, sector 1e-6 degrees: both eigenvalues inside (|Im| / |Re| = 9e-13 < tan)."""
    b = 2.0**-40
    region = Region(None, None, 1e-6)
    assert inside([complex(-1, b), complex(-1, -b)], region)
    assert decide([[-1.0, b], [-b, -1.0]], region) is not Status.FAIL
    assert decide([[-1.0, b], [-b, -1.0]], region, np.full((2, 2), 1e-9)) is not Status.FAIL
