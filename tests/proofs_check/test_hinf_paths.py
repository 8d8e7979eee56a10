"""The fast paths of proofs_check.hinf (ISSUE 14) give the same certified answers as the plain ones.

The structured Hamiltonian eigenvalues (SLICOT ``MB03XD`` through :mod:`proofs_check._hinf_symplectic`)
against numpy's dense eigenvalues; the norm with the structured path forced on the mpmath-refereed
systems of ``test_hinf_accuracy`` and forced off on large ones (against AB13DD); and the warm start
(``hint``, the previous grid point's frequency): a deliberately bad hint cannot make the bracket wrong.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import slycot
from test_hinf_accuracy import (
    assert_bracket,
    closed_form_peak,
    mass_chain,
    modal_system,
    reference_norm,
    second_order,
)

import proofs_check._hinf_hamiltonian as hamiltonian
import proofs_check._hinf_symplectic as symplectic
import proofs_check.hinf as hinf
from proofs_check._hinf_bracket import _prepare


def ab13dd(A, B, C, D):
    n = A.shape[0]
    return slycot.ab13dd("C", "I", "N", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B, C, D,
                         tol=1e-10)[0]


def random_stable(n, io, seed, feedthrough=False):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A -= (np.linalg.eigvals(A).real.max() + rng.uniform(0.05, 1.0)) * np.eye(n)
    D = rng.normal(size=(io, io)) if feedthrough else np.zeros((io, io))
    return A, rng.normal(size=(n, io)), rng.normal(size=(io, n)), D


def assert_contains(h, ref, rtol=1e-9):
    """``value <= ref <= (1 + rtol) value`` up to AB13DD's own tolerance (1e-10 requested)."""
    assert h.stable and h.rtol <= rtol * (1 + 1e-6)
    assert h.value <= ref * (1 + 1e-9) and ref <= h.value * (1 + h.rtol) * (1 + 1e-9)


