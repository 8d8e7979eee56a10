"""Tests of the audit of the paper's proofs (Theorems 3 and 4, Eqs. (22)-(54))."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from strategies import adversarial_pairs, controllable_pairs, mechanical_plants

from proofs_check import theorems as th


def kalman_rank_augmented(A_aug, B_aug):
    """Independent check for small systems: SVD rank of the Kalman matrix of ``(A / ||A||, B)``
    (same column span as for ``(A, B)``; the scaling keeps the powers of order one)."""
    n = A_aug.shape[0]
    A_aug = A_aug / max(np.linalg.norm(A_aug, 2), 1e-300)
    Kal = np.hstack([np.linalg.matrix_power(A_aug, k) @ B_aug for k in range(n)])
    s = np.linalg.svd(Kal, compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0]))


@given(controllable_pairs(n_max=5))
def test_theorem3_and_4_hold_on_random_pairs(pair):
    A, B = pair
    n, m = B.shape
    assert th.evaluate(th.STATEMENTS[0], A, B) == "holds"
    assert kalman_rank_augmented(*th.augmented_position(A, B)) == n + m
    if np.linalg.svd(A, compute_uv=False)[-1] > 1e-6 * np.linalg.norm(A, 2):
        assert th.evaluate(th.STATEMENTS[1], A, B) == "holds"
        assert kalman_rank_augmented(*th.augmented_velocity(A, B)) == n + m


@given(mechanical_plants())
def test_theorems_hold_on_mechanical_plants(plant):
    A, B = plant["A"], plant["B"]
    for st in th.STATEMENTS[:3]:
        assert th.evaluate(st, A, B) in ("holds", "inconclusive", None)


@given(mechanical_plants(q_max=3, rigid=True))
def test_rigid_body_mode_makes_velocity_augmentation_uncontrollable(plant):
    A, B = plant["A"], plant["B"]
    assert th.evaluate(th.STATEMENTS[1], A, B) is None          # det A = 0: no claim
    assert th.evaluate(th.STATEMENTS[2], A, B) in ("holds", None)  # Remark 3 / necessity


@given(adversarial_pairs())
def test_theorems_never_fail_on_adversarial_pairs(pair):
    A, B = pair
    for st in th.STATEMENTS:
        if st.name != "ineq54":
            assert th.evaluate(st, A, B) != "fails", st.name


def test_counterexample_to_54_is_genuine():
    A, B, diff = th.counterexample_54()
    An = np.array(A, dtype=float)
    Bn = np.array(B, dtype=float)
    Cp = np.hstack([Bn, An @ Bn])
    numeric = An @ Cp @ Cp.T @ An.T - Cp @ Cp.T
    np.testing.assert_array_equal(numeric, np.diag([1.0, -1.0]))
    assert diff == [[Fraction(1), 0], [0, Fraction(-1)]]
    assert np.linalg.eigvalsh(numeric)[0] == -1.0
    assert np.linalg.matrix_rank(Cp) == 2 and np.linalg.det(An) == pytest.approx(1.0)
    assert th.evaluate(next(s for s in th.STATEMENTS if s.name == "ineq54"), An, Bn) == "fails"
    # ... while what the proof needs, A W A^T > 0, holds:
    assert np.linalg.eigvalsh(An @ Cp @ Cp.T @ An.T)[0] > 0.3


@given(controllable_pairs(n_max=4), mechanical_plants(q_max=2))
def test_54_fails_under_small_scaling(pair, plant):
    for A, B in (pair, (plant["A"], plant["B"])):
        if np.linalg.svd(A, compute_uv=False)[-1] < 1e-3 * np.linalg.norm(A, 2):
            continue
        As = 1e-3 * A / np.linalg.norm(A, 2)
        n = A.shape[0]
        Cp = np.hstack([np.linalg.matrix_power(As, k) @ B for k in range(n)])
        assert np.linalg.eigvalsh(As @ Cp @ Cp.T @ As.T - Cp @ Cp.T)[0] < 0
        assert th.ineq54(As, B) < 0


def test_symbolic_n2_m1():
    sp = pytest.importorskip("sympy")
    sym = th.symbolic_n2_m1()
    assert sym["det_C_tp_minus_det_C_p"] == 0
    assert sym["det_C_tv_plus_detA_det_C_p"] == 0
    assert sym["det_diff54_plus_trA2_detCp2"] == 0
    a11, a22 = sp.symbols("a11 a22", real=True)
    assert sp.simplify(sym["det_diff54"].subs(a22, -a11)) == 0   # tr A = 0: boundary case


def test_audit_reports_holds_and_the_counterexample():
    rows = {r["statement"]: r for r in th.audit(th.default_samples(80, seed=1))}
    assert rows["ineq54"]["fails"] > 0 and rows["ineq54"]["verdict"].startswith("fails")
    A = np.array(rows["ineq54"]["counterexample"]["A"])
    B = np.array(rows["ineq54"]["counterexample"]["B"])
    Cp = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(A.shape[0])])
    Cam = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(A.shape[0],
                                                                     A.shape[0] + B.shape[1] - 1)]
                    + [np.zeros((A.shape[0], 0))])
    assert np.linalg.eigvalsh(A @ (Cp @ Cp.T + Cam @ Cam.T) @ A.T - Cp @ Cp.T)[0] < 0
    for name in ("theorem3", "theorem4", "eq25.true", "ineq26.true", "step51-52", "eq50"):
        assert rows[name]["fails"] == 0 and rows[name]["holds"] > 0, name


def test_evaluate_detects_a_false_identity():
    broken = th.Statement("broken", "(50) with A instead of B", lambda A, B: th._rel_identity(
        A @ A.T, B @ B.T), "identity", "none", lambda A, B: 1e-9)
    assert th.evaluate(broken, np.eye(2), np.ones((2, 1))) == "fails"


def test_main_prints_table(capsys):
    assert th.main(["--samples", "16"]) == 0
    out = capsys.readouterr().out
    assert "theorem3" in out and "ineq54" in out and "det_C_tv_plus_detA_det_C_p = 0" in out
