"""Tri-state stability of proofs_check.hinf (ISSUE 10, item 8) on matrices with exactly known spectra.

Every test matrix is built so that its eigenvalues are known exactly from its float entries: a block
upper-triangular matrix whose diagonal blocks are ``[[a, b], [-b, a]]`` (eigenvalues ``a +- j b``) or
``[[a]]``, conjugated by a permutation and by an exact power-of-two diagonal scaling. Expectations
therefore come from the construction, not from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from proofs_check._check import Status
from proofs_check.hinf import check_hinf, hinf_norm, is_hurwitz, stability


def exact_spectrum(blocks, seed=0, coupling=1.0):
    """Matrix with the given diagonal blocks ``(a, b)`` (b = 0: a real eigenvalue), a random upper
    coupling of size ``coupling`` (rounded to multiples of 1/8, exact), permuted and 2^k-scaled."""
    rng = np.random.default_rng(seed)
    sizes = [1 if b == 0 else 2 for _, b in blocks]
    n = sum(sizes)
    A = np.zeros((n, n))
    i = 0
    for (a, b), k in zip(blocks, sizes, strict=True):
        A[i:i + k, i:i + k] = [[a]] if k == 1 else [[a, b], [-b, a]]
        A[i:i + k, i + k:] = np.round(8 * coupling * rng.uniform(-1, 1, (k, n - i - k))) / 8
        i += k
    perm = rng.permutation(n)
    scale = 2.0 ** rng.integers(-6, 7, n)
    return (A * scale[None, :] / scale[:, None])[np.ix_(perm, perm)]


def siso(A):
    n = A.shape[0]
    rng = np.random.default_rng(1)
    return A, rng.normal(size=(n, 1)), rng.normal(size=(1, n)), np.zeros((1, 1))


def test_stiff_stable_loop_with_slow_pole_is_stable():
    """Regression: Re = -3.5e-6 next to a pole at -1e9 was called unstable (margin 10 n eps ||A||)."""
    A = exact_spectrum([(-3.5e-6, 1.0), (-1e9, 0.0), (-2.0, 3.0)], coupling=1e3)
    assert stability(A) == "stable" and is_hurwitz(A)
    h = hinf_norm(*siso(A))
    assert h.stability == "stable" and h.stable and math.isfinite(h.value)


def test_stiff_unstable_loop_is_proved_unstable():
    A = exact_spectrum([(+3.5e-6, 1.0), (-1e9, 0.0), (-2.0, 3.0)], coupling=1e3)
    assert stability(A) == "unstable" and not is_hurwitz(A)
    h = hinf_norm(*siso(A))
    assert h.stability == "unstable" and h.value == math.inf and not h.stable


def test_eigenvalue_inside_the_rounding_band_is_undecided():
    A = exact_spectrum([(-1e-14, 1.0), (-1e9, 0.0)], coupling=1e3)
    assert stability(A) == "undecided" and not is_hurwitz(A)
    h = hinf_norm(*siso(A))
    assert h.stability == "undecided" and not h.stable and h.rtol == math.inf
    assert h.value >= 0 and math.isfinite(h.value)


def test_poles_on_the_axis_are_not_stable():
    A = exact_spectrum([(0.0, 2.0), (-1.0, 0.0)])
    assert stability(A) in ("undecided", "unstable") and not is_hurwitz(A)


def test_defective_stable_matrix_uses_the_lyapunov_certificate():
    """A Jordan block has no eigenvector basis (Bauer--Fike cannot decide); Lyapunov can."""
    A = np.array([[-1e-3, 1e2, 0.0], [0.0, -1e-3, 1e2], [0.0, 0.0, -1e-3]])
    assert stability(A) == "stable"


def test_check_hinf_undecided_is_inconclusive_not_fail():
    A = exact_spectrum([(-1e-14, 1.0), (-1e9, 0.0)], coupling=1e3)
    c, g = check_hinf([siso(A)], gamma=1e6)
    assert c.status is Status.INCONCLUSIVE and math.isnan(c.margin)
    assert g.status is Status.INCONCLUSIVE


def test_check_hinf_stiff_stable_loop_is_not_failed():
    A = exact_spectrum([(-3.5e-6, 1.0), (-1e9, 0.0), (-2.0, 3.0)], coupling=1e3)
    system = siso(A)
    gamma = 2.0 * hinf_norm(*system).value
    c, _ = check_hinf([system], gamma=gamma)
    assert c.status is Status.PASS


def test_check_hinf_proved_unstable_fails():
    A = exact_spectrum([(+3.5e-6, 1.0), (-1e9, 0.0)], coupling=1e3)
    c, _ = check_hinf([siso(A)], gamma=1e6)
    assert c.status is Status.FAIL and c.margin == -math.inf


@st.composite
def spectra(draw):
    count = draw(st.integers(1, 5))
    blocks = []
    for _ in range(count):
        re = draw(st.floats(-1e3, 1e3).filter(lambda x: abs(x) > 1e-9 or x == 0))
        im = draw(st.sampled_from([0.0, 0.0, 1.0, 1e3, 1e-2]))
        blocks.append((re, im))
    return blocks, draw(st.integers(0, 2**16)), draw(st.sampled_from([0.0, 1.0, 1e2]))


@given(spectra())
def test_stability_verdict_is_never_wrong(case):
    blocks, seed, coupling = case
    A = exact_spectrum(blocks, seed, coupling)
    verdict = stability(A)
    worst = max(a for a, _ in blocks)
    if verdict == "stable":
        assert worst < 0
    elif verdict == "unstable":
        assert worst > 0
    if worst < -1e-6 * max(1.0, np.abs(A).max()) and coupling == 0.0:
        assert verdict == "stable"          # and decisive on well-separated normal-ish spectra


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_lightly_damped_chain_scale_invariance(sign):
    """The verdict is the same after an exact change of units (2^k scaling of the states)."""
    A = exact_spectrum([(sign * 1e-5, 1e5), (-0.3, 2.0)], seed=3)
    scale = 2.0 ** np.arange(-20, 20, 10)
    As = A * scale[None, :] / scale[:, None]
    assert stability(A) == stability(As) == ("stable" if sign < 0 else "unstable")