@pytest.mark.parametrize("n", [1, 4, 30])
@pytest.mark.parametrize("seed", [0, 1])
def test_structured_eigenvalues_are_numpys(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    G, Q = (X @ X.T for X in rng.normal(size=(2, n, n)))
    Hm = np.block([[A, G], [-Q, -A.T]])
    lam, norm1 = symplectic.hamiltonian_eigenvalues(A, G, -Q)
    every = np.concatenate([lam, -lam, lam.conj(), -lam.conj()])
    reference = np.linalg.eigvals(Hm)
    tol = 1e-9 * np.linalg.norm(Hm, 1)
    assert all(np.min(np.abs(every - z)) <= tol for z in reference)
    assert all(np.min(np.abs(reference - z)) <= tol for z in every)
    assert norm1 == pytest.approx(np.linalg.norm(Hm, 1), rel=1e-14)


def test_unavailable_routine_falls_back_to_dense_eigenvalues(monkeypatch):
    A, B, C, D = (np.asarray(X) for X in random_stable(30, 2, 3))
    dense = hamiltonian._level_crossings(*_prepare(A, B, C, D)[:4], 1.0, structured=False)
    monkeypatch.setattr(symplectic, "_ROUTINE", [None])
    assert symplectic.hamiltonian_eigenvalues(A, B @ B.T, -C.T @ C) is None
    fallback = hamiltonian._level_crossings(*_prepare(A, B, C, D)[:4], 1.0, structured=True)
    np.testing.assert_array_equal(dense, fallback)


def _merged(w, rtol=1e-7):
    """Candidates closer than ``rtol`` merged (the dense path reports a near-axis pair twice)."""
    out: list[float] = []
    for x in np.sort(w):
        if not out or x > out[-1] * (1 + rtol) + 1e-300:
            out.append(float(x))
    return np.array(out)


@pytest.mark.parametrize("system", [random_stable(30, 1, 0), random_stable(40, 4, 1, True),
                                    mass_chain(15, 1e-3, 1.0, inputs=(0, 7), outputs=(3, -1))])
@pytest.mark.parametrize("fraction", [0.5, 0.9, 0.999, 1.0001])
def test_both_eigenvalue_paths_give_the_same_crossings(system, fraction):
    As, Bs, Cs, D, _ = _prepare(*system)
    gamma = fraction * ab13dd(*system)
    if np.linalg.norm(D, 2) >= gamma:
        return
    dense = hamiltonian._level_crossings(As, Bs, Cs, D, gamma, structured=False)
    fast = hamiltonian._level_crossings(As, Bs, Cs, D, gamma, structured=True)
    np.testing.assert_allclose(_merged(dense), _merged(fast), rtol=1e-7)


@pytest.mark.parametrize("case", ["stiff", "mimo-chain", "four-by-four", "modal-1011", "modal-3",
                                  "modal-17", "narrow"])
def test_structured_path_on_the_mpmath_refereed_systems(monkeypatch, case):
    """Every system of ``test_hinf_accuracy`` that stressed the level test, structured path forced."""
    monkeypatch.setattr(hamiltonian, "_STRUCTURED_MIN_N", 1)
    limit, brackets = 1.001e-9, ()
    if case == "stiff":
        data = json.loads((Path(__file__).parent / "data" / "stiff_loop.json").read_text())
        A, B, C, D = (np.array(data[k]) for k in "ABCD")
        brackets = ((0.7300, 0.7312),)
    elif case == "mimo-chain":
        A, B, C, D = mass_chain(4, 1e-7, 30.0, inputs=(0, -1), outputs=(0, -1))
        limit = 1e-6
    elif case == "four-by-four":
        A, B, C, D = mass_chain(4, 1e-4, 1.0, inputs=(0, 1, 2, 3), outputs=(0, 1, 2, 3))
    elif case == "narrow":
        A, B, C, D = second_order(1e5, 1e-13, 2.5, True)
        h = hinf.hinf_norm(A, B, C, D)
        assert_bracket(h, closed_form_peak(A, B, C), 1e-2)
        return
    else:
        A, B, C, D = modal_system(int(case.split("-")[1]))
    assert_bracket(hinf.hinf_norm(A, B, C, D), reference_norm(A, B, C, D, brackets), limit)


@pytest.mark.parametrize("system", [random_stable(30, 1, 4), random_stable(50, 4, 5, True),
                                    mass_chain(20, 1e-4, 1.0), mass_chain(13, 1e-3, 5.0, (0, 5), (2, 9))])
def test_dense_and_structured_paths_certify_the_same_norm(monkeypatch, system):
    fast = hinf.hinf_norm(*system)
    monkeypatch.setattr(symplectic, "_ROUTINE", [None])
    dense = hinf.hinf_norm(*system)
    ref = ab13dd(*system)
    assert_contains(fast, ref)
    assert_contains(dense, ref)
    assert fast.value == pytest.approx(dense.value, rel=1e-9)


def test_a_singular_direct_evaluation_stops_the_polish():
    """At a pole on the axis the direct LU fails: the polish keeps its start and does not crash."""
    from proofs_check._hinf_evaluator import _Evaluator
    from proofs_check._hinf_modal import _Modal
    from proofs_check._hinf_peaks import _polished_bound

    A = np.array([[0.0, 1.0], [0.0, -1.0]])      # eigenvalues 0 and -1: j 0 I - A is singular
    ev = _Evaluator(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)), _Modal(A))
    assert all(math.isnan(x) for x in ev.direct(0.0))
    low, s, rel, w = _polished_bound(ev, 0.0, 1e-10)
    assert w == 0.0 and low == 0.0 and not rel < 1.0


BAD_HINTS = [0.0, 1e-9, 1e9, -3.0, math.inf, math.nan, 0.4321]


@pytest.mark.parametrize("hint", BAD_HINTS)
@pytest.mark.parametrize("system", [mass_chain(5, 1e-3, 1.0), random_stable(12, 4, 6),
                                    random_stable(30, 1, 7, True)])
