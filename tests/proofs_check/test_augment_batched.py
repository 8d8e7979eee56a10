"""The batched closed loop equals the one-vertex augmentation of Eqs. (18)-(21) / (37)-(38), Eq. (6)."""

from __future__ import annotations

import numpy as np
import pytest

from proofs_check._data import Vertex
from proofs_check.augment import augment_radius, batched_closed_loop

from ._fixtures import augment as reference_augment


@pytest.mark.parametrize("kind", ["position", "velocity", "state"])
def test_batched_closed_loop_matches_the_written_out_augmentation(kind):
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(5, 4, 4)), rng.normal(size=(5, 4, 2))
    K = rng.normal(size=(2, 4 if kind == "state" else 6))
    stack = batched_closed_loop(kind, A, B, K)
    for i in range(5):
        v = {"A": A[i], "B": B[i], "H": np.zeros((4, 1)), "C": np.zeros((1, 4)), "D": np.zeros((1, 2))}
        Aa, Ba, *_ = reference_augment(kind, v)
        assert np.allclose(stack[i], Aa - Ba @ K, rtol=0, atol=1e-14)


@pytest.mark.parametrize("kind", ["position", "velocity", "state"])
def test_radius_of_the_constant_blocks_is_zero(kind):
    r = Vertex(A=np.ones((4, 4)), B=np.ones((4, 2)), H=np.ones((4, 1)), C=np.ones((1, 4)),
               D=np.ones((1, 2)), G=np.ones((1, 1)))
    a = augment_radius(kind, r)
    if kind == "position":
        assert np.all(a.B == 0) and np.all(a.A[:4, 4:] == 1) and np.all(a.A[4:] == 0)
    elif kind == "velocity":
        assert np.all(a.B[:4] == 1) and np.all(a.B[4:] == 0) and np.all(a.A[4:] == 0)
    else:
        assert np.all(a.B == 1)
