"""Tests of proofs_check.controllability (PBH margins, Theorems 3 and 4, Remark 3 of the paper)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import controllable_pairs, mechanical_plants

from proofs_check._check import Status
from proofs_check._data import parse_result
from proofs_check.controllability import (
    balanced_pair,
    check_controllability,
    det_margin,
    pbh_margin,
    pbh_tolerance,
)

PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def scipy_pbh(A, B):
    """Independent PBH: loop over eigenvalues, full SVD, relative to ||[A B]||."""
    n = A.shape[0]
    values = [np.linalg.svd(np.hstack([A - lam * np.eye(n), B]))[1][-1] for lam in np.linalg.eigvals(A)]
    return min(values) / np.linalg.svd(np.hstack([A, B]))[1][0]


def spring_chain(q, k=10.0, c=0.01, rigid=False):
    K = k * (2 * np.eye(q) - np.eye(q, k=1) - np.eye(q, k=-1))
    if rigid:  # free--free chain: Laplacian stiffness, one rigid-body mode
        K[0, 0] -= k
        K[-1, -1] -= k
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-K, -c * K]])
    B = np.zeros((2 * q, 1))
    B[q] = 1.0
    return A, B


@given(controllable_pairs())
def test_margin_matches_independent_pbh(pair):
    A, B = pair
    margin, lam = pbh_margin(A, B)
    assert margin == pytest.approx(scipy_pbh(A, B), rel=1e-8, abs=1e-14)
    assert np.min(np.abs(np.linalg.eigvals(A) - lam)) < 1e-8 * (1 + abs(lam))
    assert margin > pbh_tolerance(A, B)


def test_long_chain_kalman_rank_fails_but_pbh_passes():
    A, B = spring_chain(10)  # 20 states, actuated at one end
    kalman = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(20)])
    assert np.linalg.matrix_rank(kalman) < 20
    margin, _ = pbh_margin(A, B)
    assert margin > 1e3 * pbh_tolerance(A, B)


def test_uncontrollable_system_fails():
    A = np.diag([-1.0, -2.0, -3.0])
    B = np.array([[1.0], [1.0], [0.0]])  # mode -3 not reached
    margin, lam = pbh_margin(A, B)
    assert margin <= pbh_tolerance(A, B)
    assert lam == pytest.approx(-3.0)


def test_rigid_body_mode_has_zero_det_margin():
    A, _ = spring_chain(3, rigid=True)
    assert det_margin(A) < 1e-15 + 10 * 6 * np.finfo(float).eps
    assert det_margin(spring_chain(3)[0]) > 1e-3


def _doc(vertices, feedback, K):
    n, m = vertices[0]["B"].shape
    q = n // 2
    return {
        "schema": "lmifb/result/v1", "name": "hand-built",
        "design": {"feedback": feedback, "objective": "feasible",
                   "region": {"alpha": 0.0, "radius": None, "theta_deg": None},
                   "limits": None, "mode": "audit"},
        "plant": {"n": n, "q": q, "m": m, "p": 0, "ny": 0, "canonical": True, "parametric": None,
                  "vertices": [{"A": v["A"].tolist(), "B": v["B"].tolist(), "H": [[]] * n,
                                "C": [], "D": [], "G": []} for v in vertices],
                  "S": np.eye(q).tolist(), "E": [[]] * q},
        "augmented": None, "gain": {"K": K.tolist(), "source": "audit"},
        "lmi": None, "controller": {}, "solver": None, "certificate": None}


def _by_id(checks):
    return {c.id: c for c in checks}


@pytest.mark.parametrize("feedback", ["position", "velocity", "state"])
def test_check_controllability_passes_on_controllable_plant(feedback):
    vertices = [dict(zip("AB", spring_chain(2, k=k), strict=True)) for k in (1.0, 4.0)]
    n_aug = 4 if feedback == "state" else 5
    checks = _by_id(check_controllability(parse_result(_doc(vertices, feedback, np.zeros((1, n_aug))))))
    expected = {"position": {"ctrb.plant.v1", "ctrb.position.v1", "theorem3.v1"},
                "velocity": {"ctrb.plant.v1", "ctrb.velocity.v1", "det.v1", "theorem4.v1"},
                "state": {"ctrb.plant.v1"}}[feedback]
    assert expected | {i.replace("v1", "v2") for i in expected} == set(checks)
    assert all(c.status is Status.PASS for c in checks.values())
    families = {c.family for c in checks.values()}
    assert families <= {"controllability", "theorems"}


def test_velocity_feedback_with_rigid_body_mode_fails_det_and_augmented():
    A, B = spring_chain(2, rigid=True)
    checks = _by_id(check_controllability(parse_result(_doc([{"A": A, "B": B}], "velocity",
                                                            np.zeros((1, 5))))))
    assert checks["ctrb.plant.v1"].status is Status.PASS
    assert checks["det.v1"].status is Status.FAIL
    assert checks["ctrb.velocity.v1"].status is Status.FAIL
    assert "Theorem 4" in checks["det.v1"].title
    assert checks["theorem4.v1"].status is Status.PASS   # implication vacuously true


def test_uncontrollable_plant_fails_plant_and_augmented_checks():
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag([1.0, 4.0]), -0.1 * np.eye(2)]])
    B = np.array([[0.0], [0.0], [1.0], [0.0]])  # second mass not actuated, not coupled
    checks = _by_id(check_controllability(parse_result(_doc([{"A": A, "B": B}], "position",
                                                            np.zeros((1, 5))))))
    assert checks["ctrb.plant.v1"].status is Status.FAIL
    assert checks["ctrb.position.v1"].status is Status.FAIL
    assert checks["ctrb.plant.v1"].evidence["pbh_margin"] == pytest.approx(0.0, abs=1e-14)
    assert checks["theorem3.v1"].status is Status.PASS   # vacuous: hypothesis refuted


@given(mechanical_plants(q_max=4))
def test_mechanical_plants_pbh_agrees_with_independent(plant):
    A, B = plant["A"], plant["B"]
    assert pbh_margin(A, B)[0] == pytest.approx(scipy_pbh(A, B), rel=1e-6, abs=1e-13)


def test_theorem_implication_check_can_fail():
    from proofs_check._check import Check
    from proofs_check.controllability import _implication

    hyp = Check.from_margin("ctrb.plant.v1", "controllability", "h", 0.5, 1e-12)
    bad = Check.from_margin("ctrb.position.v1", "controllability", "c", -0.5, 1e-12)
    good = Check.from_margin("ctrb.position.v1", "controllability", "c", 0.5, 1e-12)
    assert _implication("theorem3.v1", "t", [hyp], bad).status is Status.FAIL
    assert _implication("theorem3.v1", "t", [hyp], good).status is Status.PASS


# ---------------------------------------------------------------- units (issue 10.3)

def _scaled(vertices, t, u=None):
    """Change of units ``x_new = T x``, ``u_new = U^-1 u``: ``A -> T A T^-1``, ``B -> T B U``."""
    out = []
    for v in vertices:
        T, Ti = np.diag(t), np.diag(1.0 / np.asarray(t))
        U = np.diag(u) if u is not None else np.eye(v["B"].shape[1])
        out.append({**v, "A": T @ v["A"] @ Ti, "B": T @ v["B"] @ U,
                    **({"H": T @ v["H"], "C": v["C"] @ Ti} if "H" in v else {})})
    return out


_SCALES = st.one_of(st.integers(-20, 20).map(lambda k: 2.0 ** k),
                    st.floats(-6.0, 6.0).map(lambda e: 10.0 ** e))


@PROPERTY
@given(mechanical_plants(q_max=3, m_max=2), st.sampled_from(["position", "velocity", "state"]),
       st.data())
def test_controllability_verdicts_survive_a_change_of_units(plant, feedback, data):
    n, m = plant["B"].shape
    vertices = [{"A": plant["A"], "B": plant["B"]}]
    t = np.array(data.draw(st.lists(_SCALES, min_size=n, max_size=n)))
    u = np.array(data.draw(st.lists(_SCALES, min_size=m, max_size=m)))
    n_aug = n if feedback == "state" else n + m
    before = _by_id(check_controllability(parse_result(_doc(vertices, feedback, np.zeros((m, n_aug))))))
    after = _by_id(check_controllability(parse_result(_doc(_scaled(vertices, t, u), feedback,
                                                           np.zeros((m, n_aug))))))
    for cid, check in before.items():
        assert not (check.status is Status.PASS and after[cid].status is Status.FAIL), (cid, t, u)
        assert not (check.status is Status.FAIL and after[cid].status is Status.PASS), (cid, t, u)


@given(controllable_pairs(n_max=6), st.lists(_SCALES, min_size=6, max_size=6))
def test_balanced_margin_does_not_depend_on_the_units(pair, scales):
    A, B = pair
    t = np.array(scales[:A.shape[0]])
    As, Bs = np.diag(t) @ A @ np.diag(1.0 / t), np.diag(t) @ B
    m0 = pbh_margin(*balanced_pair(A, B)[:2])[0]
    m1 = pbh_margin(*balanced_pair(As, Bs)[:2])[0]
    assert m1 > pbh_tolerance(*balanced_pair(As, Bs)[:2])
    assert 1e-3 < m1 / m0 < 1e3


def test_balancing_is_exact_powers_of_two():
    A, B = spring_chain(3)
    A, B = np.diag([1e-6, 1.0, 3e3, 1.0, 1.0, 7.0]) @ A @ np.diag([1e6, 1.0, 1 / 3e3, 1.0, 1.0, 1 / 7.0]), B
    Ab, Bb, t, u = balanced_pair(A, B)
    assert np.all(np.log2(t) == np.round(np.log2(t))) and np.all(np.log2(u) == np.round(np.log2(u)))
    np.testing.assert_array_equal(Ab * t[:, None] / t[None, :], A)    # exact: no rounding
    np.testing.assert_array_equal(Bb * t[:, None] / u[None, :], B)


def _quanser(ms, mus=1.0, ks=900.0, kus=2500.0, bs=7.5, bus=5.0):
    """Quanser active suspension, Eqs. (61)-(62) and Table 1 of the paper (SI units)."""
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / ms, 0, -bs / ms, bs / ms],
                  [ks / mus, -kus / mus, bs / mus, -(bs + bus) / mus]])
    return {"A": A, "B": np.array([[0.0], [0.0], [1 / ms], [-1 / mus]]),
            "H": np.array([[0.0], [-1.0], [0.0], [bus / mus]]), "C": np.eye(2, 4),
            "D": np.zeros((2, 1)), "G": np.zeros((2, 1)), "S": np.array([[1.0, -1.0], [0.0, 1.0]]),
            "E": np.array([[0.0], [-1.0]])}


@pytest.mark.parametrize("t", [[1e6] * 4, [1e-6] * 4, [1e6, 1e6, 1.0, 1.0], [1e-6, 1.0, 1e3, 1.0],
                               [3e-6, 7e5, 1.7, 1e-3]],
                         ids=["micrometres", "x1e-6", "positions-only", "mixed", "non-power-of-two"])
def test_quanser_paper_gain_in_other_units_stays_controllable(t):
    """Issue 10.3: the paper's K_tp of Eq. (64) with the states in micrometres was not certified."""
    from _fixtures import make_result

    K = np.array([[-44522.0, 56958.0, 1018.0, 560.0, 72.0]])        # Eq. (64)
    vertices = _scaled([_quanser(1.455), _quanser(2.45)], t)
    K_scaled = K @ np.diag(1.0 / np.array(list(t) + [1.0]))
    doc = make_result(vertices, "position", alpha=8.0, radius=48.0, K=K_scaled)
    checks = check_controllability(parse_result(doc))
    assert {c.id for c in checks} == {f"{k}.v{i}" for k in ("ctrb.plant", "ctrb.position", "theorem3")
                                      for i in (1, 2)}
    assert all(c.status is Status.PASS for c in checks), [(c.id, c.status, c.margin) for c in checks]
    assert all(c.margin > 1e-3 for c in checks if c.id.startswith("ctrb")), \
        [(c.id, c.margin) for c in checks]


