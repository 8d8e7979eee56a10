"""Red-team attacks on :func:`proofs_check.hinf.hinf_norm`: adversarial systems whose norm is easy to
get wrong (close resonances of nearly equal height, peaks at 0 and at 1e8 rad/s, a sharp mode with a
tiny residue among many damped ones, Jordan blocks, near-defective pairs, D dominating, MIMO with
crossing singular values, scalings 1e-8..1e8).

Equation numbers refer to the paper in ``../shared/paper/``. The expectation is computed here, not by
the code under test: the norm is referred by an mpmath evaluation (40 digits, float entries taken
exactly) at SLICOT ``AB13DD``'s peak frequency, at the frequencies a test names and on a small mpmath
grid around each, and the returned bracket ``[value, (1 + rtol) value]`` must contain it (``value``
must also be at most the mpmath value at the returned frequency: it is claimed attained there).
Every case was run against the checker when the file was written; none was a hole.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
import scipy.linalg
import slycot
from hypothesis import given, settings
from hypothesis import strategies as st
from test_hinf_accuracy import mp_sigma_max

from proofs_check.hinf import hinf_norm


def _osc(w, z):
    return np.array([[-z * w, w], [-w, -z * w]])


def _ab13dd(A, B, C, D):
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    return slycot.ab13dd("C", "I", "N", "D" if D.any() else "Z", n, m, p, A, np.eye(n), B, C, D)


def _referee(A, B, C, D, frequencies):
    """Largest mpmath sigma_max at the frequencies and at +-1e-7 relative around each."""
    best = mpmath.mpf(float(np.linalg.norm(D, 2)))
    with mpmath.workdps(40):
        for w in frequencies:
            if not math.isfinite(w):
                continue
            for t in (-1e-7, 0.0, 1e-7):
                best = max(best, mp_sigma_max(A, B, C, D, max(w * (1 + t), 0.0)))
    return best


def _assert_certified_bracket(A, B, C, D, extra=()):
    A, B, C, D = (np.atleast_2d(np.asarray(X, float)) for X in (A, B, C, D))
    h = hinf_norm(A, B, C, D)
    assert h.stability == "stable"
    _, w_slicot = _ab13dd(A, B, C, D)
    with mpmath.workdps(40):
        at_h = (mp_sigma_max(A, B, C, D, h.frequency) if math.isfinite(h.frequency)
                else mpmath.mpf(float(np.linalg.norm(D, 2))))
    assert mpmath.mpf(h.value) <= at_h * (1 + mpmath.mpf(10) ** -25), "value above an attained sigma"
    ref = max(at_h, _referee(A, B, C, D, [w_slicot, *extra]))
    if math.isfinite(h.rtol):
        assert ref <= mpmath.mpf(h.value) * (1 + mpmath.mpf(h.rtol)), (
            f"true norm >= {mpmath.nstr(ref, 17)} above the certified bracket "
            f"[{h.value!r}, {h.value * (1 + h.rtol)!r}]")


def _two_modes(w1, w2, zeta, g2, sign):
    A = scipy.linalg.block_diag(_osc(w1, zeta), _osc(w2, zeta))
    B = np.array([[0.0], [w1], [0.0], [g2 * w2]])
    C = np.array([[1.0, 0.0, sign, 0.0]])
    return A, B, C, np.zeros((1, 1))


@pytest.mark.parametrize("w1, w2, zeta, g2", [
    (1.0, 1.0 + 1e-6, 1e-4, 1.0), (1.0, 1.0 + 1e-3, 1e-4, 1.0 + 1e-9),
    (1.0, 1.00001, 1e-7, 1.0), (100.0, 100.001, 1e-5, 1.0000001), (1.0, 1.0003, 1e-4, 1.0)])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_two_close_resonances_of_nearly_equal_height(w1, w2, zeta, g2, sign):
    _assert_certified_bracket(*_two_modes(w1, w2, zeta, g2, sign))


@pytest.mark.parametrize("w, zeta", [(1e8, 1e-3), (1e-8, 1e-3), (1.0, 1e-7), (1e4, 1e-7)])
def test_extreme_frequencies_and_damping(w, zeta):
    _assert_certified_bracket(_osc(w, zeta), [[0.0], [w]], [[1.0, 0.0]], [[0.0]])


def test_peak_at_zero_of_a_slow_pole_and_at_infinity_of_d():
    _assert_certified_bracket([[-1e-8]], [[1.0]], [[1.0]], [[0.0]])
    _assert_certified_bracket([[-1e8]], [[1e8]], [[1.0]], [[0.5]])
    _assert_certified_bracket(_osc(1.0, 0.3), [[0.0], [1e-6]], [[1.0, 0.0]], [[1.0]])
    _assert_certified_bracket(_osc(1.0, 1e-6), [[0.0], [1e-8]], [[1.0, 0.0]], [[1e3]])


def test_jordan_blocks_and_a_near_defective_pair():
    J = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]])
    _assert_certified_bracket(J, [[0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0]], [[0.0]])
    A = np.array([[-1e-3, 1e3, 0, 0], [-1e3, -1e-3, 1, 0], [0, 0, -1e-3, 1e3], [0, 0, -1e3, -1e-3]])
    _assert_certified_bracket(A, [[0.0], [0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])
    A = np.array([[-1e-3, 1, 1e4, 0], [-1, -1e-3, 0, 1e4], [0, 0, -1e-3, 1 + 1e-9],
                  [0, 0, -1 - 1e-9, -1e-3]])
    _assert_certified_bracket(A, [[0.0], [0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])


def test_peak_between_two_modal_frequencies():
    A = scipy.linalg.block_diag(_osc(1.0, 0.5), _osc(3.0, 0.5))
    _assert_certified_bracket(A, [[0.0], [1.0], [0.0], [1.0]], [[1.0, 0.0, -1.0, 0.0]], [[0.0]],
                              extra=np.linspace(0.5, 4.0, 36))


@pytest.mark.parametrize("residue", [1e-6, 2.5e-6, 1e-5])
def test_sharp_mode_with_tiny_residue_among_many_damped_ones(residue):
    """Seven modes: more than the first level's four Newton starts; the sharp one at 2.5 rad/s."""
    A = scipy.linalg.block_diag(*[_osc(w, 1e-2) for w in (1, 2, 3, 4, 5, 6)], _osc(2.5, 1e-8))
    n = A.shape[0]
    B = np.zeros((n, 1))
    B[1::2, 0] = 1.0
    B[-1, 0] = residue
    C = np.zeros((1, n))
    C[0, 0::2] = 1.0
    _assert_certified_bracket(A, B, C, [[0.0]], extra=[2.5])


