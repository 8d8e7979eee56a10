"""Tests of lmifb.realization: the position-only (Eqs. (27)-(34)) and velocity-only (Eqs. (35)-(41), Fig. 5)
controllers are exactly equivalent to the designed full-state loop ``A_aug - B_aug K``.

Equation numbers refer to the paper cited in README.md. The realized closed loop is assembled here
from ``Ac, Bc, Cc, Dc`` and the plant with the measurement vectors of docs/results-format.md
(position ``y_m = [d; omega]``, ``omega' = w``; velocity ``y_m = [v; w]``; ``omega``/``w`` only when
``E != 0``), and the design loop from the augmentation formulas; neither uses ``lmifb._loops``. Plants are
random mechanical plants (canonical and ``S != I``, ``E != 0``), gains are random (stabilizing or not).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from strategies import gains, mechanical_plants

from lmifb import AssumptionError, Feedback, audit, plant_from_vertices
from lmifb._loops import loop_matrices
from lmifb.realization import design_to_realized, realize, realized_to_design, split_gain
from lmifb.spec import DesignSpec

FREQUENCIES = (0.0, 0.3, 1.0, 7.0, 60.0)
NY = 2


def _plant(pl: dict, seed: int = 0):
    n, m, p = 2 * pl["q"], pl["m"], pl["p"]
    rng = np.random.default_rng(seed)
    v = {"A": pl["A"], "B": pl["B"], "H": pl["H"], "C": rng.normal(size=(NY, n)),
         "D": rng.normal(size=(NY, m)), "G": rng.normal(size=(NY, p))}
    return plant_from_vertices([v], positions=pl["q"]), v


def _design_loop(v: dict, K: np.ndarray, feedback: Feedback, omega: int):
    """Eq. (6) on the augmented system built by hand (Eqs. (20), (38)), plus ``omega' = w``."""
    A, B, H, C, D, G = (np.asarray(v[k]) for k in ("A", "B", "H", "C", "D", "G"))
    n, m = B.shape
    p, ny = H.shape[1], C.shape[0]
    if feedback is Feedback.POSITION:
        Aa = np.block([[A, B], [np.zeros((m, n + m))]])
        Ba = np.vstack([np.zeros((n, m)), np.eye(m)])
        Ca, Da = np.hstack([C, D]), np.zeros((ny, m))
    elif feedback is Feedback.VELOCITY:
        Aa = np.block([[A, np.zeros((n, m))], [np.zeros((m, n + m))]])
        Ba = np.vstack([B, -np.eye(m)])
        Ca, Da = np.hstack([C, np.zeros((ny, m))]), D
    else:
        Aa, Ba, Ca, Da = A, B, C, D
    Ha = np.vstack([H, np.zeros((Aa.shape[0] - n, p))])
    Acl, Ccl = Aa - Ba @ K, Ca - Da @ K
    k = Acl.shape[0]
    Acl = np.block([[Acl, np.zeros((k, omega))], [np.zeros((omega, k + omega))]])
    Hcl = np.vstack([Ha, np.eye(p)[:omega]])
    Ccl = np.hstack([Ccl, np.zeros((ny, omega))])
    return Acl, Hcl, Ccl, G


def _realized_loop(v: dict, ctrl, feedback: Feedback, q: int, has_e: bool):
    """Plant + controller ``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m``; state ``[x; xi; omega]``."""
    A, B, H, C, D, G = (np.asarray(v[k]) for k in ("A", "B", "H", "C", "D", "G"))
    n, m = B.shape
    p = H.shape[1]
    nc = ctrl.Ac.shape[0]
    no = p if (feedback is Feedback.POSITION and has_e) else 0
    N = n + nc + no
    # y_m = My @ state + Ny @ w
    if feedback is Feedback.POSITION:
        My = np.zeros((q + no, N))
        My[:q, :q] = np.eye(q)                       # d
        My[q:, n + nc:] = np.eye(no)                 # omega
        Ny = np.zeros((q + no, p))
    elif feedback is Feedback.VELOCITY:
        pw = p if has_e else 0
        My = np.zeros((q + pw, N))
        My[:q, q:n] = np.eye(q)                      # v
        Ny = np.vstack([np.zeros((q, p)), np.eye(p)[:pw]])   # w
    else:
        My, Ny = np.eye(N), np.zeros((N, p))
    assert ctrl.Bc.shape[1] == My.shape[0] and ctrl.Dc.shape[1] == My.shape[0]
    Xi = np.zeros((nc, N))
    Xi[:, n:n + nc] = np.eye(nc)
    Ux, Uw = ctrl.Cc @ Xi + ctrl.Dc @ My, ctrl.Dc @ Ny     # u = Ux state + Uw w
    Px = np.zeros((n, N))
    Px[:, :n] = np.eye(n)
    Acl = np.vstack([A @ Px + B @ Ux, ctrl.Ac @ Xi + ctrl.Bc @ My, np.zeros((no, N))])
    Hcl = np.vstack([H + B @ Uw, ctrl.Bc @ Ny, np.eye(p)[:no]])
    Ccl = C @ Px + D @ Ux
    return Acl, Hcl, Ccl, G + D @ Uw