def test_a_margin_inside_the_tolerance_is_settled_exactly_or_inconclusive():
    """Exactly uncontrollable (structural zero): FAIL by the exact Kalman rank; a pair whose float
    margin is tiny but that is exactly controllable passes only through the exact test."""
    A = np.diag([-1.0, -2.0, -3.0])
    doc = _doc([{"A": np.block([[np.zeros((3, 3)), np.eye(3)], [A, A]]),
                 "B": np.array([[0.0], [0.0], [0.0], [1.0], [1.0], [0.0]])}], "state", np.zeros((1, 6)))
    check = _by_id(check_controllability(parse_result(doc)))["ctrb.plant.v1"]
    assert check.status is Status.FAIL and check.evidence["decided_by"].startswith("exact")
    close = np.diag([-1.0, -1.0 - 2.0 ** -50])       # distinct eigenvalues 2^-50 apart
    doc = _doc([{"A": np.block([[np.zeros((2, 2)), np.eye(2)], [close, close]]),
                 "B": np.array([[0.0], [0.0], [1.0], [1.0]])}], "state", np.zeros((1, 4)))
    check = _by_id(check_controllability(parse_result(doc)))["ctrb.plant.v1"]
    assert check.evidence["pbh_margin"] < 1e-12
    assert check.status is Status.PASS and check.evidence["decided_by"].startswith("exact")