def test_a_bad_hint_still_gives_the_certified_norm(system, hint):
    h = hinf._hinf_norm(*system, rtol=1e-9, hint=hint)
    assert_contains(h, ab13dd(*system))
    assert h.frequency >= 0


def test_a_hint_at_a_lower_sharper_peak_is_not_taken_for_the_norm():
    """Two modes: the hint sits on the lower one (a local maximum); the bracket is the global one."""
    A, B, C, D = modal_system(1011)
    lam = np.linalg.eigvals(A)
    peaks = [float(hinf.sigma_max(A, B, C, D, [w])[0]) for w in lam.imag[lam.imag > 0]]
    lower = float(lam.imag[lam.imag > 0][int(np.argmin(peaks))])
    h = hinf._hinf_norm(A, B, C, D, rtol=1e-9, hint=lower)
    assert_bracket(h, reference_norm(A, B, C, D), 1e-9)


def test_many_norms_with_unrelated_neighbours():
    """``hinf_norm_many`` passes each frequency on as the next hint, also when it is no help (mpmath
    referee: AB13DD comes out 1e-6 low on the second system, a chain scaled to w ~ 500)."""
    systems = [mass_chain(5, 1e-3, 1.0), mass_chain(5, 1e-3, 1e3), random_stable(8, 4, 8),
               mass_chain(3, 1e-5, 1e-2), random_stable(10, 1, 9, True)]
    for h, system in zip(hinf.hinf_norm_many(systems), systems, strict=True):
        assert_bracket(h, reference_norm(*system), 1e-9)


def test_structured_eigenvalues_from_concurrent_threads():
    """ctypes releases the GIL during MB03XD: threads must not share its workspace."""
    from concurrent.futures import ThreadPoolExecutor

    systems = [random_stable(40, 2, seed) for seed in range(6)]
    blocks = [(A, B @ B.T, -C.T @ C) for A, B, C, _ in systems]
    alone = [symplectic.hamiltonian_eigenvalues(*b)[0] for b in blocks]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(lambda b: symplectic.hamiltonian_eigenvalues(*b)[0], blocks * 4))
    for k, lam in enumerate(together):
        np.testing.assert_array_equal(lam, alone[k % len(blocks)])


@pytest.mark.parametrize("offset", [0.0, 0.002, 0.01, 0.05, -0.01, -0.002])
def test_a_first_level_beside_the_peak_is_not_taken_for_the_norm(monkeypatch, offset):
    """The level test lets the peak frequency w stand for the interval whose middle half holds it.
    A first level ``offset`` half-widths beside the true peak (its own honest bound) puts w off the
    middle of its pair of crossings: the midpoint is evaluated, exceeds the level, and the iteration
    goes on to the true peak. At the peak itself (offset 0) the shortcut closes in one level test."""
    from proofs_check import _hinf_peaks

    A, B, C, D = second_order(3.0, 1e-4, 2.0, True)
    half = 3e-4                                      # zeta w: the resonance's half-width
    peak_w = 3.0 * math.sqrt(1 - 2e-8)               # the frequency of the peak, to 1e-16
    calls = []

    from proofs_check._hinf_bracket import _normalized
    f = _normalized(A, B, C, D)[0]      # the bracket works on s = 2^f s' (an exact frequency scaling)

    def beside(ev, want=0.0, hint=math.nan):
        w = math.ldexp(peak_w + offset * half, -f)
        low, s, rel = _hinf_peaks._lower_bound(ev, w, want)
        calls.append(w)
        return low, s, w, rel

    monkeypatch.setattr(hinf, "_first_level", beside)
    h = hinf._hinf_norm(A, B, C, D, rtol=1e-9)
    assert calls, "the replaced first level was not used"
    assert_bracket(h, closed_form_peak(A, B, C), 1e-9)
    if offset == 0.0:
        assert h.iterations == 1
    else:   # sigma_max at w is below the peak by about offset^2 / 2: far more than rtol
        assert abs(h.frequency - peak_w) < abs(offset) * half
