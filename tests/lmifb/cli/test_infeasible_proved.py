"""Exit 1 "infeasible" only with a dual certificate that proofs_check proves; otherwise exit 3.

Equation numbers refer to the paper cited in README.md: the pendulum of Section V-A is polytopic (two
masses) and has no common Lyapunov matrix for alpha = 10 < |s| < r = 10.5 (LMIs (14)-(15)). Exit 1
needs exact binary64 corners (``_cli_helpers.EXACT_PENDULUM_PLANT``); the shipped example's decimal
data (9.8 / 0.5, 1 / (m l^2)) are not exact: exit 3, the rounded corners alone are proved infeasible.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from _cli_helpers import FAST, exact_pendulum, mutated, run_cli, write_design

import lmifb.synthesis
from lmifb.cli._outcomes import Outcome, outcome_of
from lmifb.errors import InfeasibleError

REGION = {"alpha": 10, "radius": 10.5}


def test_proved_infeasibility_exits_1(tmp_path):
    design = write_design(tmp_path, exact_pendulum(region=REGION))
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 1, res.err
    assert "infeasible (proved: dual certificate verified)" in res.err
    # the folder is still written: results.json with the diagnosis (tests/lmifb/cli/test_infeasible_outputs.py)
    assert json.loads((tmp_path / "out" / "results.json").read_text())["status"] == "proved"


def test_inexact_corners_are_not_proved_infeasible_exits_3(tmp_path):
    """The shipped pendulum's corners are not binary64 numbers: the certificate holds at the rounded
    corner plants only, which does not prove the design infeasible (docs/proofs.md)."""
    design = write_design(tmp_path, mutated("pendulum_position", region=REGION))
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 3, res.err
    assert "infeasible (proved" not in res.err
    assert "the LMIs at the rounded corner plants are infeasible (dual certificate verified)" in res.err
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["status"] == "not-proved" and doc["certificate"]["verdict"] == "inconclusive"
    exact = next(c for c in doc["certificate"]["checks"] if c["id"] == "infeasibility.exact-corners")
    assert exact["status"] == "inconclusive"
    assert "not exactly representable" in doc["certificate"]["scope"]


def _corrupting(find):
    def corrupted(*args, **kwargs):
        cert = find(*args, **kwargs)
        if cert is not None:
            cert = copy.deepcopy(cert)
            cert["Z0"] = (-np.array(cert["Z0"])).tolist()    # no longer positive semidefinite
            for block in cert["blocks"]:
                block["Z"] = (-np.array(block["Z"])).tolist()
        return cert
    return corrupted


def test_certificate_refused_by_proofs_check_exits_3(tmp_path, monkeypatch):
    monkeypatch.setattr(lmifb.synthesis, "find_certificate", _corrupting(lmifb.synthesis.find_certificate))
    design = write_design(tmp_path, exact_pendulum(region=REGION))
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 3, res.err
    assert "proved" not in res.err
    assert "inconclusive: the solver reported infeasibility, but no dual certificate was verified" in res.err


def test_infeasible_without_certificate_exits_3(tmp_path, monkeypatch):
    monkeypatch.setattr(lmifb.synthesis, "find_certificate", lambda *a, **k: None)
    design = write_design(tmp_path, exact_pendulum(region=REGION))
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 3, res.err
    assert "no dual certificate was found" in res.err


@pytest.mark.parametrize("certificate", [None, {}, {"schema": "lmifb/infeasibility/v1"}])
def test_unproved_infeasible_error_is_inconclusive(certificate):
    assert outcome_of(InfeasibleError("x", certificate=certificate)) is Outcome.INCONCLUSIVE