def test_too_large_for_the_exact_test_is_inconclusive(monkeypatch):
    import proofs_check.controllability as ctrb

    monkeypatch.setattr(ctrb, "EXACT_MAX_STATES", 2)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag([1.0, 4.0]), -0.1 * np.eye(2)]])
    B = np.array([[0.0], [0.0], [1.0], [0.0]])
    check = _by_id(check_controllability(parse_result(_doc([{"A": A, "B": B}], "state",
                                                           np.zeros((1, 4))))))["ctrb.plant.v1"]
    assert check.status is Status.INCONCLUSIVE


def test_a_22_state_pair_undecided_in_floating_point_is_settled_exactly():
    """COMPleib's CSE1 in position feedback has 22 augmented states and a float PBH margin of 2e-3
    against a tolerance of 0.38: undecided in floating point, settled by the exact Kalman rank (the
    limit was 16 states; measured 0.04 s at n = 22). Here: 11 decoupled modes whose stiffnesses differ
    by 2^-40, all driven by one input: controllable (distinct eigenvalues, each mode excited), with a
    float margin of ~1e-14 that no floating-point test can separate from 0; and the same with two
    equal stiffnesses, exactly uncontrollable."""
    q = 11
    for repeat, expected in ((False, Status.PASS), (True, Status.FAIL)):
        c = [-1.0 - k * 2.0 ** -40 for k in range(q)]
        if repeat:
            c[1] = c[0]
        C = np.diag(c)
        A = np.block([[np.zeros((q, q)), np.eye(q)], [C, C]])
        B = np.vstack([np.zeros((q, 1)), np.ones((q, 1))])
        check = _by_id(check_controllability(parse_result(_doc([{"A": A, "B": B}], "state",
                                                               np.zeros((1, 2 * q))))))["ctrb.plant.v1"]
        assert check.status is expected
        assert check.evidence["decided_by"].startswith("exact")