def _eig_condition(A: np.ndarray) -> float:
    w, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    s = np.abs(np.sum(vl.conj() * vr, axis=0))
    return float(np.max(1.0 / np.maximum(s, 1e-300)))


def _assert_same_spectrum(a: np.ndarray, b: np.ndarray, tol: float) -> None:
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    assert cost[r, c].max() <= tol, (np.sort_complex(a), np.sort_complex(b))


def _tf(loop, s: complex) -> np.ndarray:
    A, H, C, G = loop
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, H) + G


def _check_equivalence(pl: dict, K: np.ndarray, feedback: Feedback, fuzz: bool = True) -> None:
    plant, v = _plant(pl)
    q, p = pl["q"], pl["p"]
    has_e = bool(np.any(pl["E"]))
    omega = p if (feedback is Feedback.POSITION and has_e) else 0
    ctrl = realize(K, plant, feedback)
    design = _design_loop(v, K, feedback, omega)
    real = _realized_loop(v, ctrl, feedback, q, has_e)
    scale = max(1.0, np.linalg.norm(design[0], 2), np.linalg.norm(real[0], 2))
    kappa = _eig_condition(design[0][: design[0].shape[0] - omega, : design[0].shape[0] - omega])
    if kappa >= 1e6:          # eigenvalues too ill-conditioned to compare (never for the fixed cases)
        assert fuzz, kappa
        assume(False)
    # eigenvalues: those of A_aug - B_aug K, plus p zeros (omega) for position feedback with E != 0
    lam_design = np.concatenate([np.linalg.eigvals(design[0][: design[0].shape[0] - omega,
                                                              : design[0].shape[0] - omega]),
                                 np.zeros(omega)])
    _assert_same_spectrum(np.linalg.eigvals(real[0]), lam_design, 1e-8 * scale * max(kappa, 1.0) + 1e-10)
    # transfer function w -> y
    for w in FREQUENCIES:
        s = 1j * w
        if omega and w == 0.0:
            continue
        Md = s * np.eye(design[0].shape[0]) - design[0]
        Mr = s * np.eye(real[0].shape[0]) - real[0]
        if np.linalg.cond(Md) > 1e8 or np.linalg.cond(Mr) > 1e8:
            continue
        Gd, Gr = _tf(design, s), _tf(real, s)
        cond = max(np.linalg.cond(Md), np.linalg.cond(Mr))
        np.testing.assert_allclose(Gr, Gd, rtol=0, atol=1e-11 * cond * (1 + np.abs(Gd).max(initial=0.0)))
    # the change of variables T maps the design loop onto the realized one
    T = design_to_realized(K, plant, feedback)
    Ti = realized_to_design(K, plant, feedback)
    np.testing.assert_array_equal(T @ Ti, np.eye(T.shape[0]))
    np.testing.assert_array_equal(Ti @ T, np.eye(T.shape[0]))
    tol = 1e-12 * scale * max(1.0, np.abs(T).max()) ** 2
    np.testing.assert_allclose(T @ design[0] @ Ti, real[0], rtol=0, atol=tol * 100)
    np.testing.assert_allclose(T @ design[1], real[1], rtol=0, atol=tol * 100)
    np.testing.assert_allclose(design[2] @ Ti, real[2], rtol=0,
                               atol=1e-12 * max(1.0, np.abs(T).max()) * (1 + np.abs(design[2]).max(initial=0.0)) * 100)
    np.testing.assert_allclose(design[3], real[3], rtol=0, atol=1e-13)


