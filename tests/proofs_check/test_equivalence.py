"""Tests of proofs_check.equivalence (change of variables of Eqs. (28)-(34) and Fig. 5 of the paper)."""

from __future__ import annotations

import numpy as np
import pytest
from _fixtures import augment, controller, make_result, modified, quarter_car, spring_chain
from hypothesis import assume, given
from hypothesis import strategies as st
from strategies import SEEDS, mechanical_plants

from proofs_check._check import Status
from proofs_check._data import parse_result
from proofs_check.equivalence import check_equivalence, check_gain_blocks, realized_loop


def _by_id(checks):
    return {c.id: c for c in checks}


@pytest.fixture(scope="module", params=[("position", "qc"), ("velocity", "qc"), ("state", "qc"),
                                        ("position", "chain"), ("velocity", "chain")])
def design(request):
    kind, plant = request.param
    if plant == "qc":
        vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    else:
        vertices = [spring_chain([ms, 1.0]) for ms in (1.0, 2.0)]
    return make_result(vertices, kind, alpha=0.5, radius=40.0)


def test_design_is_equivalent(design):
    checks = check_equivalence(parse_result(design)) + check_gain_blocks(parse_result(design))
    assert all(c.passed for c in checks), [(c.id, c.margin) for c in checks if not c.passed]
    ids = {c.id for c in checks}
    assert {"equivalence.controller", "equivalence.similarity.v2", "equivalence.tf.v1",
            "equivalence.trajectory.v1"} <= ids


def test_realized_eigenvalues_match_design(design):
    data = parse_result(design)
    v0 = {f: getattr(data.vertices[0], f) for f in "ABHCDG"}
    K = np.array(design["gain"]["K"])
    c, _ = controller(data.feedback, K, data.S, data.E, data.q, data.n)  # the fixture's formulas
    A_r = realized_loop(data, data.vertices[0], c)[0]
    A, B = augment(data.feedback, v0)[:2]
    expected = np.sort_complex(np.linalg.eigvals(A - B @ K))
    got = np.linalg.eigvals(A_r)
    extra = len(got) - len(expected)  # omega integrators (eigenvalue 0)
    got = np.sort_complex(got[np.argsort(np.abs(got))[extra:]])
    assert np.allclose(got, expected, rtol=1e-7, atol=1e-8)


def test_corrupted_controller_fails(design):
    if design["design"]["feedback"] == "state":
        bad = modified(design, ["controller", "Dc", 0, 0], design["controller"]["Dc"][0][0] * 1.01 + 0.1)
    else:
        bad = modified(design, ["controller", "Bc", 0, 0], design["controller"]["Bc"][0][0] + 0.1)
    checks = _by_id(check_equivalence(parse_result(bad)))
    assert checks["equivalence.controller"].status is Status.FAIL
    assert checks["equivalence.similarity.v1"].status is Status.FAIL
    assert checks["equivalence.tf.v1"].status is Status.FAIL
    assert checks["equivalence.trajectory.v1"].status is Status.FAIL


def test_wrong_shape_controller_fails(design):
    bad = modified(design, ["controller", "Dc"], [[1.0]])
    assert _by_id(check_equivalence(parse_result(bad)))["equivalence.realization"].status is Status.FAIL


def test_unstable_gain_initialization_fails_but_similarity_holds():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    K = np.array([[1.0, -2.0, 0.5, 3.0, -0.7]])  # an arbitrary gain
    A = np.block([[vertices[0]["A"], vertices[0]["B"]], [np.zeros((1, 5))]])
    B = np.vstack([np.zeros((4, 1)), np.eye(1)])
    assert np.max(np.linalg.eigvals(A - B @ K).real) > 0  # independent: the loop is unstable
    checks = _by_id(check_equivalence(parse_result(make_result(vertices, "position", K=K))))
    assert checks["equivalence.initialization"].status is Status.FAIL
    assert all(checks[k].passed for k in ("equivalence.controller", "equivalence.similarity.v1",
                                          "equivalence.tf.v2", "equivalence.trajectory.v1"))


