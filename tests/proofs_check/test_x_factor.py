"""Tests of factored Lyapunov certificates (results.json ``lmi.X_factor``: ``X = V V^T`` exactly).

Equation numbers refer to the paper in ``../shared/paper/``. The designs are nominal plants (the random
mechanical plants of benchmarks/riccati_campaign.py, rebuilt here) on whose LMIs every Clarabel start
fails (infeasible without a certificate, or solver_error), so synthesis falls back to the pole-placement
point of lmifb/_placement.py; its eigenvector Lyapunov matrix is too ill-conditioned to be stored
rounded: rounded to binary64 it does not even stay positive definite (shown below without the factor). The expectations come from the checker's own
exact layer and from numpy, never from the synthesis' self-check.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

import proofs_check
from lmifb import DesignSpec, Feedback, Objective, Region, plant_from_vertices, synthesize
from lmifb.result import Design
from proofs_check._data import ResultFormatError, parse_result


def _spd(rng, q, lo, hi):
    Q, _ = np.linalg.qr(rng.normal(size=(q, q)))
    return (Q * np.exp(rng.uniform(np.log(lo), np.log(hi), q))) @ Q.T


def _campaign_plant(seed: int):
    rng = np.random.default_rng(seed)
    q, m = int(rng.integers(1, 6)), int(rng.integers(1, 3))
    M, K, Dmp = _spd(rng, q, 0.1, 10.0), _spd(rng, q, 0.1, 100.0), _spd(rng, q, 1e-2, 10.0)
    F, Ew = rng.uniform(-2, 2, (q, m)), rng.uniform(-2, 2, (q, 1))
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-Minv @ K, -Minv @ Dmp]])
    B, H = np.vstack([np.zeros((q, m)), Minv @ F]), np.vstack([np.zeros((q, 1)), Minv @ Ew])
    C = np.zeros((1 + m, 2 * q))
    C[0, 0] = 1.0
    D = np.vstack([np.zeros((1, m)), 0.1 * np.eye(m)])
    plant = plant_from_vertices([{"A": A, "B": B, "H": H, "C": C, "D": D, "G": np.zeros((1 + m, 1))}], positions=q)
    return plant, float(max(1.0, np.max(np.abs(np.linalg.eigvals(A)))))


def _placed(seed: int, alpha_over_rho: float, objective: Objective, sector: bool = False) -> dict:
    plant, rho = _campaign_plant(seed)
    a = alpha_over_rho * rho
    region = Region(alpha=a, radius=4 * a + 2 * rho, theta_deg=60.0) if sector else Region(alpha=a)
    spec = DesignSpec(name="factored", plant=plant, feedback=Feedback.POSITION, region=region,
                      objective=objective)
    design = synthesize(spec, solver="CLARABEL")
    assert design.solver is not None and design.solver.name == "place_poles"
    assert design.X_factor is not None, "expected the factored placement point"
    return json.loads(json.dumps(design.to_json()))


@pytest.fixture(scope="module")
def factored_doc() -> dict:
    """Seed 4, decay rate 10 rho = 254.8, disk and 60 degree sector, feasible: a 10-state augmented
    loop with ||K|| ~ 1e13."""
    return _placed(4, 10.0, Objective.FEASIBLE, sector=True)


def test_a_factored_hinf_bound_is_proved() -> None:
    """Seed 12, H-inf with decay rate 0.3 rho: LMI (12) at the placed point's mu (not optimized)."""
    doc = _placed(12, 0.3, Objective.HINF)
    checks = _lmi_checks(proofs_check.verify(doc))
    assert checks["lmi-exact.hinf.v1"].passed and checks["lmi.hinf.v1"].passed
    assert doc["lmi"]["mu"] > 0 and doc["lmi"]["gamma"] ** 2 >= doc["lmi"]["mu"] * (1 - 1e-12)


def _lmi_checks(cert):
    return {c.id: c for c in cert.checks if c.id.startswith(("lmi.", "lmi-exact.", "consistency."))}


def test_the_factored_certificate_proves_every_lmi(factored_doc) -> None:
    cert = proofs_check.verify(copy.deepcopy(factored_doc))
    checks = _lmi_checks(cert)
    assert "lmi-exact.gain" in checks and "consistency.X-factor" in checks
    exact = [c for i, c in checks.items() if i.startswith("lmi-exact.")]
    assert exact and all(c.passed for c in exact), [(c.id, c.status.value) for c in exact if not c.passed]
    assert all(c.passed for c in checks.values()), [(c.id, c.status.value) for c in checks.values() if not c.passed]
    V = np.array(factored_doc["lmi"]["X_factor"])
    assert np.linalg.cond(V @ V.T) > 1e12          # no rounded X of this conditioning would do


def test_without_the_factor_the_rounded_x_proves_nothing(factored_doc) -> None:
    doc = copy.deepcopy(factored_doc)
    del doc["lmi"]["X_factor"]
    checks = _lmi_checks(proofs_check.verify(doc))
    assert checks["lmi-exact.X"].status.value == "fail"          # the rounded X is not positive definite
    assert checks["lmi-exact.gain"].status.value == "fail"


def test_a_factor_that_is_not_the_stored_x_is_refused(factored_doc) -> None:
    doc = copy.deepcopy(factored_doc)
    doc["lmi"]["X_factor"] = (2.0 * np.array(doc["lmi"]["X_factor"])).tolist()
    cert = proofs_check.verify(doc)
    assert cert.verdict.value != "certified"
    assert not _lmi_checks(cert)["consistency.X-factor"].passed


def test_a_consistent_but_wrong_factor_fails_the_lmis(factored_doc) -> None:
    """A forger who rewrites X as V V^T for a V of their own: the proofs use that V and fail."""
    doc = copy.deepcopy(factored_doc)
    n = len(doc["lmi"]["X"])
    V = np.eye(n)
    doc["lmi"]["X_factor"], doc["lmi"]["X"] = V.tolist(), (V @ V.T).tolist()
    cert = proofs_check.verify(doc)
    assert cert.verdict.value == "not-certified"
    assert _lmi_checks(cert)["consistency.X-factor"].passed
    assert any(c.status.value == "fail" for i, c in _lmi_checks(cert).items() if i.startswith("lmi-exact."))


def test_the_factor_survives_the_round_trip(factored_doc) -> None:
    again = Design.from_json(copy.deepcopy(factored_doc)).to_json()
    assert again["lmi"]["X_factor"] == factored_doc["lmi"]["X_factor"]
    assert json.loads(json.dumps(again))["lmi"] == factored_doc["lmi"]


def test_a_factor_with_a_parameter_dependent_certificate_is_a_format_error(factored_doc) -> None:
    doc = copy.deepcopy(factored_doc)
    doc["lmi"]["certificate"] = "parameter-dependent"
    with pytest.raises(ResultFormatError, match=r"\$\.lmi\.X_factor"):
        parse_result(doc)


@pytest.mark.parametrize("bad", [[[1.0]], [[float("nan")] * 3] * 3, "V"])
def test_a_malformed_factor_is_a_format_error(factored_doc, bad) -> None:
    doc = copy.deepcopy(factored_doc)
    doc["lmi"]["X_factor"] = bad
    with pytest.raises(ResultFormatError, match=r"\$\.lmi\.X_factor"):
        parse_result(doc)
