"""Tests of proofs_check.poles (region S(alpha, r, theta) of Eq. (13) of the paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _fixtures import make_result, modified, quarter_car, quarter_car_parametric

from proofs_check import verify
from proofs_check._check import Status
from proofs_check._data import Region, parse_result
from proofs_check.hinf_grid import check_hinf_grid
from proofs_check.poles import (
    check_poles,
    check_poles_box,
    check_poles_grid,
    eig_margins,
    region_margin,
    simplex_grid,
)


@pytest.fixture(scope="module")
def design():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    return make_result(vertices, "position", alpha=1.0, radius=40.0, theta=60.0, hinf=True,
                       parametric=quarter_car_parametric())


def _by_id(checks):
    return {c.id: c for c in checks}


def test_region_margin_closed_forms():
    assert region_margin(np.array([-3.0 + 0j]), Region(1.0, None, None))[0] == pytest.approx(2.0)
    assert region_margin(np.array([-3.0 + 0j]), Region(1.0, 2.5, None))[0] == pytest.approx(-0.5)
    s = np.array([-1.0 + 1.0j])  # angle 45 deg from the negative real axis, |s| = sqrt 2
    assert region_margin(s, Region(None, None, 60.0))[0] == pytest.approx(math.sqrt(2) * math.sin(math.radians(15)))
    assert region_margin(s, Region(None, None, 30.0))[0] == pytest.approx(-math.sqrt(2) * math.sin(math.radians(15)))
    assert region_margin(np.array([0.5 + 0j]), Region(None, None, None))[0] == pytest.approx(-0.5)


def test_simplex_grid_properties():
    for N in (1, 2, 3, 4):
        beta = simplex_grid(N, 500)
        assert np.allclose(beta.sum(axis=1), 1) and (beta >= 0).all()
        for i in range(N):
            assert np.any(np.all(beta == np.eye(N)[i], axis=1))
        assert len(beta) <= 500 or N == 1


def test_design_poles_pass(design):
    data = parse_result(design)
    checks = check_poles(data) + check_poles_grid(data, 2000) + check_poles_box(data)
    assert all(c.passed for c in checks), [c.id for c in checks if not c.passed]
    box = _by_id(checks)["poles-box"]
    assert "Ms" in box.evidence["worst_parameters"] and box.evidence["n_points"] >= 1000
    assert _by_id(checks)["poles-box.realized"].passed


def test_pole_leaving_region_fails(design):
    data = parse_result(design)
    abscissa = max(c.evidence["spectral_abscissa"] for c in check_poles(data))
    # independent expectation: numpy eigenvalues of A_tp - B_tp K at vertex 1
    bad = modified(design, ["design", "region", "alpha"], -abscissa + 0.05)
    checks = check_poles(parse_result(bad)) + check_poles_grid(parse_result(bad), 200)
    assert any(c.status is Status.FAIL for c in checks)
    assert _by_id(checks)["poles-grid"].status is Status.FAIL


def test_box_consistency_detects_wrong_expression(design):
    bad = modified(design, ["plant", "parametric", "expressions", "B", 2, 0], "2/Ms")
    assert _by_id(verify(bad, exact=False).checks)["consistency.scope-vertices"].status is Status.FAIL


def test_box_family_fails_when_box_leaves_the_region(design):
    wide = modified(design, ["plant", "parametric", "parameters", "Ms"], {"min": 1.5, "max": 2000.0})
    assert _by_id(check_poles_box(parse_result(wide)))["poles-box"].status is Status.FAIL


def test_nearly_defective_loop_is_decided_by_its_verified_discs():
    """[[-1, 1], [1e-20, -1]] has the eigenvalues -1 +- 1e-10 (closed form): both inside Re s < -(1 - 1e-9)
    by ~1e-9, which the verified discs (issue 11) certify; with the entries known only to 1e-16 the
    interval holds matrices with an eigenvalue -1 + 1e-8, outside: never a pass."""
    from proofs_check._check import classify

    J = np.array([[[-1.0, 1.0], [1e-20, -1.0]]])
    region = Region(1.0 - 1e-9, None, None)
    _, margins, tols = eig_margins(J, region)
    assert classify(float(margins[0]), float(tols[0])) is Status.PASS
    assert abs(margins[0] - (1e-9 - 1e-10)) < 1e-15
    _, margins, tols = eig_margins(J, region, np.full((1, 2, 2), 1e-16))
    assert classify(float(margins[0]), float(tols[0])) is not Status.PASS


def test_hinf_grid(design):
    data = parse_result(design)
    assert all(c.passed for c in check_hinf_grid(data))
    low = modified(design, ["lmi", "gamma"], 0.5 * design["lmi"]["gamma"] / 1.5)
    assert any(c.status is Status.FAIL for c in check_hinf_grid(parse_result(low)))


def test_hinf_grid_is_inconclusive_when_a_sampled_loop_cannot_be_decided():
    """A loop with an eigenvalue on the imaginary axis (to rounding): neither pass nor fail."""
    from proofs_check.hinf_grid import _hinf_over

    good = (np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]))
    marginal = (np.array([[0.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]))
    check = _hinf_over([good, marginal], 2.0, "hinf-grid.test", lambda k: {"k": k})
    assert check.status is Status.INCONCLUSIVE
    unstable = (np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]))
    assert _hinf_over([good, unstable], 2.0, "x", lambda k: {}).status is Status.FAIL
    assert _hinf_over([good], 2.0, "x", lambda k: {}).passed          # ||1/(s+1)|| = 1 < 2
    assert _hinf_over([good], 0.9, "x", lambda k: {}).status is Status.FAIL


def test_pole_margins_do_not_depend_on_units():
    """Issue 10.3: a change of units is a similarity; the verdict must not change with it."""
    from proofs_check._check import classify

    rng = np.random.default_rng(11)
    V = rng.normal(size=(4, 4))
    A = V @ np.diag([-2.0, -3.0, -4.0, -5.0]) @ np.linalg.inv(V)
    region = Region(1.0, None, None)
    _, m0, t0 = eig_margins(A[None], region)
    for units in ([1e-6, 1.0, 1e3, 1.0], [3e-7, 7e5, 1.0, 1.3e-3]):
        T = np.diag(units)
        scaled = np.linalg.solve(T, A @ T)[None]
        _, m1, t1 = eig_margins(scaled, region)
        assert classify(float(m1[0]), float(t1[0])) is classify(float(m0[0]), float(t0[0])) is Status.PASS
        assert abs(m1[0] - m0[0]) < 1e-9 and t1[0] < 1e-6
