"""Tests of proofs_check._eig_enclosure and of the pole margin rule (region S(alpha, r, theta), Eq. (13)).

Expectations are independent of the code under test: matrices are built in exact integer arithmetic
with a known spectrum (``strategies.known_spectrum_matrices``), Jordan blocks and their perturbations
have closed-form eigenvalues, and the components of the discs are recomputed here by union-find.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import known_spectrum_matrices

from proofs_check._check import Status, classify
from proofs_check._data import Region
from proofs_check._eig_enclosure import enclose_eigenvalues
from proofs_check.poles import _grid_check, eig_margins

EPS = float(np.finfo(float).eps)


def _components(centers, radii):
    """Union-find over touching discs (the test's own)."""
    n = len(centers)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i
    for i in range(n):
        for j in range(i):
            if abs(centers[i] - centers[j]) <= radii[i] + radii[j]:
                parent[root(i)] = root(j)
    return [root(i) for i in range(n)]


def _assert_encloses(enclosure, k, eigenvalues):
    """Every exact eigenvalue is in a disc, and each component holds as many as it has discs."""
    c, r = enclosure.centers[k], enclosure.radii[k]
    label = _components(c, r)
    count: dict[int, int] = {}
    for mu in eigenvalues:
        inside = np.abs(mu - c) <= r + 8 * EPS * abs(mu)
        assert inside.any(), (mu, c, r)
        owners = {label[i] for i in np.flatnonzero(inside)}
        assert len(owners) == 1
        count[owners.pop()] = count.get(label[int(np.flatnonzero(inside)[0])], 0) + 1
    if np.all(np.isfinite(r)):
        for lab in set(label):
            assert count.get(lab, 0) == label.count(lab)


@given(known_spectrum_matrices())
def test_discs_enclose_the_exact_spectrum(case):
    A, eigenvalues, _ = case
    enclosure = enclose_eigenvalues(A[None], widths=lambda c: np.abs(c))
    _assert_encloses(enclosure, 0, eigenvalues)


@given(known_spectrum_matrices(n_max=5), st.floats(1e-12, 1e-7))
def test_discs_enclose_every_matrix_of_the_interval(case, size):
    """The exact matrix is a point of the interval around a perturbed centre: its spectrum is enclosed."""
    A, eigenvalues, _ = case
    rng = np.random.default_rng(0)
    center = A + size * np.abs(A) * rng.uniform(-1, 1, A.shape)
    F = np.nextafter(np.abs(center - A), np.inf)     # |center - A| rounded up: A is in the interval
    enclosure = enclose_eigenvalues(center[None], F[None], widths=lambda c: np.abs(c))
    _assert_encloses(enclosure, 0, eigenvalues)


@given(known_spectrum_matrices(clusters=False, entry_max=1))
def test_separated_spectra_spread_over_1e7_are_certified_tightly(case):
    """Issue 11's target: tolerance <= 1e-6 |margin| for well-separated eigenvalues, any spread."""
    A, eigenvalues, separated = case
    alpha = 0.5 * float(np.min(-eigenvalues.real))
    _, margins, tols = eig_margins(A[None], Region(alpha, None, None))
    exact = float(np.min(-eigenvalues.real)) - alpha
    assert abs(margins[0] - exact) <= tols[0] + 8 * EPS * alpha    # the tolerance covers the centres
    if separated:
        assert classify(float(margins[0]), float(tols[0])) is Status.PASS
        assert tols[0] <= 1e-6 * abs(margins[0])


def _unimodular_spread():
    """A fixed spread-1e7 loop (integer entries): eigenvalues -1, -3, -16, -1024, -2^17, -2^23."""
    L = np.array([[1, 0, 0, 0, 0, 0], [2, 1, 0, 0, 0, 0], [-1, 1, 1, 0, 0, 0], [2, -2, 1, 1, 0, 0],
                  [1, 2, -1, 2, 1, 0], [-2, 1, 2, -1, 1, 1]])
    S = L @ L.T
    S_inv = np.round(np.linalg.inv(S))
    assert np.array_equal(S @ S_inv, np.eye(6))      # det S = 1: the integer inverse is exact
    lam = np.array([-1, -3, -16, -1024, -2**17, -2**23])
    A = S @ np.diag(lam) @ S_inv
    assert np.all(np.abs(A) < 2**53)
    return A.astype(float), lam


def _old_tolerance(A):
    """Issue 11's 'before': Bauer-Fike kappa_2(V) 4 n eps ||A||_F."""
    V = np.linalg.eig(A)[1]
    return np.linalg.cond(V) * 4 * A.shape[0] * EPS * np.linalg.norm(A)


def test_ill_conditioned_correct_loop_is_certified():
    A, lam = _unimodular_spread()
    region = Region(1.0 - 1e-4, None, None)          # the slowest pole is inside by 1e-4
    _, m, t = eig_margins(A[None], region)
    assert _old_tolerance(A) > 1e-4                  # the old rule could not decide this loop
    assert classify(float(m[0]), float(t[0])) is Status.PASS and t[0] <= 1e-6 * m[0]
    _, m, t = eig_margins(A[None], Region(1.0 + 1e-4, None, None))
    assert classify(float(m[0]), float(t[0])) is Status.FAIL     # -1 is outside by 1e-4: an isolated disc


def test_eigenvalue_just_outside_by_less_than_the_old_tolerance_fails():
    """[[-1, 1], [2^-60, -1]]: eigenvalues -1 +- 2^-30 (closed form), 2^-29 apart."""
    A = np.array([[-1.0, 1.0], [2.0**-60, -1.0]])
    old = _old_tolerance(A)
    outside = Region(1.0 - 2.0**-31, None, None)     # -1 + 2^-30 is outside by 2^-31
    _, m, t = eig_margins(A[None], outside)
    assert old > 2.0**-31 and classify(float(m[0]), float(t[0])) is Status.FAIL
    inside = Region(1.0 - 2.0**-28, None, None)       # both inside by >= 2^-29
    _, m, t = eig_margins(A[None], inside)
    assert classify(float(m[0]), float(t[0])) is Status.PASS


@pytest.mark.parametrize("n", [2, 3, 5])
def test_jordan_block_in_an_interval_is_never_a_pass(n):
    """The interval around an exact Jordan block at -1 of size n, radius d, holds matrices with an
    eigenvalue -1 + d^(1/n) (d in the corner entry): outside Re s < -(1 - 1e-9) for d = 1e-16."""
    J = -np.eye(n) + np.eye(n, k=1)
    F = np.full((1, n, n), 1e-16)
    true_worst = -1 + 1e-16 ** (1 / n)
    assert true_worst > -(1 - 1e-9)
    _, m, t = eig_margins(J[None], Region(1 - 1e-9, None, None), F)
    assert classify(float(m[0]), float(t[0])) is not Status.PASS
    _, m, t = eig_margins(J[None], Region(1 - 1e-9, None, None))     # no interval: -1 exactly, inside
    assert classify(float(m[0]), float(t[0])) is not Status.FAIL


def test_rigid_body_jordan_block_is_not_decided_as_inside():
    """[[0, 1], [0, 0]] (a rigid-body mode): the eigenvalue 0 is outside every region; never a pass."""
    J = np.array([[[0.0, 1.0], [0.0, 0.0]]])
    for forming in (None, np.full((1, 2, 2), 1e-15)):
        _, m, t = eig_margins(J, Region(None, None, None), forming)
        assert classify(float(m[0]), float(t[0])) is not Status.PASS


def test_sector_and_disk_margins_on_a_complex_pair():
    """Eigenvalues -1 +- 1j (closed form): sector 60 deg margin sqrt2 sin 15 deg, disk r = 2 margin 2 - sqrt2."""
    A = np.array([[[-1.0, 1.0], [-1.0, -1.0]]])
    _, m, t = eig_margins(A, Region(None, 2.0, 60.0))
    expected = min(math.sqrt(2) * math.sin(math.radians(15)), 2 - math.sqrt(2), 1.0)
    assert abs(m[0] - expected) < 1e-12 and classify(float(m[0]), float(t[0])) is Status.PASS
    _, m, t = eig_margins(A, Region(None, None, 30.0))
    assert classify(float(m[0]), float(t[0])) is Status.FAIL


def test_non_finite_loop_is_inconclusive_and_stacks_are_independent():
    good = np.diag([-2.0, -3.0])
    bad = np.array([[np.nan, 0.0], [0.0, -1.0]])
    _, m, t = eig_margins(np.stack([good, bad, good]), Region(1.0, None, None))
    assert [classify(float(a), float(b)) for a, b in zip(m, t, strict=True)] == [
        Status.PASS, Status.INCONCLUSIVE, Status.PASS]


def test_grid_check_is_not_green_when_a_larger_margin_is_undecided():
    """The loop of smallest margin passes, another one is undecided: the grid is inconclusive."""
    w = np.array([[-1.0 + 0j], [-2.0 + 0j], [-3.0 + 0j]])
    check = _grid_check("g", "poles-grid", "t", w, np.array([0.5, 2.0, 1.0]),
                        np.array([1e-12, 3.0, 1e-12]), lambda k: {"k": k})
    assert check.status is Status.INCONCLUSIVE and check.evidence["k"] == 1
    check = _grid_check("g", "poles-grid", "t", w, np.array([0.5, 2.0, -1.0]),
                        np.array([1e-12, 3.0, 1e-12]), lambda k: {"k": k})
    assert check.status is Status.FAIL and check.evidence["n_undecided"] == 1


@given(st.integers(0, 2**32 - 1), st.integers(1, 6), st.integers(0, 60))
def test_residual_bounds_hold_in_exact_arithmetic(seed, n, decades):
    """The residual of the refinement and its bound against the exact rational residual."""
    from fractions import Fraction

    from proofs_check._eig_enclosure import _pair_residual

    rng = np.random.default_rng(seed)
    scale = 2.0 ** rng.integers(-decades, decades + 1, size=(1, n, n))
    A = rng.normal(size=(1, n, n)) * scale
    V = rng.normal(size=(1, n, n)) + 1j * rng.normal(size=(1, n, n))
    W = 1e-9 * (rng.normal(size=(1, n, n)) + 1j * rng.normal(size=(1, n, n)))
    c = rng.normal(size=(1, n)) * 2.0 ** rng.integers(-decades, decades + 1, size=(1, n)) + 1j * rng.normal(size=(1, n))
    R, err = _pair_residual(A, V, W, c)
    F = Fraction
    for i in range(n):
        for j in range(n):
            vw = [(F(V[0, l, j].real) + F(W[0, l, j].real), F(V[0, l, j].imag) + F(W[0, l, j].imag)) for l in range(n)]
            re = sum(F(A[0, i, l]) * vw[l][0] for l in range(n)) - (vw[i][0] * F(c[0, j].real) - vw[i][1] * F(c[0, j].imag))
            im = sum(F(A[0, i, l]) * vw[l][1] for l in range(n)) - (vw[i][0] * F(c[0, j].imag) + vw[i][1] * F(c[0, j].real))
            d = abs(re - F(R[0, i, j].real)) + abs(im - F(R[0, i, j].imag))
            assert d <= F(err[0, i, j]), (i, j, float(d), err[0, i, j])


def test_stack_balancing_is_lapacks():
    """The vectorized power-of-two balancing gives LAPACK's (scipy's matrix_balance) diagonal."""
    import scipy.linalg

    from proofs_check.poles import _balance_scales, balanced

    rng = np.random.default_rng(5)
    units = 2.0 ** rng.integers(-30, 30, size=6)
    A = rng.normal(size=(50, 6, 6)) * units[None, :, None] / units[None, None, :]
    A[:10, 2, :] *= 1e-9
    A[10:20, :, 3] = 0.0
    expected = np.stack([scipy.linalg.matrix_balance(a, permute=False, separate=True)[1][0] for a in A])
    assert np.array_equal(_balance_scales(A), expected)
    A[0, 0, 0] = np.nan
    out, _ = balanced(A)
    assert np.isnan(out[0, 0, 0]) and np.array_equal(out[1], A[1] / expected[1][:, None] * expected[1][None, :])
