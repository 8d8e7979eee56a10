"""Tests of proofs_check.lmi (LMIs (12), (14)-(16) of the paper, floating point with rigorous bounds)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from _fixtures import make_result, modified, quarter_car

from proofs_check._check import Status
from proofs_check._data import parse_result
from proofs_check.augment import augment
from proofs_check.lmi import Tracked, check_consistency, check_lmis, lmi_block, symmetric_part


@pytest.fixture(scope="module")
def design():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    return make_result(vertices, "position", alpha=1.0, radius=40.0, theta=60.0, hinf=True)


def _by_id(checks):
    return {c.id: c for c in checks}


def test_correct_design_passes_every_lmi(design):
    checks = check_lmis(parse_result(design))
    ids = {c.id for c in checks}
    assert {"lmi.X", "lmi.hinf.v1", "lmi.alpha.v2", "lmi.radius.v1", "lmi.theta.v2"} <= ids
    assert all(c.status is Status.PASS for c in checks), [c.id for c in checks if not c.passed]


def test_x_shifted_past_margin_fails(design):
    X = np.array(design["lmi"]["X"])
    lam_min = np.linalg.eigvalsh(X)[0]  # independent expectation
    margin = _by_id(check_lmis(parse_result(design)))["lmi.X"].margin
    assert margin == pytest.approx(lam_min, rel=1e-9)
    shifted = X - (lam_min * 1.01) * np.eye(len(X))
    doc = modified(design, ["lmi", "X"], shifted.tolist())
    assert _by_id(check_lmis(parse_result(doc)))["lmi.X"].status is Status.FAIL


def test_m_perturbed_in_worst_direction_fails(design):
    data = parse_result(design)
    check = _by_id(check_lmis(data))["lmi.alpha.v1"]
    v = augment("position", data.vertices[0])
    X, M = data.X, data.M
    L = v.A @ X - v.B @ M
    L = L + L.T + 2.0 * X
    lam, vecs = np.linalg.eigh(L)
    top = vecs[:, -1]
    b = v.B.T @ top
    dM = -(2 * check.margin) * np.outer(b, top) / (b @ b)
    M2 = M + dM
    L2 = v.A @ X - v.B @ M2
    assert np.linalg.eigvalsh(L2 + L2.T + 2.0 * X)[-1] > 0  # independent: the LMI is violated
    doc = modified(design, ["lmi", "M"], M2.tolist())
    assert _by_id(check_lmis(parse_result(doc)))["lmi.alpha.v1"].status is Status.FAIL


def test_forming_error_bound_is_rigorous():
    rng = np.random.default_rng(0)
    scales = np.logspace(-6, 6, 6)
    A = rng.standard_normal((6, 6)) * scales
    B = rng.standard_normal((6, 2)) * 1e3
    Xr = rng.standard_normal((6, 6)) * scales[:, None]
    X = Xr @ Xr.T
    M = rng.standard_normal((2, 6)) * 1e-3
    from proofs_check._data import Vertex
    v = Vertex(A=A, B=B, H=np.zeros((6, 0)), C=np.zeros((0, 6)), D=np.zeros((0, 2)), G=np.zeros((0, 0)))
    L = lmi_block("alpha", 0.7, v, symmetric_part(X), Tracked.exact(M))
    F = lambda a: [[Fraction(float(x)) for x in row] for row in a]  # noqa: E731
    Af, Bf, Xf, Mf = F(A), F(B), F(X), F(M)
    for i in range(6):
        for j in range(6):
            w_ij = sum(Af[i][k] * Xf[k][j] for k in range(6)) - sum(Bf[i][k] * Mf[k][j] for k in range(2))
            w_ji = sum(Af[j][k] * Xf[k][i] for k in range(6)) - sum(Bf[j][k] * Mf[k][i] for k in range(2))
            exact = w_ij + w_ji + Fraction(1.4) * Xf[i][j]
            assert abs(Fraction(float(L.value[i, j])) - exact) <= Fraction(float(L.error[i, j]))


def test_implied_family_is_checked_even_if_not_listed(design):
    doc = modified(design, ["lmi", "families"], ["hinf"])
    ids = {c.id for c in check_lmis(parse_result(doc))}
    assert "lmi.alpha.v1" in ids and "lmi.theta.v1" in ids and "lmi.radius.v2" in ids


def test_missing_mu_for_hinf_fails(design):
    doc = modified(modified(design, ["lmi", "mu"], None), ["lmi", "gamma"], None)
    assert _by_id(check_lmis(parse_result(doc)))["lmi.hinf.v1"].status is Status.FAIL


def test_stored_gamma_alone_is_proved_at_gamma_squared(design):
    """A gamma without mu is still a claim: LMI (12) is checked at a level not above gamma^2."""
    doc = modified(design, ["lmi", "mu"], None)
    assert _by_id(check_lmis(parse_result(doc)))["lmi.hinf.v1"].passed
    low = modified(doc, ["lmi", "gamma"], 0.5 * design["lmi"]["gamma"])
    assert _by_id(check_lmis(parse_result(low)))["lmi.hinf.v1"].status is Status.FAIL


def test_stability_is_always_required():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    doc = make_result(vertices, "state", alpha=None, radius=30.0)
    assert "lmi.alpha.v1" in {c.id for c in check_lmis(parse_result(doc))}


def test_consistency_passes_and_detects_corruption(design):
    assert all(c.passed for c in check_consistency(parse_result(design)))
    bad = modified(design, ["augmented", "vertices", 1, "A", 0, 0], 0.5)
    assert _by_id(check_consistency(parse_result(bad)))["consistency.augmented"].status is Status.FAIL
    K = np.array(design["gain"]["K"]) * (1 + 1e-4)
    bad = modified(design, ["gain", "K"], K.tolist())
    assert _by_id(check_consistency(parse_result(bad)))["consistency.gain"].status is Status.FAIL
    X = np.array(design["lmi"]["X"])
    X[0, 1] += 1e-3
    bad = modified(design, ["lmi", "X"], X.tolist())
    assert _by_id(check_consistency(parse_result(bad)))["consistency.X-symmetric"].status is Status.FAIL


def test_gamma_must_match_mu(design):
    assert _by_id(check_consistency(parse_result(design)))["consistency.gamma"].passed
    bad = modified(design, ["lmi", "gamma"], design["lmi"]["gamma"] * 0.9)
    assert _by_id(check_consistency(parse_result(bad)))["consistency.gamma"].status is Status.FAIL


@pytest.mark.parametrize("path, value, failing", [
    (["design", "region", "radius"], 2.0, "lmi.radius.v1"),
    (["design", "region", "theta_deg"], 5.0, "lmi.theta.v1"),
    (["lmi", "mu"], 1e-6, "lmi.hinf.v1"),
])
def test_each_region_lmi_can_fail(design, path, value, failing):
    checks = _by_id(check_lmis(parse_result(modified(design, path, value))))
    assert checks[failing].status is Status.FAIL


def _badly_scaled(delta: float) -> np.ndarray:
    """D0 N D0 with N = [[-1, 1 - delta], [1 - delta, -1]] and D0 = diag(3e4, 1e-3): negative definite
    iff delta in (0, 2); the smallest eigenvalue of the unscaled matrix is ~ -1e9."""
    N = np.array([[-1.0, 1.0 - delta], [1.0 - delta, -1.0]])
    d = np.array([3e4, 1e-3])
    return N * d[:, None] * d[None, :]


def test_jacobi_scaling_resolves_unit_mixed_lmi():
    from proofs_check.lmi import negative_definite_check

    L = _badly_scaled(1e-3)
    assert np.all(np.linalg.eigvals(np.array([[-1.0, 1 - 1e-3], [1 - 1e-3, -1.0]])) < 0)  # independent
    check = negative_definite_check("t", "lmi", "t", Tracked.exact(L))
    assert check.status is Status.PASS
    assert "scaling" in check.evidence


def test_jacobi_scaling_still_fails_indefinite_lmi():
    from proofs_check.lmi import negative_definite_check

    L = _badly_scaled(-1e-3)     # N has eigenvalue +1e-3: indefinite
    assert np.linalg.eigvalsh(np.array([[-1.0, 1 + 1e-3], [1 + 1e-3, -1.0]]))[-1] > 0
    assert negative_definite_check("t", "lmi", "t", Tracked.exact(L)).status is Status.FAIL