def test_mimo_crossing_singular_values_and_scalings():
    A = scipy.linalg.block_diag(_osc(1.0, 1e-3), _osc(1.0001, 1e-3))
    B = np.array([[0, 0], [1, 0], [0, 0], [0, 1.0]])
    C = np.array([[1, 0, 0, 0], [0, 0, 1.0, 0]])
    _assert_certified_bracket(A, B, C, np.zeros((2, 2)))
    _assert_certified_bracket(A, B, C, np.array([[0, 400.0], [400.0, 0]]))
    _assert_certified_bracket(_osc(1e-4, 1e-6), [[0.0], [1e-8]], [[1e8, 0.0]], [[0.0]])


def test_a_lightly_damped_chain_on_the_structured_path():
    """20 states: the Hamiltonian eigenvalues come from MB03XD (order >= 16)."""
    q = 10
    K = 100.0 * (np.diag(2 * np.ones(q)) - np.diag(np.ones(q - 1), 1) - np.diag(np.ones(q - 1), -1))
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-K, -1e-5 * K]])
    B = np.zeros((2 * q, 1))
    B[-1] = 1.0
    C = np.zeros((1, 2 * q))
    C[0, 0] = 1.0
    _assert_certified_bracket(A, B, C, [[0.0]])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["similar", "ill", "weak", "close"]))
def test_random_lightly_damped_families(seed, kind):
    rng = np.random.default_rng(seed)
    q = int(rng.integers(1, 4))
    ws = (1 + rng.uniform(0, 1e-3, q)) if kind == "close" else 10 ** rng.uniform(-3, 4, q)
    A = scipy.linalg.block_diag(*[_osc(w, 10 ** rng.uniform(-7, -1)) for w in ws])
    n = A.shape[0]
    T = np.eye(n) + rng.standard_normal((n, n)) * 10 ** rng.uniform(-3, 0)
    if kind == "ill":
        T[:, 0] = T[:, 1] + 1e-6 * rng.standard_normal(n)
    A = T @ A @ np.linalg.inv(T)
    m, p = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    B = rng.standard_normal((n, m)) * 10 ** rng.uniform(-4, 4)
    if kind == "weak":
        B[0] *= 1e-7
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * (10 ** rng.uniform(-3, 3) if rng.random() < 0.5 else 0.0)
    h = hinf_norm(A, B, C, D)
    if h.stability != "stable":
        return                       # undecided/unstable: nothing certified, nothing to refute
    _assert_certified_bracket(A, B, C, D)
