"""Family ``limits`` of proofs_check: input limits proved by the invariant ellipsoid, refuted by simulations.

Equation numbers refer to the paper in ``../shared/paper/``; the argument is docs/proofs.md, "Input
limits". Every expectation is computed here independently with numpy (``inv(X)``, the corners of the
box written out), never by calling the checker a second way; every check is shown to fail when the
property is broken.
"""

from __future__ import annotations

import copy
import itertools
from fractions import Fraction

import numpy as np
import pytest
from _fixtures import make_result, quarter_car, spring_chain

import proofs_check
from proofs_check import limits as limits_module
from proofs_check._check import Status
from proofs_check._data import ResultFormatError, parse_result
from proofs_check.limits import check_limits


@pytest.fixture(scope="module")
def designs() -> dict[str, dict]:
    """H-inf + decay-rate designs of a polytopic quarter car (position, velocity) and a chain (state)."""
    cars = [quarter_car(1.5), quarter_car(2.5)]
    chain = [spring_chain([1.0, 2.0])]
    return {"position": make_result(cars, "position", alpha=0.5, hinf=True),
            "velocity": make_result(cars, "velocity", alpha=0.5, hinf=True),
            "state": make_result(chain, "state", alpha=0.5, hinf=True)}


def _expected_bound(doc: dict, box: list[float], energy: float) -> float:
    """sqrt((max over the corners of [x; 0]' inv(X) [x; 0] + mu W) * F X F') with numpy."""
    X = np.array(doc["lmi"]["X"])
    K = np.array(doc["gain"]["K"])
    n, kind = doc["plant"]["n"], doc["design"]["feedback"]
    P = np.linalg.inv(X)
    rho0 = 0.0
    for signs in itertools.product((1.0, -1.0), repeat=n):
        c = np.zeros(X.shape[0])
        c[:n] = np.array(signs) * np.array(box)
        rho0 = max(rho0, float(c @ P @ c))
    weight = X[n, n] if kind == "position" else float(K[0] @ X @ K[0])
    return float(np.sqrt((rho0 + doc["lmi"]["mu"] * energy) * weight))


def _with_limits(doc: dict, **limits) -> dict:
    out = copy.deepcopy(doc)
    out["design"]["limits"] = limits
    return out


def _by_id(checks):
    return {c.id: c for c in checks}


@pytest.mark.parametrize("kind", ["position", "velocity", "state"])
def test_bound_is_the_invariant_ellipsoid_bound_and_decides_u_max(designs, kind):
    doc = designs[kind]
    n = doc["plant"]["n"]
    box = [0.01 * (j + 1) for j in range(n)]
    energy = 0.3
    expected = _expected_bound(doc, box, energy)
    above = _by_id(check_limits(parse_result(_with_limits(doc, u_max=[expected * (1 + 1e-6)],
                                                          initial_state=box, disturbance_energy=energy))))
    proof = above["limits.u1.proof"]
    assert proof.status is Status.PASS
    assert proof.evidence["bound"] == pytest.approx(expected, rel=1e-7)
    assert proof.evidence["corners"] == 2 ** (n - 1)
    below = _by_id(check_limits(parse_result(_with_limits(doc, u_max=[expected * (1 - 1e-6)],
                                                          initial_state=box, disturbance_energy=energy))))
    assert below["limits.u1.proof"].status is Status.FAIL


def test_a_larger_box_or_energy_breaks_the_proof(designs):
    doc = designs["position"]
    box = [0.01, 0.02, 0.0, 0.0]
    u = _expected_bound(doc, box, 0.0) * 1.01
    assert check_limits(parse_result(_with_limits(doc, u_max=[u], initial_state=box)))[0].passed
    wider = check_limits(parse_result(_with_limits(doc, u_max=[u], initial_state=[0.02, 0.02, 0.0, 0.0])))
    assert wider[0].status is Status.FAIL
    energy = check_limits(parse_result(_with_limits(doc, u_max=[u], initial_state=box, disturbance_energy=1.0)))
    assert energy[0].status is Status.FAIL


