"""Tests of proofs_check.hinf against slycot AB13DD and closed forms (Theorem 1 of the paper)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import slycot
from hypothesis import given
from hypothesis import strategies as st
from strategies import SEEDS, mechanical_plants

from proofs_check._check import Status
from proofs_check.hinf import (
    check_hinf,
    frequency_response,
    hinf_norm,
    hinf_norm_grid,
    sigma_max,
)


def ab13dd(A, B, C, D):
    n = A.shape[0]
    return slycot.ab13dd("C", "I", "N", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B, C, D)[0]


def random_stable(seed):
    rng = np.random.default_rng(seed)
    n, p, ny = int(rng.integers(1, 21)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    A = rng.normal(size=(n, n))
    A -= (np.linalg.eigvals(A).real.max() + rng.uniform(0.01, 1.0)) * np.eye(n)
    D = rng.normal(size=(ny, p)) * rng.integers(0, 2)
    return A, rng.normal(size=(n, p)), rng.normal(size=(ny, n)), D


def chain(q, zeta):
    """Undamped-ish unit spring--mass chain with modal damping ratio ``zeta`` (force at mass 1)."""
    K = 2 * np.eye(q) - np.eye(q, k=1) - np.eye(q, k=-1)
    w2, V = np.linalg.eigh(K)
    Dm = V @ np.diag(2 * zeta * np.sqrt(w2)) @ V.T
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-K, -Dm]])
    B = np.zeros((2 * q, 1))
    B[q] = 1.0
    C = np.zeros((1, 2 * q))
    C[0, q - 1] = 1.0
    return A, B, C, np.zeros((1, 1))


@given(SEEDS)
def test_exact_matches_ab13dd_on_random_stable_systems(seed):
    A, B, C, D = random_stable(seed)
    h, ref = hinf_norm(A, B, C, D), ab13dd(A, B, C, D)
    assert h.stable and abs(h.value - ref) <= 1e-6 * ref


@pytest.mark.parametrize("q", [1, 2, 5, 10])
@pytest.mark.parametrize("zeta", [1e-4, 1e-2])
def test_exact_matches_ab13dd_on_lightly_damped_chains(q, zeta):
    A, B, C, D = chain(q, zeta)
    assert hinf_norm(A, B, C, D).value == pytest.approx(ab13dd(A, B, C, D), rel=1e-6)


@given(mechanical_plants(q_max=4))
def test_exact_matches_ab13dd_on_damped_mechanical_plants(plant):
    A, B = plant["A"], plant["B"]
    if np.linalg.eigvals(A).real.max() > -1e-6:
        return  # undamped or rigid draws have an infinite norm; covered by test_unstable_is_inf
    C = np.eye(A.shape[0])[: plant["q"]]
    D = np.zeros((plant["q"], plant["m"]))
    assert hinf_norm(A, B, C, D).value == pytest.approx(ab13dd(A, B, C, D), rel=1e-6)


@pytest.mark.parametrize("a", [0.01, 1.0, 250.0])
def test_first_order_closed_form(a):
    h = hinf_norm([[-a]], [[1.0]], [[1.0]], [[0.0]])
    assert h.value == pytest.approx(1 / a, rel=1e-9) and h.frequency == 0.0


@pytest.mark.parametrize("zeta", [1e-4, 0.05, 0.3])
def test_second_order_resonance_closed_form(zeta):
    wn, k = 3.0, 2.5
    A = np.array([[0, 1], [-wn**2, -2 * zeta * wn]])
    h = hinf_norm(A, [[0.0], [k * wn**2]], [[1.0, 0.0]], [[0.0]])
    assert h.value == pytest.approx(k / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-8)
    assert h.frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-4)


@given(SEEDS)
def test_grid_is_a_lower_bound_of_exact(seed):
    A, B, C, D = random_stable(seed)
    h, g = hinf_norm(A, B, C, D), hinf_norm_grid(A, B, C, D)
    assert g.value <= h.value * (1 + h.rtol)
    assert g.value == pytest.approx(h.value, rel=1e-3)   # and not a useless one


def test_unstable_is_inf():
    for method in (hinf_norm, hinf_norm_grid):
        h = method([[0.5, 0.0], [0.0, -1.0]], np.ones((2, 1)), np.ones((1, 2)), [[0.0]])
        assert h.value == math.inf and not h.stable
    assert not hinf_norm(chain(2, 0.0)[0], *chain(2, 0.0)[1:]).stable   # poles on the axis


def test_d_only_and_empty_systems():
    D = np.array([[1.0, 2.0], [3.0, 4.0]])
    h = hinf_norm(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D)
    assert h.value == pytest.approx(np.linalg.svd(D, compute_uv=False)[0])
    assert hinf_norm(-np.eye(3), np.zeros((3, 0)), np.ones((1, 3)), np.zeros((1, 0))).value == 0
    assert hinf_norm(-np.eye(3), np.ones((3, 1)), np.zeros((0, 3)), np.zeros((0, 1))).value == 0


def test_peak_at_infinity_with_feedthrough():
    # G(s) = 5 - 1/(s+1): |G(jw)| increases from 4 to 5 as w -> inf.
    h = hinf_norm([[-1.0]], [[1.0]], [[-1.0]], [[5.0]])
    assert h.value == pytest.approx(5.0, rel=1e-8) and h.value <= 5.0 * (1 + 1e-12)


def test_frequency_response_matches_direct_solve():
    A, B, C, D = random_stable(3)
    w = np.array([0.0, 0.1, 3.0, 1e3])
    G = frequency_response(A, B, C, D, w)
    direct = [D + C @ np.linalg.solve(1j * x * np.eye(len(A)) - A, B) for x in w]
    np.testing.assert_allclose(G, direct, rtol=1e-10, atol=1e-12)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12), p=st.integers(1, 3),
       count=st.sampled_from([1, 3, 24, 25, 130]), tiny_chunks=st.booleans())
def test_frequency_response_paths_match_a_solve_per_frequency(seed, n, p, count, tiny_chunks):
    """Few frequencies (one batched LU) and many (the Hessenberg elimination, its row swaps and its
    chunks) give numpy's dense solve at every frequency; the diagonal is made small against the
    subdiagonal so that rows are swapped at some frequencies and not at others."""
    import proofs_check._hinf_response as response

    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-2, 2, (n, 1))
    A[np.diag_indices(n)] *= 1e-3
    B, C, D = rng.standard_normal((n, p)), rng.standard_normal((2, n)), rng.standard_normal((2, p))
    w = np.sort(np.abs(rng.standard_normal(count)) * 10.0 ** rng.uniform(-2, 2, count))
    with pytest.MonkeyPatch.context() as patch:
        if tiny_chunks:
            patch.setattr(response, "_CHUNK_ENTRIES", 3 * n * n)
        G = frequency_response(A, B, C, D, w)
    for k, x in enumerate(w):
        M = 1j * x * np.eye(n) - A
        if np.linalg.cond(M) > 1e5:
            continue
        direct = D + C @ np.linalg.solve(M, B)
        np.testing.assert_allclose(G[k], direct, rtol=1e-7, atol=1e-9 * np.abs(direct).max())
    s = sigma_max(A, B, C, D, np.append(w, np.inf))
    assert s[-1] == pytest.approx(np.linalg.norm(D, 2), rel=1e-12)
    np.testing.assert_allclose(s[:-1], np.linalg.svd(G, compute_uv=False)[:, 0], rtol=1e-12)


def test_check_hinf_passes_and_fails():
    loops = [chain(3, 0.05), random_stable(5)]
    norms = [ab13dd(*s) for s in loops]
    passing = check_hinf(loops, gamma=1.01 * max(norms))
    assert [c.id for c in passing] == ["hinf.v1", "hinf-grid.v1", "hinf.v2", "hinf-grid.v2"]
    assert all(c.status is Status.PASS for c in passing)
    failing = check_hinf(loops, gamma=0.99 * max(norms))
    worst = int(np.argmax(norms)) + 1
    assert next(c for c in failing if c.id == f"hinf.v{worst}").status is Status.FAIL
    assert check_hinf(loops, gamma=None) == []


def test_check_hinf_fails_on_unstable_loop():
    (c, g) = check_hinf([([[1.0]], [[1.0]], [[1.0]], [[0.0]])], gamma=10.0)
    assert c.status is Status.FAIL and c.margin == -math.inf


def test_hinf_grid_check_fails_when_exact_underestimates(monkeypatch):
    import proofs_check.hinf as mod

    real = mod.hinf_norm

    def underestimating(*args, **kwargs):
        h = real(*args, **kwargs)
        return dataclasses.replace(h, value=0.5 * h.value)

    monkeypatch.setattr(mod, "hinf_norm", underestimating)
    checks = mod.check_hinf([chain(2, 0.05)], gamma=1e3)
    assert checks[1].id == "hinf-grid.v1" and checks[1].status is Status.FAIL


@given(st.floats(1e-3, 1e3))
def test_value_is_a_lower_bound_within_rtol(a):
    h = hinf_norm([[-a]], [[1.0]], [[1.0]], [[0.0]], rtol=1e-6)
    assert 1 / a / (1 + 1e-6) <= h.value <= 1 / a * (1 + 1e-12)


def test_hinf_norm_many_matches_one_by_one():
    from proofs_check.hinf import hinf_norm_many

    base = chain(4, 1e-3)
    grid = [(base[0] * (1 + 0.01 * k), *base[1:]) for k in range(5)] + [random_stable(7)]
    many = hinf_norm_many(grid)
    assert len(many) == len(grid)
    for h, system in zip(many, grid, strict=True):
        ref = ab13dd(*system)
        assert h.stable and h.value <= ref * (1 + 1e-9) and ref <= h.value * (1 + h.rtol) * (1 + 1e-9)
