"""Tests of proofs_check.infeasibility: exact proof of dual (Farkas) certificates of the design LMIs.

Equation numbers refer to the paper in ``../shared/paper/``. The certificates are computed here with
cvxpy directly (the theorem of alternatives written out again, independently of lmifb); the genuine
infeasibility comes from a mode the input cannot move (at -5 or -1 for a decay rate alpha) or from
polytopic plants without a common Lyapunov matrix.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import pytest
import scipy.signal
from _fixtures import augment

from proofs_check import Status, check_infeasibility
from proofs_check.infeasibility import SCHEMA


def _uncontrollable_plant():
    """Mass 1 actuated; mass 2 not coupled, ``s^2 + 6 s + 5``: uncontrollable modes -1 and -5."""
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-1, 0, -0.1, 0], [0, -5, 0, -6.0]])
    return {"A": A, "B": np.array([[0.0], [0.0], [1.0], [0.0]]), "H": np.zeros((4, 0)),
            "C": np.zeros((0, 4)), "D": np.zeros((0, 1))}


def _pendulum(m, length=0.5, g=9.8):
    return {"A": np.array([[0.0, 1.0], [-g / length, 0.0]]), "B": np.array([[0.0], [1 / (m * length ** 2)]]),
            "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 1))}


def _alternative(vertices, kind, region):
    """Solve the theorem-of-alternatives SDP: Z0, Z_{k,i} >= 0, adjoint zero, sum of traces 1."""
    aug = [augment(kind, v)[:2] for v in vertices]
    n = aug[0][0].shape[0]
    Z0 = cp.Variable((n, n), PSD=True)
    GX, GM, blocks = -Z0, 0, []
    fams = [f for f in ("alpha", "radius", "theta") if region.get(f if f != "theta" else "theta_deg") is not None]
    for i, (A, B) in enumerate(aug):
        for f in fams:
            size = n if f == "alpha" else 2 * n
            Z = cp.Variable((size, size), PSD=True)
            blocks.append((f, i, Z))
            if f == "alpha":
                Y, P = Z, 2 * region["alpha"] * Z
            elif f == "radius":
                Y, P = Z[:n, n:].T, -region["radius"] * (Z[:n, :n] + Z[n:, n:])
            else:
                th = np.radians(region["theta_deg"])
                Y, P = np.sin(th) * (Z[:n, :n] + Z[n:, n:]) + np.cos(th) * (Z[:n, n:].T - Z[:n, n:]), 0
            GX = GX + A.T @ Y.T + Y @ A + P
            GM = GM - 2 * B.T @ Y.T
    total = cp.trace(Z0) + sum(cp.trace(Z) for _, _, Z in blocks)
    prob = cp.Problem(cp.Minimize(0), [GX == 0, GM == 0, total == 1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(solver=cp.CLARABEL)
    assert prob.status == "optimal", prob.status
    return {"families": fams, "vertices": list(range(1, len(vertices) + 1)),
            "Z0": Z0.value.tolist(),
            "blocks": [{"family": f, "vertex": i + 1, "Z": (0.5 * (Z.value + Z.value.T)).tolist()}
                       for f, i, Z in blocks]}


def _doc(vertices, kind, region, certificate, objective="feasible"):
    full = {"alpha": None, "radius": None, "theta_deg": None, **region}
    return {"schema": SCHEMA, "feedback": kind, "objective": objective, "region": full,
            "plant": {"vertices": [{"A": v["A"].tolist(), "B": v["B"].tolist()} for v in vertices]},
            "certificate": certificate}


def _by_id(checks):
    return {c.id: c for c in checks}


@pytest.mark.parametrize("kind", ["position", "state"])
@pytest.mark.parametrize("alpha", [10.0, 3.0])
def test_uncontrollable_mode_certificate_is_proved(kind, alpha):
    """alpha = 10 (mode -5 and -1 too slow) and alpha = 3 (mode -1 too slow) are infeasible."""
    plant = _uncontrollable_plant()
    region = {"alpha": alpha}
    checks = _by_id(check_infeasibility(_doc([plant], kind, region, _alternative([plant], kind, region))))
    assert checks["infeasibility.scope"].status is Status.PASS
    assert checks["infeasibility.certificate"].status is Status.PASS, checks["infeasibility.certificate"]


def test_polytopic_pendulum_certificate_is_proved_with_the_sector():
    """Two masses, alpha = 2, r = 40, theta = 1 degree: no common Lyapunov matrix (robust infeasibility)."""
    vertices = [_pendulum(m) for m in (0.09, 0.11)]
    region = {"alpha": 2.0, "radius": 40.0, "theta_deg": 1.0}
    cert = _alternative(vertices, "position", region)
    checks = _by_id(check_infeasibility(_doc(vertices, "position", region, cert)))
    assert checks["infeasibility.certificate"].status is Status.PASS
    assert checks["infeasibility.certificate"].evidence["method"] == "full"


def test_z0_is_derived_from_the_blocks():
    """``Z_0`` is defined by ``G_X = 0`` from the blocks: a garbage ``Z_0`` does not matter, the
    proof (with the derived, PSD ``Z_0``) stands on the blocks alone."""
    plant = _uncontrollable_plant()
    region = {"alpha": 10.0}
    cert = _alternative([plant], "state", region)
    cert["Z0"] = (-np.array(cert["Z0"])).tolist()
    checks = _by_id(check_infeasibility(_doc([plant], "state", region, cert)))
    assert checks["infeasibility.certificate"].status is Status.PASS


@pytest.mark.parametrize("corruption", ["negated Z0 and blocks", "negated Z_alpha",
                                        "Z_alpha on a controllable mode"])
def test_corrupted_certificate_is_refused(corruption):
    plant = _uncontrollable_plant()
    region = {"alpha": 10.0}
    bad = _alternative([plant], "state", region)
    Z = np.array(bad["blocks"][0]["Z"])
    if corruption == "negated Z0 and blocks":
        bad["Z0"] = (-np.array(bad["Z0"])).tolist()
        bad["blocks"][0]["Z"] = (-Z).tolist()
    elif corruption == "negated Z_alpha":
        bad["blocks"][0]["Z"] = (-Z).tolist()
    else:
        bad["blocks"][0]["Z"] = (np.trace(Z) * np.outer([1.0, 0, 0, 0], [1.0, 0, 0, 0])).tolist()
    checks = _by_id(check_infeasibility(_doc([plant], "state", region, bad)))
    assert checks["infeasibility.certificate"].status is Status.FAIL


def _alternative_status(vertices, kind, region):
    try:
        return _alternative(vertices, kind, region)
    except AssertionError:
        return None


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_feasible_problem_never_gets_a_proved_certificate(alpha):
    """Both uncontrollable modes (-1, -5) are left of -alpha and the first mass is actuated: the
    decay rate is achievable (checked here by placing the controllable poles at -2, -3)."""
    plant = _uncontrollable_plant()
    K = scipy.signal.place_poles(np.array([[0.0, 1.0], [-1.0, -0.1]]), np.array([[0.0], [1.0]]),
                                 [-2.0, -3.0]).gain_matrix
    A_cl = plant["A"] - plant["B"] @ np.array([[K[0, 0], 0.0, K[0, 1], 0.0]])
    assert np.max(np.linalg.eigvals(A_cl).real) < -alpha
    region = {"alpha": alpha}
    found = _alternative_status([plant], "state", region)
    candidates = [found] if found is not None else []
    candidates.append({"families": ["alpha"], "vertices": [1], "Z0": np.eye(4).tolist(),
                       "blocks": [{"family": "alpha", "vertex": 1, "Z": np.eye(4).tolist()}]})
    for cert in candidates:
        checks = _by_id(check_infeasibility(_doc([plant], "state", region, cert)))
        assert checks["infeasibility.certificate"].status is not Status.PASS


def test_certificate_for_a_family_the_design_does_not_impose_is_refused():
    plant = _uncontrollable_plant()
    cert = _alternative([plant], "state", {"alpha": 10.0})
    doc = _doc([plant], "state", {"radius": 100.0}, cert)        # the design asks for a disk only
    checks = _by_id(check_infeasibility(doc))
    assert checks["infeasibility.scope"].status is Status.FAIL
    assert checks["infeasibility.scope"].evidence["not_imposed"] == ["alpha"]
    assert "infeasibility.certificate" not in checks


def test_malformed_certificate_fails_with_a_reason():
    plant = _uncontrollable_plant()
    doc = _doc([plant], "state", {"alpha": 1.0}, {"Z0": [[1.0]], "blocks": []})
    check = check_infeasibility(doc)[0]
    assert check.status is Status.FAIL and "malformed" in check.evidence["reason"]
    assert check_infeasibility({"schema": "other"})[0].status is Status.FAIL


@pytest.mark.parametrize("theta", [0.0, 90.0, 120.0, -30.0])
def test_sector_outside_0_90_is_refused(theta):
    """(16) divided by sin(theta) and the bound t <= cot(theta) are only the sector LMI for theta in
    (0, 90); a certificate elsewhere proves nothing about the design."""
    vertices = [_pendulum(m) for m in (0.09, 0.11)]
    cert = _alternative(vertices, "position", {"alpha": 2.0, "radius": 40.0, "theta_deg": 1.0})
    doc = _doc(vertices, "position", {"alpha": 2.0, "radius": 40.0, "theta_deg": theta}, cert)
    checks = _by_id(check_infeasibility(doc))
    assert checks["infeasibility.certificate"].status is Status.FAIL
    assert "outside (0, 90)" in checks["infeasibility.certificate"].evidence["reason"]


def test_a_nonzero_face_coordinate_with_zero_z_is_not_a_certificate():
    """``Z = U Y U^T`` with a rank-deficient ``U`` can vanish for a non-zero PSD ``Y``: the
    non-zero test must look at the ``Z``'s (the all-zero certificate proves nothing)."""
    from fractions import Fraction

    from proofs_check import infeasibility as inf

    plant = _uncontrollable_plant()
    doc = _doc([plant], "state", {"alpha": 10.0}, {"Z0": np.zeros((4, 4)).tolist(), "blocks": [
        {"family": "alpha", "vertex": 1, "Z": np.zeros((4, 4)).tolist()}]})
    A_list, B_list, Z0f, blocks = inf._parse(doc)
    zero = np.full((4, 4), Fraction(0), dtype=object)
    Y = np.array([[Fraction(1), Fraction(-1)], [Fraction(-1), Fraction(1)]], dtype=object)  # PSD
    ok, reason, _ = inf._verify(A_list, B_list, inf._parameters(doc), zero, [("alpha", 0, zero)], [Y])
    assert not ok and reason == "every corrected Z is zero"
    assert check_infeasibility(doc)[-1].status is Status.FAIL


@pytest.mark.parametrize("mutate", [
    lambda d: d["certificate"]["blocks"][0].update(Z=[[float("inf")] * 4] * 4),
    lambda d: d["region"].update(alpha=float("inf")),
    lambda d: d["certificate"].update(blocks="x"),
    lambda d: d.update(plant=None),
    lambda d: d["certificate"]["blocks"][0].update(vertex="a"),
    lambda d: d["certificate"].update(Z0=None),
], ids=["inf-Z", "inf-alpha", "blocks-not-a-list", "no-plant", "bad-vertex", "no-Z0"])
def test_hostile_documents_fail_without_crashing(mutate):
    plant = _uncontrollable_plant()
    doc = _doc([plant], "state", {"alpha": 10.0}, _alternative([plant], "state", {"alpha": 10.0}))
    mutate(doc)
    checks = check_infeasibility(doc)
    assert checks[-1].status is Status.FAIL