def test_velocity_with_singular_k3_has_no_realization():
    vertices = [quarter_car(1.5)]
    K = np.array([[1.0, 2.0, 0.5, 0.3, 0.0]])
    doc = make_result(vertices, "velocity", K=np.array([[1.0, 2.0, 0.5, 0.3, -1.0]]))
    doc = modified(doc, ["gain", "K"], K.tolist())
    checks = _by_id(check_equivalence(parse_result(doc)))
    assert checks["equivalence.realization"].status is Status.FAIL
    assert "singular" in checks["equivalence.realization"].evidence["reason"]


def _random_doc(plant, kind, seed):
    rng = np.random.default_rng(seed)
    q, m, p = plant["q"], plant["m"], plant["p"]
    n = 2 * q
    v = {"A": plant["A"], "B": plant["B"], "H": plant["H"], "C": rng.standard_normal((1, n)),
         "D": rng.standard_normal((1, m)), "G": rng.standard_normal((1, p)), "S": plant["S"], "E": plant["E"]}
    K = rng.uniform(-10, 10, (m, n + m))
    if kind == "velocity":
        assume(np.linalg.cond(K[:, n:]) < 1e6)
    return make_result([v], kind, K=K)


@given(mechanical_plants(q_max=4, m_max=2), st.sampled_from(["position", "velocity"]), SEEDS)
def test_realized_loop_similar_for_arbitrary_gains(plant, kind, seed):
    doc = _random_doc(plant, kind, seed)
    checks = _by_id(check_equivalence(parse_result(doc)))
    for cid in ("equivalence.controller", "equivalence.similarity.v1", "equivalence.tf.v1"):
        assert checks[cid].passed, (cid, checks[cid].evidence)


@given(mechanical_plants(q_max=3, m_max=2, canonical=False), SEEDS)
def test_corruption_detected_for_arbitrary_gains(plant, seed):
    doc = _random_doc(plant, "position", seed)
    Ac = np.array(doc["controller"]["Ac"])
    bad = modified(doc, ["controller", "Ac"], (Ac + 1e-6 * (1 + np.abs(Ac).max())).tolist())
    checks = _by_id(check_equivalence(parse_result(bad)))
    assert checks["equivalence.controller"].status is Status.FAIL
    assert checks["equivalence.similarity.v1"].status is Status.FAIL


def test_gain_blocks_corruption_fails(design):
    bad = modified(design, ["gain", "K1", 0, 0], design["gain"]["K1"][0][0] + 1.0)
    assert check_gain_blocks(parse_result(bad))[0].status is Status.FAIL


# ---------------------------------------------------------------- conditioning-derived thresholds

def _soft_two_mass(k_wall, k_coupling=1.0, c=0.2):
    """Two masses, the first tied to the wall by a soft spring: ``det(A) = k_wall k_coupling``."""
    K = np.array([[k_wall + k_coupling, -k_coupling], [-k_coupling, k_coupling]])
    C = c * np.array([[2.0, -1.0], [-1.0, 1.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -C]])
    return {"A": A, "B": np.array([[0.0], [0.0], [1.0], [0.0]]), "H": np.array([[0.0], [0.0], [0.0], [1.0]]),
            "C": np.array([[0.0, 1.0, 0.0, 0.0]]), "D": np.zeros((1, 1)), "G": np.zeros((1, 1)),
            "S": np.eye(2), "E": np.zeros((2, 1))}


def _placed(v, poles):
    from scipy.signal import place_poles

    A, B = augment("velocity", v)[:2]
    return place_poles(A, B, poles).gain_matrix


@pytest.mark.parametrize(("k_wall", "poles"), [(1e-6, [-0.1, -0.2, -0.3, -0.4, -0.5]),
                                              (1e-6, [-0.01, -0.02, -0.03, -0.04, -0.05]),
                                              (1e-9, [-0.01, -0.02, -0.03, -0.04, -0.05])])