@st.composite
def _plant_and_gain(draw, feedback: Feedback, canonical=None):
    pl = draw(mechanical_plants(q_max=3, m_max=2, canonical=canonical))
    n_aug = 2 * pl["q"] + (0 if feedback is Feedback.STATE else pl["m"])
    K = draw(gains(pl["m"], n_aug))
    if feedback is Feedback.VELOCITY:
        assume(np.linalg.cond(K[:, 2 * pl["q"]:]) < 1e3)
    return pl, K


@pytest.mark.parametrize("canonical", [True, False])
@given(data=st.data())
def test_position_realization_is_equivalent(canonical: bool, data: st.DataObject) -> None:
    pl, K = data.draw(_plant_and_gain(Feedback.POSITION, canonical))
    _check_equivalence(pl, K, Feedback.POSITION)


@pytest.mark.parametrize("canonical", [True, False])
@given(data=st.data())
def test_velocity_realization_is_equivalent(canonical: bool, data: st.DataObject) -> None:
    pl, K = data.draw(_plant_and_gain(Feedback.VELOCITY, canonical))
    _check_equivalence(pl, K, Feedback.VELOCITY)


@given(data=st.data())
def test_state_realization_is_the_static_gain(data: st.DataObject) -> None:
    pl, K = data.draw(_plant_and_gain(Feedback.STATE))
    _check_equivalence(pl, K, Feedback.STATE)
    plant, _ = _plant(pl)
    ctrl = realize(K, plant, Feedback.STATE)
    assert ctrl.Ac.shape == (0, 0) and ctrl.Bc.shape == (0, plant.n) and ctrl.Cc.shape == (plant.m, 0)
    np.testing.assert_array_equal(ctrl.Dc, -K)


def test_non_canonical_plant_with_disturbance_exercises_omega() -> None:
    """A fixed plant with S != I and E != 0 (the Quanser structure), so the omega path always runs."""
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-600, 0, -5, 5], [900, -2500, 7.5, -12.5]])
    pl = {"A": A, "B": np.array([[0], [0], [0.7], [-1]]), "H": np.array([[0], [-1], [0], [5]]),
          "q": 2, "m": 1, "p": 1, "E": np.array([[0], [-1]]), "S": np.array([[1, -1], [0, 1]])}
    K = np.array([[-4.4522e4, 5.6958e4, 1018, 560, 72]])          # Eq. (64)
    _check_equivalence(pl, K, Feedback.POSITION, fuzz=False)
    K_tv = np.array([[-223.8343, 384.0248, 42.6896, -25.8383, -2.7703]])   # Eq. (65)
    _check_equivalence(pl, K_tv, Feedback.VELOCITY, fuzz=False)


@given(data=st.data())
def test_controller_formulas_of_the_contract(data: st.DataObject) -> None:
    pl, K = data.draw(_plant_and_gain(Feedback.POSITION, canonical=False))
    plant, _ = _plant(pl)
    q, n, m, p = pl["q"], 2 * pl["q"], pl["m"], pl["p"]
    S, E = pl["S"], pl["E"]
    has_e = bool(np.any(E))
    K1, K2, K3 = K[:, :q], K[:, q:n], K[:, n:]
    L = K2 @ np.linalg.inv(S)
    c = realize(K, plant, Feedback.POSITION)
    tol = dict(rtol=1e-10, atol=1e-10 * (1 + np.abs(L).max()) * (1 + np.abs(K).max()))
    np.testing.assert_array_equal(c.Ac, -K3)
    np.testing.assert_array_equal(c.Cc, np.eye(m))
    np.testing.assert_allclose(c.Bc[:, :q], -K1 + K3 @ L, **tol)          # Eq. (34)
    np.testing.assert_allclose(c.Dc[:, :q], -L, **tol)                    # Eq. (32)
    assert c.Bc.shape == (m, q + (p if has_e else 0))
    if has_e:
        np.testing.assert_allclose(c.Bc[:, q:], -K3 @ L @ E, **tol)
        np.testing.assert_allclose(c.Dc[:, q:], L @ E, **tol)
        assert c.measurement_kind == ("position",) * q + ("exogenous-position",) * p
        assert c.measurements[q:] == tuple(f"int({w})" for w in plant.disturbance_names)
    else:
        assert c.measurement_kind == ("position",) * q
    assert c.measurements[:q] == plant.state_names[:q]
    assert c.state_names == tuple(f"z{i + 1}" for i in range(m))


