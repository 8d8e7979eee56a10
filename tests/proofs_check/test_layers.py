"""The floating-point and exact LMI layers decide one statement: one layer's proof settles what the
other could not decide, and nothing else changes (proofs_check._layers)."""

from __future__ import annotations

import dataclasses
import importlib

import pytest
from _fixtures import make_result, quarter_car, quarter_car_parametric

from proofs_check import Verdict, verify
from proofs_check._check import Check, Status
from proofs_check._layers import reconcile_lmi_layers


def _c(cid: str, family: str, status: Status) -> Check:
    return Check(id=cid, family=family, title=cid, status=status, margin=0.0, tolerance=1.0)


@pytest.mark.parametrize("own, twin, expected", [
    (("lmi.hinf.v1", "lmi"), ("lmi-exact.hinf.v1", "lmi-exact"), Status.PASS),
    (("lmi-exact.alpha.v2", "lmi-exact"), ("lmi.alpha.v2", "lmi"), Status.PASS),
    (("lmi.X", "lmi"), ("lmi-exact.X", "lmi-exact"), Status.PASS),
])
def test_an_undecided_check_is_decided_by_its_passing_twin(own, twin, expected):
    out = reconcile_lmi_layers([_c(*own, Status.INCONCLUSIVE), _c(*twin, Status.PASS)])
    assert out[0].status is expected and out[0].evidence["decided_by"] == twin[0]
    assert out[1].status is Status.PASS


@pytest.mark.parametrize("own_status, twin_status", [
    (Status.FAIL, Status.PASS),                  # a refutation is never overridden
    (Status.INCONCLUSIVE, Status.INCONCLUSIVE),  # two undecided layers prove nothing
    (Status.INCONCLUSIVE, Status.FAIL),
])
def test_nothing_else_changes(own_status, twin_status):
    checks = [_c("lmi.radius.v1", "lmi", own_status), _c("lmi-exact.radius.v1", "lmi-exact", twin_status)]
    assert reconcile_lmi_layers(checks) == checks


@pytest.mark.parametrize("own, twin", [
    (("lmi.hinf.v1", "lmi"), ("lmi-exact.hinf.v2", "lmi-exact")),        # another vertex
    (("lmi.alpha.v1", "lmi"), ("lmi-exact.radius.v1", "lmi-exact")),     # another LMI
    (("lyapunov.alpha.v1", "lyapunov"), ("lmi-exact.alpha.v1", "lmi-exact")),  # audit analysis LMIs
    (("lmi.gain", "lmi"), ("lmi-exact.gain", "lmi-exact")),              # K X is not the stored M
    (("lmi.hinf.v1", "lyapunov"), ("lmi-exact.hinf.v1", "lmi-exact")),   # id alone is not enough
])
def test_only_the_same_statement_is_a_twin(own, twin):
    checks = [_c(*own, Status.INCONCLUSIVE), _c(*twin, Status.PASS)]
    assert reconcile_lmi_layers(checks)[0].status is Status.INCONCLUSIVE


@pytest.fixture(scope="module")
def design():
    vertices = [quarter_car(ms) for ms in (1.5, 2.5)]
    return make_result(vertices, "position", alpha=1.0, radius=40.0, theta=60.0, hinf=True,
                       parametric=quarter_car_parametric())


def _undecided_float_layer(monkeypatch):
    """The floating-point layer as if its error bounds were too wide to decide anything."""
    lmi = importlib.import_module("proofs_check.lmi")
    original = lmi.check_lmis

    def undecided(data):
        return [dataclasses.replace(c, status=Status.INCONCLUSIVE) for c in original(data)]

    monkeypatch.setattr(lmi, "check_lmis", undecided)


def test_verify_certifies_through_the_exact_layer(design, monkeypatch):
    _undecided_float_layer(monkeypatch)
    cert = verify(design, grid_points=200, exact=True)
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)
    floats = [c for c in cert.checks if c.family == "lmi"]
    assert floats and all(c.evidence["decided_by"].startswith("lmi-exact.") for c in floats)


def test_without_the_exact_layer_the_undecided_float_layer_stays_undecided(design, monkeypatch):
    _undecided_float_layer(monkeypatch)
    cert = verify(design, grid_points=200, exact=False)
    assert cert.verdict is Verdict.INCONCLUSIVE
    assert any(c.startswith("lmi.") for c in cert.inconclusive)
