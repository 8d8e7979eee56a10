"""The sample points of the box and of the simplex (:mod:`proofs_check.grids`): sampled evidence, whose
coverage is the one thing that makes it worth computing.

Equation numbers refer to the paper in ``../shared/paper/`` (the simplex of Eq. (4)). The expectations
are computed here from their definitions: the corners of a box by ``itertools.product``, the
stratification of a digit-scrambled radical inverse by counting the points per interval, the primes
by trial division written out again.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from proofs_check.grids import box_samples, scrambled_halton, simplex_grid

_PRIMES = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29]


@settings(max_examples=40, deadline=None)
@given(phi=st.integers(1, 6), count=st.integers(1, 300), seed=st.integers(0, 2**31))
def test_halton_in_the_cube_and_stratified(phi, count, seed):
    x = scrambled_halton(phi, count, seed)
    assert x.shape == (count, phi)
    assert np.all((x >= 0.0) & (x < 1.0))
    for d in range(phi):
        b, k = _PRIMES[d], 1
        while b ** (k + 1) <= count:
            k += 1
        if b**k > count:
            continue
        # the first b^k points: exactly one in each interval [i / b^k, (i + 1) / b^k)
        cells = np.floor(x[: b**k, d] * b**k).astype(int)
        assert sorted(cells.tolist()) == list(range(b**k))


def test_halton_is_deterministic_and_seeded():
    a, b, c = scrambled_halton(3, 50, 7), scrambled_halton(3, 50, 7), scrambled_halton(3, 50, 8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    # a longer sequence starts with the shorter one (the grid's budget only appends points)
    assert np.array_equal(scrambled_halton(3, 80, 7)[:50], a)


def test_halton_scrambling_breaks_the_large_base_correlation():
    """Plain Halton in bases 23 and 29 puts its first 20 points on one line (x_d = i / b); the
    scrambled points must not be that collinear: their correlation is far from 1."""
    x = scrambled_halton(10, 20, 0)
    assert abs(np.corrcoef(x[:, 8], x[:, 9])[0, 1]) < 0.9


@settings(max_examples=30, deadline=None)
@given(phi=st.integers(0, 5), budget=st.integers(8, 200), seed=st.integers(0, 1000),
       data=st.data())
def test_box_samples_cover_the_box(phi, budget, seed, data):
    lo = data.draw(st.lists(st.floats(-1e3, 1e3), min_size=phi, max_size=phi))
    width = data.draw(st.lists(st.floats(1e-3, 1e3), min_size=phi, max_size=phi))
    bounds = {f"p{i}": (lo[i], lo[i] + width[i]) for i in range(phi)}
    bounds["fixed"] = (2.5, 2.5)
    pts = box_samples(bounds, budget, seed=seed)
    assert set(pts) == set(bounds)
    m = len(pts["fixed"])
    assert np.all(pts["fixed"] == 2.5)
    if phi == 0:
        assert m == 1
        return
    P = np.column_stack([pts[f"p{i}"] for i in range(phi)])
    L, H = np.array(lo), np.array(lo) + np.array(width)
    assert np.all((P >= L - 1e-12 * np.abs(L)) & (P <= H + 1e-12 * np.abs(H)))
    # the centre, and every corner while there are at most budget // 4 of them
    assert np.any(np.all(np.isclose(P, 0.5 * (L + H), rtol=1e-12, atol=1e-12), axis=1))
    if 2**phi <= max(budget // 4, 2):
        for corner in itertools.product(*zip(L, H, strict=True)):
            assert np.any(np.all(np.isclose(P, corner, rtol=1e-12, atol=1e-12), axis=1)), corner
    # at least half of the budget fills the interior (the space-filling part)
    W = np.array(width)
    inside = np.all((P > L + 1e-9 * W) & (P < H - 1e-9 * W), axis=1)
    assert inside.sum() >= budget // 2


def test_simplex_grid_points_are_on_the_simplex():
    for N in (1, 2, 3, 5):
        g = simplex_grid(N, 40, seed=1)
        assert np.allclose(g.sum(axis=1), 1.0) and np.all(g >= 0)
        for i in range(N):                         # every vertex
            assert np.any(np.all(np.isclose(g, np.eye(N)[i]), axis=1))
