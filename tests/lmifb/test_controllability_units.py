"""The synthesis preconditions (PBH, det A) do not depend on the units of the plant (issue 10.3)."""

from __future__ import annotations

import numpy as np
import pytest

from lmifb import load_design
from lmifb._controllability import DET_THRESHOLD, PBH_THRESHOLD, balanced_pair, pbh_margin

EXAMPLE = "examples/quanser_suspension_position.json"


def _scaled(v, units, input_units=1.0):
    T = np.diag(units)
    return np.linalg.solve(T, v.A @ T), np.linalg.solve(T, v.B) * input_units


@pytest.mark.parametrize("units", [[1e-6] * 4, [1e-6, 1e-6, 1.0, 1.0], [1e-6, 1.0, 1e3, 1.0],
                                   [3e-7, 7e5, 1.0, 1.3e-3]])
def test_micrometres_are_as_controllable_as_metres(units):
    v = load_design(EXAMPLE).plant.vertices[0]
    A, B = _scaled(v, units, input_units=1e-3)
    # independent reference: the unscaled pair is controllable (Kalman rank, exact for n = 4 here)
    K = np.hstack([np.linalg.matrix_power(v.A, k) @ v.B for k in range(4)])
    assert np.linalg.matrix_rank(K) == 4
    assert pbh_margin(A, B) > 1e3 * PBH_THRESHOLD
    s = np.linalg.svd(balanced_pair(A, B)[0], compute_uv=False)
    assert s[-1] / s[0] > 1e3 * DET_THRESHOLD


def test_balancing_is_a_similarity_with_powers_of_two():
    rng = np.random.default_rng(2)
    A, B = rng.normal(size=(4, 4)) * np.logspace(-6, 6, 4)[:, None], rng.normal(size=(4, 2))
    Ab, Bb = balanced_pair(A, B)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(Ab)), np.sort_complex(np.linalg.eigvals(A)))
    ratio = Ab / np.where(A == 0, 1, A)
    assert np.allclose(np.log2(np.abs(ratio[A != 0])) % 1, 0)      # entries scaled by powers of two


def test_an_uncontrollable_pair_stays_refused_in_any_units():
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    B = np.array([[1.0], [1.0], [1.0], [0.0]])                     # mode -4 is not reached
    for units in ([1.0] * 4, [1e-6, 1.0, 1e3, 1.0]):
        T = np.diag(units)
        assert pbh_margin(np.linalg.solve(T, A @ T), np.linalg.solve(T, B)) <= PBH_THRESHOLD
