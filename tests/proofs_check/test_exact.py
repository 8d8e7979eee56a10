"""Tests of proofs_check.exact (exact rational proof of LMIs (12), (14)-(16) of the paper)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from _fixtures import make_result, modified, quarter_car, spring_chain
from hypothesis import given
from hypothesis import strategies as st

from proofs_check import exact
from proofs_check._check import Status
from proofs_check._data import parse_result
from proofs_check.lmi import check_lmis


@pytest.fixture(scope="module", params=["position", "velocity"])
def design(request):
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    return make_result(vertices, request.param, alpha=1.0, radius=40.0, theta=60.0, hinf=True)


def _by_id(checks):
    return {c.id: c for c in checks}


def test_exact_agrees_with_float_on_clear_cases(design):
    data = parse_result(design)
    floats = _by_id(check_lmis(data))
    exacts = _by_id(exact.check_lmis_exact(data))
    for cid, c in floats.items():
        assert c.status is Status.PASS
        assert exacts[cid.replace("lmi.", "lmi-exact.", 1)].status is Status.PASS
    assert exacts["lmi-exact.gain"].status is Status.PASS


def test_exact_fails_when_x_shifted(design):
    X = np.array(design["lmi"]["X"])
    lam = np.linalg.eigvalsh(X)[0]
    doc = modified(design, ["lmi", "X"], (X - 1.01 * lam * np.eye(len(X))).tolist())
    assert _by_id(exact.check_lmis_exact(parse_result(doc)))["lmi-exact.X"].status is Status.FAIL


def test_gain_certificate_fails_for_a_bad_gain(design):
    data = parse_result(design)
    K = np.array(design["gain"]["K"])
    K_bad = K + 50.0 * np.abs(K).max() * np.ones_like(K)
    doc = modified(design, ["gain", "K"], K_bad.tolist())
    checks = _by_id(exact.check_lmis_exact(parse_result(doc)))
    assert checks["lmi-exact.gain"].status is Status.FAIL
    assert checks["lmi-exact.alpha.v1"].status is Status.PASS  # (X, M) untouched
    assert data.K.shape == K_bad.shape


def test_dyadic_conversion_is_exact():
    values = np.array([[0.1, -3.75e-12], [1e10, 2.0**-60]])
    d = exact.Dyadic.from_float(values)
    for i in range(2):
        for j in range(2):
            assert Fraction(int(d.N[i, j]), 2**d.shift) == Fraction(float(values[i, j]))


@given(st.integers(1, 7), st.integers(0, 2**32 - 1), st.booleans())
def test_sylvester_matches_numpy_on_integer_matrices(n, seed, definite):
    rng = np.random.default_rng(seed)
    R = rng.integers(-5, 6, (n, n))
    S = R @ R.T + (np.eye(n, dtype=int) if definite else -np.eye(n, dtype=int) * rng.integers(0, 3))
    ok, _, _ = exact.leading_minors_positive(np.array(S.tolist(), dtype=object))
    lam = np.linalg.eigvalsh(S.astype(float))[0]
    if abs(lam) > 1e-6:
        assert ok == (lam > 0)


def test_block_above_cap_is_inconclusive(monkeypatch):
    vertices = [spring_chain([1.0, 2.0])]
    doc = make_result(vertices, "state", alpha=0.2)
    monkeypatch.setattr(exact, "MAX_SIZE", 2)
    checks = exact.check_lmis_exact(parse_result(doc))
    assert _by_id(checks)["lmi-exact.alpha.v1"].status is Status.INCONCLUSIVE
    assert "MAX_SIZE" in _by_id(checks)["lmi-exact.alpha.v1"].evidence["reason"]


def test_congruence_by_powers_of_two_is_exact():
    from proofs_check.exact import Dyadic, congruence

    rng = np.random.default_rng(5)
    B = rng.normal(size=(4, 4))
    d = np.exp2(rng.integers(-6, 7, size=4)).astype(float)
    got = congruence(Dyadic.from_float(B), d)
    value = np.array([[float(Fraction(int(x), 1) / (1 << got.shift)) for x in row] for row in got.N])
    assert np.array_equal(value, B * d[:, None] * d[None, :])   # exact: powers of two


def test_enclosure_decision_is_inconclusive_between_the_shifted_blocks():
    """Within the radii, L + tau I not < 0 but L - tau I < 0 decides nothing (never FAIL)."""
    from proofs_check._check import Status
    from proofs_check.exact import Dyadic, _eye, decide

    L = Dyadic.from_float(-np.eye(2) * 1e-3)
    tau = 2e-3
    entry = ("alpha", 1, [L + _eye(2, tau)], [L - _eye(2, tau)])
    assert decide(entry)[0] is Status.INCONCLUSIVE
    far = Dyadic.from_float(np.eye(2) * 1.0)
    assert decide(("alpha", 1, [far + _eye(2, tau)], [far - _eye(2, tau)]))[0] is Status.FAIL
    near = Dyadic.from_float(-np.eye(2))
    assert decide(("alpha", 1, [near + _eye(2, tau)], [near - _eye(2, tau)]))[0] is Status.PASS
