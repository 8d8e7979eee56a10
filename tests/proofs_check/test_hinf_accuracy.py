"""proofs_check.hinf.hinf_norm against high-precision references on lightly damped systems.

The references are computed here, independently of the code under test: :math:`\\bar\\sigma(G(j\\omega))`
of the float matrices evaluated exactly as given in mpmath (40 digits), the peak located on a fine float
grid around every mode (numpy eigenvalues) and refined by golden-section search in mpmath; for SISO
second-order sections the peak has a closed form in the (exact) float entries. Each test asserts the
bracket ``value <= true norm <= (1 + rtol) value`` of :class:`~proofs_check.hinf.HinfNorm` and bounds the
achieved ``rtol`` (ISSUE 10, item 8: a lightly damped system came out 0.44 % low against rtol 1e-9).
"""

from __future__ import annotations

import json
from pathlib import Path

import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from strategies import SEEDS

from proofs_check.hinf import hinf_norm

DIGITS = 40
EPS = np.finfo(float).eps


def mp_sigma_max(A, B, C, D, w) -> mpmath.mpf:
    """Largest singular value of ``D + C (j w I - A)^{-1} B`` in mpmath (float entries taken exactly)."""
    n = A.shape[0]
    M = mpmath.matrix(n, n)
    for i in range(n):
        for j in range(n):
            M[i, j] = -mpmath.mpf(float(A[i, j]))
        M[i, i] += mpmath.mpc(0, w)
    X = mpmath.matrix(n, B.shape[1])
    for k in range(B.shape[1]):          # mpmath's lu_solve takes one right-hand side at a time
        x = mpmath.lu_solve(M, mpmath.matrix(B[:, k].tolist()))
        for i in range(n):
            X[i, k] = x[i]
    G = mpmath.matrix(C.tolist()) * X + mpmath.matrix(D.tolist())
    if G.rows == 1 or G.cols == 1:
        return mpmath.sqrt(mpmath.fsum(abs(G[i, j]) ** 2 for i in range(G.rows) for j in range(G.cols)))
    gram = G.H * G
    return mpmath.sqrt(max(mpmath.re(e) for e in mpmath.eighe(gram, eigvals_only=True)))


def mp_golden(A, B, C, D, lo, hi, iterations=90) -> mpmath.mpf:
    """Maximum of :func:`mp_sigma_max` on ``[lo, hi]`` (golden section; the bracket is unimodal)."""
    g = (mpmath.sqrt(5) - 1) / 2
    a, b = mpmath.mpf(lo), mpmath.mpf(hi)
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = mp_sigma_max(A, B, C, D, c), mp_sigma_max(A, B, C, D, d)
    for _ in range(iterations):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = mp_sigma_max(A, B, C, D, c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = mp_sigma_max(A, B, C, D, d)
    return max(fc, fd)


def _float_sigma(A, B, C, D, w):
    """Float sigma_max on a grid (balanced, direct solves) -- only to place the mpmath brackets."""
    _, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    As, Bs, Cs = A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]
    M = 1j * w[:, None, None] * np.eye(A.shape[0]) - As[None]
    G = D[None] + Cs @ np.linalg.solve(M, np.broadcast_to(Bs.astype(complex), (w.size,) + Bs.shape))
    return np.linalg.svd(G, compute_uv=False)[:, 0]


def reference_norm(A, B, C, D, brackets=()) -> mpmath.mpf:
    """Peak of sigma_max over the modes (a fine float grid of +-40 half-widths around each
    ``Im lambda``, the best two points refined in mpmath), ``w = 0``, ``infinity`` and ``brackets``."""
    with mpmath.workdps(DIGITS):
        lam = np.linalg.eigvals(A)
        found = [mp_sigma_max(A, B, C, D, 0), mpmath.mpf(float(np.linalg.norm(D, 2)))]
        candidates = []
        for mode in lam[lam.imag > 0]:
            half = abs(mode.real)
            grid = np.linspace(mode.imag - 40 * half, mode.imag + 40 * half, 801)
            s = _float_sigma(A, B, C, D, grid)
            k = int(np.argmax(s))
            candidates.append((s[k], grid[max(k - 3, 0)], grid[min(k + 3, grid.size - 1)]))
        candidates.sort(reverse=True)
        for _, lo, hi in candidates[:2]:
            found.append(mp_golden(A, B, C, D, lo, hi))
        for lo, hi in brackets:
            found.append(mp_golden(A, B, C, D, lo, hi))
        return max(found)