def test_zero_box_and_energy_only(designs):
    doc = designs["velocity"]
    expected = _expected_bound(doc, [0.0] * 4, 0.5)
    check = check_limits(parse_result(_with_limits(doc, u_max=[2 * expected], disturbance_energy=0.5)))[0]
    assert check.passed and check.evidence["rho0"] == 0.0
    assert check.evidence["bound"] == pytest.approx(expected, rel=1e-7)


def test_norm_bound_beyond_the_corner_limit_is_an_upper_bound(designs, monkeypatch):
    doc = designs["position"]
    box = [0.01, 0.02, 0.03, 0.04]
    exact = _expected_bound(doc, box, 0.0)
    monkeypatch.setattr(limits_module, "MAX_CORNER_STATES", 2)
    check = check_limits(parse_result(_with_limits(doc, u_max=[1e9], initial_state=box)))[0]
    assert check.evidence["corners"] == 0 and "no corner enumeration" in check.evidence["method"]
    assert check.evidence["bound"] >= exact


def test_audit_mode_and_missing_hinf_level_are_not_proved(designs):
    doc = _with_limits(designs["position"], u_max=[1e9], initial_state=[0.01] * 4)
    audit = copy.deepcopy(doc)
    audit["lmi"], audit["design"]["mode"] = None, "audit"
    check = check_limits(parse_result(audit))[0]
    assert check.status is Status.FAIL and "audit mode" in check.evidence["reason"]
    no_mu = _with_limits(designs["position"], u_max=[1e9], disturbance_energy=1.0)
    no_mu["lmi"]["mu"] = no_mu["lmi"]["gamma"] = None
    check = check_limits(parse_result(no_mu))[0]
    assert check.status is Status.FAIL and "LMI (12)" in check.evidence["reason"]


def test_a_forged_small_x_passes_the_bound_but_never_the_certificate(designs):
    """The bound is only as good as X: the LMI checks must hold too (the verdict needs all of them)."""
    doc = designs["position"]
    u = _expected_bound(doc, [0.0] * 4, 1.0) * 0.5     # V(t) <= mu W: the bound scales with X
    forged = _with_limits(doc, u_max=[u], disturbance_energy=1.0)
    forged["lmi"]["X"] = (np.array(doc["lmi"]["X"]) * 1e-6).tolist()
    forged["lmi"]["M"] = (np.array(doc["lmi"]["M"]) * 1e-6).tolist()
    cert = proofs_check.verify(forged, exact=False)
    assert _by_id(cert.checks)["limits.u1.proof"].passed            # the ellipsoid arithmetic alone
    assert cert.verdict.value != "certified"                        # but X is no longer a certificate


def _run(name: str, u: list[list[float]], *, command=None, peak=None) -> dict:
    return {"name": name, "u": u, "u_command": command,
            "metrics": {"peak_u": peak if peak is not None else [float(np.max(np.abs(u)))]}}


def test_no_set_gives_no_proof_and_says_so(designs):
    doc = _with_limits(designs["position"], u_max=[10.0])
    doc["simulations"] = [_run("calm", [[0.0, 3.0, -9.0]])]
    checks = _by_id(check_limits(parse_result(doc)))
    assert set(checks) == {"limits.u1.simulations"}
    assert checks["limits.u1.simulations"].passed
    assert "NOT PROVED" in checks["limits.u1.simulations"].title
    doc["simulations"] = None
    assert check_limits(parse_result(doc)) == []


def test_a_simulation_above_u_max_fails(designs):
    doc = _with_limits(designs["position"], u_max=[10.0])
    doc["simulations"] = [_run("calm", [[0.0, 3.0]]), _run("kick", [[0.0, -12.5, 4.0]])]
    check = _by_id(check_limits(parse_result(doc)))["limits.u1.simulations"]
    assert check.status is Status.FAIL
    assert check.evidence["worst_run"] == "kick" and check.evidence["peak"] == 12.5
    assert proofs_check.verify(doc, exact=False).verdict.value == "not-certified"