@given(data=st.data())
def test_velocity_gain_blocks_of_eq_41(data: st.DataObject) -> None:
    pl, K = data.draw(_plant_and_gain(Feedback.VELOCITY, canonical=False))
    plant, _ = _plant(pl)
    q, m, p = pl["q"], pl["m"], pl["p"]
    K1, K2, K3 = split_gain(K, Feedback.VELOCITY, q, m)
    scale = 1e-10 * (1 + np.abs(K).max())
    np.testing.assert_allclose(np.hstack([K3 @ K1, K3 @ K2, -K3]), K, rtol=0, atol=scale)   # Eq. (41)
    c = realize(K, plant, Feedback.VELOCITY)
    np.testing.assert_array_equal(c.Ac, -K3)
    np.testing.assert_array_equal(c.Cc, K3)
    has_e = bool(np.any(pl["E"]))
    assert c.measurements == plant.state_names[q:] + (plant.disturbance_names if has_e else ())
    assert c.measurement_kind == ("velocity",) * q + (("exogenous",) * p if has_e else ())
    if has_e:
        assert not np.any(c.Dc[:, q:])
    assert c.Bc.shape == (m, q + (p if has_e else 0))


def test_singular_k3_is_refused_by_the_velocity_realization() -> None:
    K = np.array([[1.0, 2.0, 0.0]])
    plant = plant_from_vertices([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]]}])
    with pytest.raises(AssumptionError, match=r"velocity realization needs K3 = -K_tv\[:, n:\] invertible "
                                              r"\(Eq\. \(41\)\); its singular values are"):
        realize(K, plant, Feedback.VELOCITY)


def test_singular_k3_is_refused_in_audit_velocity_mode() -> None:
    plant = plant_from_vertices([{"A": [[0, 1], [-1, 0]], "B": [[0, 0], [1, 1]]}])
    K = np.array([[1.0, 2.0, 1.0, 1.0], [3.0, 4.0, 2.0, 2.0]])     # K3 = -[[1, 1], [2, 2]], rank 1
    spec = DesignSpec(name="audit", plant=plant, feedback=Feedback.VELOCITY, gain=K)
    with pytest.raises(AssumptionError, match=r"K3 = -K_tv\[:, n:\] invertible"):
        audit(spec)


def test_audit_requires_a_gain() -> None:
    plant = plant_from_vertices([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]]}])
    with pytest.raises(ValueError, match=r"audit\(\) needs spec\.gain"):
        audit(DesignSpec(name="x", plant=plant, feedback=Feedback.POSITION))


@pytest.mark.parametrize("feedback", [Feedback.POSITION, Feedback.VELOCITY, Feedback.STATE])
def test_lmifb_loop_matrices_agree_with_the_contract(feedback: Feedback) -> None:
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-600, 0, -5, 5], [900, -2500, 7.5, -12.5]])
    v = {"A": A, "B": np.array([[0], [0], [0.7], [-1]]), "H": np.array([[0], [-1], [0], [5]]),
         "C": np.array([[1.0, 0, 0, 0]]), "D": np.array([[0.5]]), "G": np.array([[0.25]])}
    plant = plant_from_vertices([v, v])
    K = np.array([[-223.8343, 384.0248, 42.6896, -25.8383, -2.7703]])
    K = K[:, :4] if feedback is Feedback.STATE else K
    d = audit(DesignSpec(name="x", plant=plant, feedback=feedback, gain=K))
    mats = loop_matrices(d, 1)
    omega = 1 if feedback is Feedback.POSITION else 0
    mine_real = _realized_loop(v, d.controller, feedback, 2, True)
    mine_design = _design_loop(v, K, feedback, 0)
    for got, want in zip(mats["realized"], mine_real, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)
    for got, want in zip(mats["design"], mine_design, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)
    assert mats["realized"][0].shape[0] == mats["design"][0].shape[0] + omega


def test_controller_statespace() -> None:
    plant = plant_from_vertices([{"A": [[0, 1], [-19.6, 0]], "B": [[0], [44.4]]}],
                                names={"states": ["phi", "dphi"], "inputs": ["tau"]})
    c = realize(np.array([[778.1146, 50.2633, 62.2170]]), plant, Feedback.POSITION)   # Eq. (59)
    sys = c.statespace()
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (1, 1, 1)
    assert sys.input_labels == ["phi"]
    np.testing.assert_allclose(sys.A, [[-62.2170]])
    static = realize(np.array([[1.0, 2.0]]), plant, Feedback.STATE).statespace()
    assert static.nstates == 0
    np.testing.assert_array_equal(static.D, [[-1.0, -2.0]])