def assert_bracket(h, ref, rtol_limit):
    """``value <= ref <= (1 + rtol) value`` with the achieved ``rtol`` at most ``rtol_limit``."""
    assert h.stability == "stable" and h.stable
    value = mpmath.mpf(h.value)
    assert value <= ref * (1 + mpmath.mpf(10) ** -25), f"value {h.value} above the norm {ref}"
    assert ref <= value * (1 + mpmath.mpf(h.rtol)), (
        f"norm {mpmath.nstr(ref, 15)} above the bracket [{h.value}, {h.value * (1 + h.rtol)}]")
    assert h.rtol <= rtol_limit


def second_order(w, zeta, gain, balanced):
    """``gain w^2 / (s^2 + 2 zeta w s + w^2)``, in companion form or scaled to ``[[0, w], [-w, .]]``."""
    if balanced:
        A = np.array([[0.0, w], [-w, -2 * zeta * w]])
        B = np.array([[0.0], [gain * w]])
    else:
        A = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
        B = np.array([[0.0], [gain * w * w]])
    return A, B, np.array([[1.0, 0.0]]), np.zeros((1, 1))


def closed_form_peak(A, B, C) -> mpmath.mpf:
    """Peak of ``c / (s^2 + b s + a)`` from the exact float entries (``x = a - b^2/2`` minimizes
    ``(a - x)^2 + b^2 x``): ``c / (b sqrt(a - b^2 / 4))``."""
    with mpmath.workdps(DIGITS):
        a = -mpmath.mpf(float(A[1, 0])) * mpmath.mpf(float(A[0, 1]))
        b = -mpmath.mpf(float(A[1, 1]))
        c = mpmath.mpf(float(B[1, 0])) * mpmath.mpf(float(A[0, 1])) * mpmath.mpf(float(C[0, 0]))
        return c / (b * mpmath.sqrt(a - b * b / 4))


def rtol_limit(zeta):
    """What the checker must achieve: the requested 1e-9 while the floating-point evaluation error of
    a resonance peak (about eps / zeta) allows it, and within a modest factor of that error beyond."""
    return max(1e-9, 20 * EPS / zeta)


@pytest.mark.parametrize("balanced", [False, True])
@pytest.mark.parametrize("zeta", [1e-2, 1e-4, 1e-7])
@pytest.mark.parametrize("w", [1.0, 1e3, 1e5])
def test_second_order_section_closed_form(w, zeta, balanced):
    A, B, C, D = second_order(w, zeta, 2.5, balanced)
    h = hinf_norm(A, B, C, D)
    assert_bracket(h, closed_form_peak(A, B, C), rtol_limit(zeta))
    assert h.frequency == pytest.approx(w * np.sqrt(1 - 2 * zeta**2), rel=1e-6)


def mass_chain(q, zeta, scale, inputs=(0,), outputs=(-1,)):
    """``q`` unit masses and springs with modal damping ``zeta``; time scaled so that the natural
    frequencies are ``scale`` times those of the unit chain (companion-like, unbalanced form)."""
    K = 2 * np.eye(q) - np.eye(q, k=1) - np.eye(q, k=-1)
    w2, V = np.linalg.eigh(K)
    Dm = V @ np.diag(2 * zeta * np.sqrt(w2)) @ V.T
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-scale**2 * K, -scale * Dm]])
    B = np.zeros((2 * q, len(inputs)))
    for k, i in enumerate(inputs):
        B[q + i % q, k] = scale**2
    C = np.zeros((len(outputs), 2 * q))
    for k, i in enumerate(outputs):
        C[k, i % q] = 1.0
    return A, B, C, np.zeros((len(outputs), len(inputs)))


@pytest.mark.parametrize("scale", [1.0, 1e5])
@pytest.mark.parametrize("zeta", [1e-4, 1e-7])
@pytest.mark.parametrize("q", [2, 3, 5])
def test_siso_mass_chain_against_mpmath(q, zeta, scale):
    A, B, C, D = mass_chain(q, zeta, scale)
    assert_bracket(hinf_norm(A, B, C, D), reference_norm(A, B, C, D), rtol_limit(zeta))


@pytest.mark.parametrize("zeta", [1e-3, 1e-5, 1e-7])
@pytest.mark.parametrize("q", [2, 4])
def test_mimo_mass_chain_against_mpmath(q, zeta):
    A, B, C, D = mass_chain(q, zeta, 30.0, inputs=(0, -1), outputs=(0, -1))
    assert_bracket(hinf_norm(A, B, C, D), reference_norm(A, B, C, D), rtol_limit(zeta))


def test_four_by_four_chain_against_mpmath():
    A, B, C, D = mass_chain(4, 1e-4, 1.0, inputs=(0, 1, 2, 3), outputs=(0, 1, 2, 3))
    assert_bracket(hinf_norm(A, B, C, D), reference_norm(A, B, C, D), rtol_limit(1e-4))


