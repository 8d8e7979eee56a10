"""Input limits in synthesis (lmifb.lmis.input_limits) and at the command line (issue 11).

Equation numbers refer to the paper cited in README.md; the argument is docs/proofs.md, "Input limits".
The bound of a synthesized design is recomputed here with numpy (``inv(X)`` at the corners of the box),
independently of the LMIs that enforced it and of the checker that proves it.
"""

from __future__ import annotations

import copy
import itertools
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import lmifb
import proofs_check
from lmifb.errors import DesignFileError
from lmifb.lmis import input_limits

sys.path.insert(0, str(Path(__file__).resolve().parent / "cli"))
from _cli_helpers import EXAMPLES, run_cli  # noqa: E402


def two_mass(feedback: str, limits: dict, objective: str = "min-gain") -> dict:
    """Two masses on springs, force on the first (m1 in [1, 2]); disturbance force on the second."""
    return {"schema": "lmifb/design/v1", "name": "two-mass",
            "plant": {"parameters": {"m1": {"min": 1.0, "max": 2.0}, "k": 4.0, "c": 0.4},
                      "A": [[0, 0, 1, 0], [0, 0, 0, 1], ["-2*k/m1", "k/m1", "-c/m1", 0], ["k", "-2*k", 0, "-c"]],
                      "B": [[0], [0], ["1/m1"], [0]], "H": [[0], [0], [0], [1]], "positions": 2},
            "output": {"C": [[1, 0, 0, 0], [0, 1, 0, 0]], "D": [[0], [0]], "G": [[0], [0]]},
            "feedback": feedback, "region": {"alpha": 0.5}, "objective": objective, "limits": limits}


def numpy_bound(doc: dict) -> float:
    """sqrt((max_corners [x; 0]' inv(X) [x; 0] + mu W) F X F') for the first input."""
    X, K = np.array(doc["lmi"]["X"]), np.array(doc["gain"]["K"])
    n, limits = doc["plant"]["n"], doc["design"]["limits"]
    box = np.array(limits.get("initial_state") or [0.0] * n)
    P = np.linalg.inv(X)
    rho = 0.0
    for signs in itertools.product((1.0, -1.0), repeat=n):
        c = np.zeros(X.shape[0])
        c[:n] = box * np.array(signs)
        rho = max(rho, float(c @ P @ c))
    rho += (doc["lmi"]["mu"] or 0.0) * (limits.get("disturbance_energy") or 0.0)
    weight = X[n, n] if doc["design"]["feedback"] == "position" else float(K[0] @ X @ K[0])
    return float(np.sqrt(rho * weight))


def certified_limit(doc: dict) -> proofs_check.Certificate:
    cert = proofs_check.verify(doc, exact=False)
    proof = next(c for c in cert.checks if c.id == "limits.u1.proof")
    assert proof.passed, proof.evidence
    return cert


@pytest.mark.parametrize("feedback", ["position", "velocity", "state"])
def test_synthesis_keeps_the_input_within_u_max_on_the_box(feedback):
    limits = {"u_max": [5.0], "initial_state": [0.1, 0.1, 0.0, 0.0]}
    doc = lmifb.synthesize(lmifb.load_design(two_mass(feedback, limits))).to_json()
    assert numpy_bound(doc) <= 5.0
    assert certified_limit(doc).verdict.value == "certified"


def test_the_constraint_is_active_for_an_hinf_design():
    """Without the set the H-inf design needs far more than u_max on the box; with it, it does not."""
    box = [0.1, 0.1, 0.0, 0.0]
    free = lmifb.synthesize(lmifb.load_design(two_mass("position", {"u_max": [50.0]}, "hinf"))).to_json()
    free["design"]["limits"] = {"u_max": [50.0], "initial_state": box}
    assert numpy_bound(free) > 50.0
    cert = proofs_check.verify(free, exact=False)
    assert next(c for c in cert.checks if c.id == "limits.u1.proof").status.value == "fail"
    limited = lmifb.synthesize(lmifb.load_design(two_mass("position", {"u_max": [50.0], "initial_state": box},
                                                          "hinf"))).to_json()
    assert numpy_bound(limited) <= 50.0
    certified_limit(limited)


def test_s_procedure_box_lmi_is_sufficient(monkeypatch):
    monkeypatch.setattr(input_limits, "MAX_CORNERS", 0)
    limits = {"u_max": [5.0], "initial_state": [0.1, 0.1, 0.05, 0.05]}
    doc = lmifb.synthesize(lmifb.load_design(two_mass("velocity", limits))).to_json()
    assert numpy_bound(doc) <= 5.0
    certified_limit(doc)


def test_disturbance_energy_bound():
    limits = {"u_max": [20.0], "disturbance_energy": 1.0}
    doc = lmifb.synthesize(lmifb.load_design(two_mass("velocity", limits, "hinf"))).to_json()
    assert doc["design"]["limits"] == limits
    assert numpy_bound(doc) <= 20.0
    certified_limit(doc)


