"""Tests of proofs_check.controllability (PBH margins, Theorems 3 and 4, Remark 3 of the paper)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from strategies import controllable_pairs, mechanical_plants

from proofs_check._check import Status
from proofs_check._data import parse_result
from proofs_check.controllability import (
    check_controllability,
    det_margin,
    pbh_margin,
    pbh_tolerance,
)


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