def test_stiff_closed_loop_against_mpmath():
    """Regression: ||H|| ~ 7e9 puts the Hamiltonian crossings off, and the midpoint between them
    missed a sharp peak (the norm came out 2.3e-6 too low; the hinf-grid check caught it). The peak is
    near w = 0.7306; slycot's AB13DD comes out low on this system too."""
    data = json.loads((Path(__file__).parent / "data" / "stiff_loop.json").read_text())
    A, B, C, D = (np.array(data[k]) for k in "ABCD")
    ref = reference_norm(A, B, C, D, brackets=[(0.7300, 0.7312)])
    h = hinf_norm(A, B, C, D)
    assert_bracket(h, ref, 1.001e-9)
    assert h.frequency == pytest.approx(0.73063, abs=1e-4)


@pytest.mark.parametrize("balanced", [False, True])
@pytest.mark.parametrize("zeta", [1e-11, 1e-13, 1e-14])
def test_peaks_narrower_than_double_resolution_widen_the_bracket_honestly(zeta, balanced):
    """At w = 1e5 and zeta = 1e-13 the resonance is a few thousand doubles wide: sigma_max at the
    best double can sit 1e-6 below the supremum over real w. The bracket must then say so (a wider
    rtol), never claim 1e-9; an earlier version did."""
    A, B, C, D = second_order(1e5, zeta, 2.5, balanced)
    h = hinf_norm(A, B, C, D)
    ref = closed_form_peak(A, B, C)
    assert h.stability == "stable"
    assert mpmath.mpf(h.value) <= ref <= mpmath.mpf(h.value) * (1 + mpmath.mpf(h.rtol))
    assert h.rtol < 1e-2


def modal_system(seed):
    """1--3 modes, w log-uniform in [1e-2, 1e5], zeta log-uniform in [1e-7, 0.3], a random
    orthogonal change of basis, 1--2 inputs and outputs, sometimes a feedthrough."""
    rng = np.random.default_rng(seed)
    q = int(rng.integers(1, 4))
    blocks = []
    for _ in range(q):
        w, zeta = 10 ** rng.uniform(-2, 5), 10 ** rng.uniform(-7, np.log10(0.3))
        blocks.append(np.array([[-zeta * w, w * np.sqrt(1 - zeta**2)],
                                [-w * np.sqrt(1 - zeta**2), -zeta * w]]))
    A = scipy.linalg.block_diag(*blocks)
    Q, _ = np.linalg.qr(rng.normal(size=A.shape))
    m, p = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    scale = np.abs(np.diag(A)).max()                  # keep the gains of comparable size
    B = rng.normal(size=(2 * q, m)) * np.sqrt(scale)
    C = rng.normal(size=(p, 2 * q)) * np.sqrt(scale)
    D = rng.normal(size=(p, m)) * rng.integers(0, 2)
    return Q @ A @ Q.T, Q @ B, C @ Q.T, D


@settings(max_examples=25, deadline=None)
@given(SEEDS)
def test_random_lightly_damped_modal_systems_against_mpmath(seed):
    A, B, C, D = modal_system(seed)
    # The peak of the least damped mode is known to about eps ||A|| / |Re lambda| in double precision
    # (eps / zeta without stiffness; much more when the modes span seven decades).
    condition = np.linalg.norm(A, 2) / np.abs(np.linalg.eigvals(A).real).min()
    h = hinf_norm(A, B, C, D)
    assert_bracket(h, reference_norm(A, B, C, D), max(1e-9, 20 * EPS * condition))


def test_feedthrough_shifts_a_sharp_peak_off_the_mode():
    """Regression (seed 1011 of the property test): with D = -2.5 the peak of |D + R/(jw - lambda)|
    is 6e-7 wide and 1.2e-4 off Im lambda; Newton stopped short, and the level test then certified
    a value 4.5e-7 too low because the two near-axis eigenvalues sat next to that point."""
    A, B, C, D = modal_system(1011)
    assert_bracket(hinf_norm(A, B, C, D), reference_norm(A, B, C, D), 1e-9)


@pytest.mark.parametrize("seed", [1011, 3, 17])
def test_level_test_recovers_from_a_poor_first_level(monkeypatch, seed):
    """The certificate must not rest on the first value: start from sigma_max at the first modal
    frequency (off the peak) and the Hamiltonian iteration still has to close the bracket."""
    import proofs_check.hinf as mod

    def poor(ev, want=0.0, hint=None):
        w = float(np.abs(ev.lam.imag).max()) * (1 + 1e-3)
        low, s, rel = mod._lower_bound(ev, w)
        return low, s, w, rel

    monkeypatch.setattr(mod, "_first_level", poor)
    A, B, C, D = modal_system(seed)
    assert_bracket(mod.hinf_norm(A, B, C, D), reference_norm(A, B, C, D), 1e-9)