def test_saturated_runs_compare_the_commanded_input(designs):
    doc = _with_limits(designs["position"], u_max=[10.0])
    doc["simulations"] = [_run("saturated", [[0.0, 10.0, -10.0]], command=[[0.0, 30.0, -10.0]], peak=[0.0])]
    assert check_limits(parse_result(doc))[0].status is Status.FAIL


def test_traces_moved_out_of_results_json_use_the_stored_peak(designs):
    doc = _with_limits(designs["position"], u_max=[10.0])
    doc["simulations"] = [{"name": "slim", "traces": {"file": "simulations.npz", "sha256": "0", "keys": []},
                           "metrics": {"peak_u": [11.0]}}]
    assert check_limits(parse_result(doc))[0].status is Status.FAIL


def test_a_proved_limit_still_fails_on_a_simulation_above_it(designs):
    doc = designs["position"]
    box = [0.01, 0.02, 0.0, 0.0]
    u = _expected_bound(doc, box, 0.0) * 1.01
    doc = _with_limits(doc, u_max=[u], initial_state=box)
    doc["simulations"] = [_run("outside the set", [[0.0, 2 * u]])]
    checks = _by_id(check_limits(parse_result(doc)))
    assert checks["limits.u1.proof"].passed and checks["limits.u1.simulations"].status is Status.FAIL


def test_malformed_limits_are_a_format_error(designs):
    doc = _with_limits(designs["position"], u_max=[10.0], initial_state=[0.1, 0.1])
    with pytest.raises(ResultFormatError, match=r"design\.limits\.initial_state: expected 4"):
        check_limits(parse_result(doc))
    doc = _with_limits(designs["position"], u_max=[10.0], disturbance_energy=-1)
    with pytest.raises(ResultFormatError, match="disturbance_energy: must be a finite number >= 0"):
        check_limits(parse_result(doc))


def _exact_quadratic(X: np.ndarray, c: np.ndarray) -> Fraction:
    """c' X^-1 c in exact rational arithmetic (Gauss-Jordan on the stored floats)."""
    n = len(c)
    A = [[Fraction(float(X[i][j])) for j in range(n)] + [Fraction(float(c[i]))] for i in range(n)]
    for k in range(n):
        piv = next(r for r in range(k, n) if A[r][k] != 0)
        A[k], A[piv] = A[piv], A[k]
        for r in range(n):
            if r != k and A[r][k] != 0:
                f = A[r][k] / A[k][k]
                A[r] = [a - f * b for a, b in zip(A[r], A[k], strict=True)]
    y = [A[i][n] / A[i][i] for i in range(n)]
    return sum((Fraction(float(c[i])) * y[i] for i in range(n)), Fraction(0))


@pytest.mark.parametrize("spread", [1.0, 1e4, 1e7])
def test_rho0_is_rigorous_for_an_ill_conditioned_x(designs, spread):
    """X in mixed units (metres next to newtons: cond(X) up to 1e28 here): the checker's rho_0 is an upper
    bound of the exact maximum and within 1e-9 of it."""
    doc = copy.deepcopy(designs["position"])
    X = np.array(doc["lmi"]["X"])
    scale = np.geomspace(1 / spread, spread, X.shape[0])
    doc["lmi"]["X"] = (X * np.outer(scale, scale)).tolist()
    box = [0.3, 0.2, 0.1, 0.05]
    doc["design"]["limits"] = {"u_max": [1e30], "initial_state": box}
    check = check_limits(parse_result(doc))[0]
    Xs = np.array(doc["lmi"]["X"])
    Xs = (Xs + Xs.T) / 2
    exact = max(_exact_quadratic(Xs, np.concatenate([np.array(s) * box, [0.0]]))
                for s in itertools.product((1.0, -1.0), repeat=4))
    assert check.evidence["rho0"] >= exact
    assert check.evidence["rho0"] == pytest.approx(float(exact), rel=1e-9)