def test_soft_spring_audit_trajectory_agrees_within_its_derived_threshold(k_wall, poles):
    """Issue 10.4: det(A) = 1e-6, similarity residual 0, trajectories 4e-7 apart failed a fixed 1e-7."""
    v = _soft_two_mass(k_wall)
    assert abs(np.linalg.det(v["A"])) == pytest.approx(k_wall, rel=1e-3)
    checks = _by_id(check_equivalence(parse_result(make_result([v], "velocity", alpha=0.005,
                                                               K=_placed(v, poles)))))
    traj = checks["equivalence.trajectory.v1"]
    assert traj.status is Status.PASS, traj.evidence
    assert traj.evidence["relative_difference"] <= traj.evidence["threshold"]
    if poles[0] == -0.1 and k_wall == 1e-6:
        # the issue's own loop: trajectories far above the old fixed 1e-7 / 10 apart (the other two
        # loops' differences depend on the library versions' rounding: 4e-9 to 1.5e-6 seen)
        assert traj.evidence["relative_difference"] > 1e-8
    assert 1e-7 < traj.evidence["threshold"] <= 1e-3
    for check in checks.values():
        assert check.status is not Status.FAIL, check
        if check.status is Status.PASS and "threshold" in check.evidence:
            assert check.evidence["threshold"] <= 1e-3, check


def test_transfer_function_bound_above_1e_3_is_inconclusive_not_pass():
    """Issue 10.9: the tf threshold grew to 31 and the check passed; now it is capped."""
    v = _soft_two_mass(1e-9)     # a gain of 2e6: sI - A has condition numbers up to 1e19
    doc = make_result([v], "velocity", alpha=0.05, K=_placed(v, [-0.1, -0.2, -0.3, -0.4, -0.5]))
    tf = _by_id(check_equivalence(parse_result(doc)))["equivalence.tf.v1"]
    assert tf.evidence["threshold"] > 1e-3
    assert tf.status is Status.INCONCLUSIVE
    assert "too ill-conditioned" in tf.evidence["reason"]


def test_soft_spring_corrupted_controller_still_fails():
    v = _soft_two_mass(1e-6)
    doc = make_result([v], "velocity", alpha=0.005, K=_placed(v, [-0.01, -0.02, -0.03, -0.04, -0.05]))
    bad = modified(doc, ["controller", "Bc", 0, 0], doc["controller"]["Bc"][0][0] * (1 + 1e-4))
    checks = _by_id(check_equivalence(parse_result(bad)))
    assert checks["equivalence.controller"].status is Status.FAIL
    assert checks["equivalence.similarity.v1"].status is Status.FAIL
    assert checks["equivalence.trajectory.v1"].status is Status.FAIL


def _quanser_in_units(t, ms):
    """Quanser suspension (Eqs. (61)-(62), Table 1) with the states in other units: ``x_new = T x``;
    the kinematics ``d' = S v + E w`` become ``S_new = T_d S T_v^-1``, ``E_new = T_d E``."""
    ks, kus, bs, bus, mus = 900.0, 2500.0, 7.5, 5.0, 1.0
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / ms, 0, -bs / ms, bs / ms],
                  [ks / mus, -kus / mus, bs / mus, -(bs + bus) / mus]])
    t = np.asarray(t, dtype=float)
    T, Ti = np.diag(t), np.diag(1 / t)
    S, E = np.array([[1.0, -1.0], [0.0, 1.0]]), np.array([[0.0], [-1.0]])
    return {"A": T @ A @ Ti, "B": T @ np.array([[0.0], [0.0], [1 / ms], [-1 / mus]]),
            "H": T @ np.array([[0.0], [-1.0], [0.0], [bus / mus]]), "C": np.eye(2, 4) @ Ti,
            "D": np.zeros((2, 1)), "G": np.zeros((2, 1)), "S": np.diag(t[:2]) @ S @ np.diag(1 / t[2:]),
            "E": np.diag(t[:2]) @ E}


@pytest.mark.parametrize("t", [[1.0] * 4, [1e6] * 4, [1e-6] * 4, [1e-6, 1.0, 1e3, 1.0], [3e-6, 7e5, 1.7, 1e-3]])
def test_quanser_paper_gain_equivalence_in_any_units(t):
    K = np.array([[-44522.0, 56958.0, 1018.0, 560.0, 72.0]]) @ np.diag(1 / np.array(list(t) + [1.0]))
    doc = make_result([_quanser_in_units(t, ms) for ms in (1.455, 2.45)], "position", alpha=8.0,
                      radius=48.0, K=K)
    checks = check_equivalence(parse_result(doc))
    assert all(c.status is Status.PASS for c in checks), [(c.id, c.status, c.evidence) for c in checks
                                                           if not c.passed]
