"""Tests of proofs_check.verify (the certificate over all check families)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _fixtures import make_result, modified, quarter_car, quarter_car_parametric

import proofs_check
from proofs_check import ResultFormatError, Verdict, verify, verify_file


@pytest.fixture(scope="module")
def design():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    return make_result(vertices, "position", alpha=1.0, radius=40.0, theta=60.0, hinf=True,
                       parametric=quarter_car_parametric())


def test_all_is_sorted():
    assert proofs_check.__all__ == sorted(proofs_check.__all__)
    assert {"verify", "verify_file", "Certificate", "ResultFormatError"} <= set(proofs_check.__all__)


def test_correct_design_is_certified(design):
    cert = verify(design, grid_points=500)
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)
    families = {c.family for c in cert.checks}
    assert {"consistency", "lmi", "lmi-exact", "poles", "poles-grid", "poles-box", "hinf-grid",
            "equivalence"} <= families
    assert cert.scope.startswith("Proved for every plant with Ms in [1.5, 2.5] (the physical parameter box")
    assert "lifted coordinates 1/(Ms)" in cert.scope
    assert json.dumps(cert.to_json())


def test_corruptions_are_not_certified(design):
    X = np.array(design["lmi"]["X"])
    lam = np.linalg.eigvalsh(X)[0]
    docs = [modified(design, ["lmi", "X"], (X - 1.01 * lam * np.eye(len(X))).tolist()),
            modified(design, ["controller", "Ac", 0, 0], design["controller"]["Ac"][0][0] + 0.5),
            modified(design, ["design", "region", "alpha"], 50.0)]
    for doc in docs:
        assert verify(doc, grid_points=200, exact=False).verdict is Verdict.NOT_CERTIFIED


def test_audit_mode_runs_lyapunov(design):
    K = np.array(design["gain"]["K"])
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    audit = make_result(vertices, "position", alpha=0.8, radius=45.0, theta=65.0, hinf=True, K=K)
    cert = verify(audit, grid_points=200)
    lyap = {c.id: c for c in cert.checks if c.family == "lyapunov"}
    assert lyap["lyapunov.region"].passed
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)
    assert "Audit mode" in cert.scope


def test_audit_without_lyapunov_matrix_is_inconclusive():
    vertices = [quarter_car(ms) for ms in (0.5, 50.0)]
    K = np.array([[5.0, -3.0, 2.0, 0.1, 4.0]])
    cert = verify(make_result(vertices, "position", alpha=0.0, K=K), grid_points=200)
    region = {c.id: c for c in cert.checks}["lyapunov.region"]
    assert not region.passed and "only sampled" in region.evidence["conclusion"]


def test_verify_file(tmp_path, design):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(design))
    assert verify_file(path, grid_points=200, exact=False).verdict is Verdict.CERTIFIED
    path.write_text("{not json")
    with pytest.raises(ResultFormatError, match="not valid JSON"):
        verify_file(path)


@pytest.mark.parametrize("path, value, message", [
    (["schema"], "other/v0", "schema"),
    (["design", "feedback"], "torque", "feedback"),
    (["lmi", "X"], [[1.0]], "lmi.X"),
])
def test_malformed_document_raises(design, path, value, message):
    with pytest.raises(ResultFormatError, match=message):
        verify(modified(design, path, value))


def test_error_inside_one_family_is_inconclusive_not_a_crash(design, monkeypatch):
    import sys

    verify_module = sys.modules["proofs_check.verify"]

    original = verify_module._families

    def broken(data, grid_points, exact):
        fams = list(original(data, grid_points, exact))

        def boom():
            raise ValueError("injected failure inside a check family")

        return [(fams[0][0], boom)] + fams[1:]

    monkeypatch.setattr(verify_module, "_families", broken)
    cert = verify(design, grid_points=200, exact=False)
    assert cert.verdict is Verdict.INCONCLUSIVE
    bad = [c for c in cert.checks if c.id.endswith(".error")]
    assert len(bad) == 1 and "injected failure" in bad[0].evidence["reason"]