@pytest.mark.parametrize(("limits", "objective", "match"), [
    ({"u_max": [5.0], "initial_state": [0.1, 0.1]}, "min-gain", r"\$\.limits\.initial_state: expected 4 bounds"),
    ({"u_max": [5.0], "disturbance_energy": 1.0}, "min-gain", r"disturbance_energy: .*needs the 'hinf' objective"),
    ({"initial_state": [0.1, 0.1, 0, 0]}, "min-gain", r"'u_max' is a dependency of 'initial_state'"),
    ({"u_max": [5.0], "initial_state": [-0.1, 0, 0, 0]}, "min-gain", r"initial_state\[0\]"),
])
def test_refused_limit_sets(limits, objective, match):
    with pytest.raises(DesignFileError, match=match):
        lmifb.load_design(two_mass("position", limits, objective))


def test_issue_11_suspension_alpha_12_is_not_certified(tmp_path):
    """Issue 11: alpha = 12 without a radius gave K ~ 1e9 and was certified while its own simulations
    needed ~1e5-1e6 N against u_max = 39.2 N. A run above u_max now fails ``limits.u1.simulations``."""
    doc = json.loads((EXAMPLES / "quanser_suspension_position.json").read_text())
    doc["region"] = {"alpha": 12, "radius": None, "theta_deg": None}
    doc["gain_bound"] = None   # the issue's setting: the paper's LMIs alone (the default bound gives 7e3 N)
    # the square road alone: the chirp on this loop (poles near -4e6, ||K|| ~ 1e12) takes LSODA minutes
    doc["simulations"] = [s for s in doc["simulations"] if s["disturbance"]["type"] == "square"]
    assert doc["simulations"]
    path = tmp_path / "alpha12.json"
    path.write_text(json.dumps(doc))
    outcome = run_cli([path, "--out", tmp_path / "out", "--json", "--no-pdf", "--no-html"])
    payload = outcome.json()
    assert outcome.code == 1 and payload["verdict"] == "not-certified"
    assert "limits.u1.simulations" in payload["failed"]
    check = next(c for c in payload["checks"] if c["id"] == "limits.u1.simulations")
    assert check["evidence"]["peak"] > 1e4 and "NOT PROVED" in check["title"]
    assert not any(c["id"] == "limits.u1.proof" for c in payload["checks"])   # no set: nothing claimed
    text = run_cli([path, "--out", tmp_path / "out2", "--no-pdf", "--no-html"]).out
    assert "input limit |u1| <= 39.2 N: not proved (no initial-state set stated" in text
    assert "EXCEEDS u_max" in text


def test_limits_round_trip_through_results_json():
    limits = {"u_max": [5.0], "initial_state": [0.1, 0.1, 0.0, 0.0]}
    design = lmifb.synthesize(lmifb.load_design(two_mass("state", limits)))
    doc = design.to_json()
    back = lmifb.Design.from_json(copy.deepcopy(doc))
    assert doc["design"]["limits"] == limits
    assert back.spec.initial_state == (0.1, 0.1, 0.0, 0.0) and back.spec.disturbance_energy is None


def test_report_and_cli_words_say_proved_or_not():
    import reports
    from lmifb.cli._run import summary
    from reports._content import header

    box = {"u_max": [5.0], "initial_state": [0.1, 0.1, 0.0, 0.0]}
    doc = lmifb.synthesize(lmifb.load_design(two_mass("state", box))).to_json()
    doc["certificate"] = proofs_check.verify(doc).to_json()
    assert doc["certificate"]["verdict"] == "certified"
    html = reports.render_html(doc)
    assert "|u1| ≤ 5: PROVED for x(0) in the box |x_j(0)| ≤ b_j" in html
    assert "input limit |u1| <= 5: PROVED for x(0) in the box" in summary(doc, doc["certificate"], None)

    no_set = copy.deepcopy(doc)
    no_set["design"]["limits"] = {"u_max": [5.0]}
    no_set["simulations"] = [{"name": "kick", "u": [[0.0, 7.5]], "u_command": None,
                              "metrics": {"peak_u": [7.5]}}]
    no_set["certificate"] = proofs_check.verify(no_set, exact=False).to_json()
    words = header(no_set)["limits"]
    assert words.startswith("|u1| ≤ 5: not proved (no initial-state set stated")
    assert "simulation peak 7.5 EXCEEDS the limit" in words
    assert "EXCEEDS u_max" in summary(no_set, no_set["certificate"], None)

    forged = copy.deepcopy(doc)                      # the bound passes, a simulation refutes the design
    forged["simulations"] = no_set["simulations"]
    forged["certificate"] = proofs_check.verify(forged, exact=False).to_json()
    assert "NOT proved" in header(forged)["limits"] and "PROVED for" not in header(forged)["limits"]


def test_an_inactive_limit_costs_no_hinf_performance():
    """Without a disturbance energy the level of the ellipsoid is free (sigma = 1 / rho_0), so a limit
    that the optimal design meets anyway leaves gamma at its optimum (a fixed level would not)."""
    free = lmifb.synthesize(lmifb.load_design(two_mass("position", {"u_max": [50.0]}, "hinf")))
    limits = {"u_max": [50.0], "initial_state": [1e-4, 1e-4, 0.0, 0.0]}
    limited = lmifb.synthesize(lmifb.load_design(two_mass("position", limits, "hinf")))
    assert limited.gamma == pytest.approx(free.gamma, rel=0.02)
    certified_limit(limited.to_json())
