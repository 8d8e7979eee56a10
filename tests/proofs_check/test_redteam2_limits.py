"""Red team, second pass: the input-limit proof (proofs_check/limits.py).

A results document of the shipped MIMO building (position feedback, hinf, limits u_max = 60 for an
initial box and a disturbance energy) is re-stated with a larger set, large enough that the limit is
FALSE for a plant of the box; the checker must then not prove it. Falsity is computed here without the
checker: the plant from the design's formulas (Python arithmetic at the physical corners), the design
loop x_tp = [x; u], u' = -K x_tp written out (Eq. (6)), then

* energy: the worst peak of |u_i| over ||w||_2^2 <= W from x(0) = 0 is sqrt(W F_i Wc F_i^T), Wc the
  controllability Gramian of (A_cl, H_tp) (energy-to-peak gain; scipy's Lyapunov solver);
* initial state: the response from a corner of the box, sampled with scipy's expm, exceeds u_max.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from proofs_check import verify

ROOT = Path(__file__).resolve().parents[2]
VERIFY = Path(sys.executable).parent / "lmifb-verify"


@pytest.fixture(scope="module")
def building(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("rt2-limits") / "out"
    subprocess.run([str(VERIFY), str(ROOT / "examples" / "mimo_building_position.json"), "--out", str(out),
                    "--no-pdf", "--no-html", "--no-simulate"], capture_output=True, timeout=120, check=True)
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def _plant(m: float, k: float, c: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3] = [-2 * k / m, k / m, 0, -2 * c / m, c / m, 0]
    A[4] = [k / m, -2 * k / m, k / m, c / m, -2 * c / m, c / m]
    A[5] = [0, k / m, -k / m, 0, c / m, -c / m]
    B = np.array([[0, 0], [0, 0], [0, 0], [1 / m, 0], [0, -1 / m], [0, 1 / m]])
    H = np.array([[0], [0], [0], [-1], [-1], [-1.0]])
    return A, B, H


def _design_loop(K: np.ndarray, m: float, k: float) -> tuple[np.ndarray, np.ndarray]:
    A, B, H = _plant(m, k)
    A_tp = np.block([[A, B], [np.zeros((2, 8))]])
    B_tp = np.vstack([np.zeros((6, 2)), np.eye(2)])
    return A_tp - B_tp @ K, np.vstack([H, np.zeros((2, 1))])


CORNERS = [(m, k) for m in (1.8, 2.2) for k in (1500.0, 2000.0)]


def _energy_to_peak(K: np.ndarray) -> float:
    worst = 0.0
    for m, k in CORNERS:
        Acl, H = _design_loop(K, m, k)
        assert np.max(np.linalg.eigvals(Acl).real) < 0
        Wc = scipy.linalg.solve_continuous_lyapunov(Acl, -H @ H.T)
        worst = max(worst, float(np.max(np.diag(Wc)[6:8])))      # F_i Wc F_i^T, F = [0 I]
    return worst


def _proof_statuses(doc: dict) -> list[str]:
    cert = verify(doc, grid_points=200)
    return [c.status.value for c in cert.checks if c.id.endswith(".proof") and c.id.startswith("limits.")]


def test_shipped_limits_are_proved_and_consistent_with_the_gramian(building: dict) -> None:
    """Control: the shipped claim is proved, and the independent energy-to-peak value respects it."""
    K = np.array(building["gain"]["K"])
    W = building["design"]["limits"]["disturbance_energy"]
    assert np.sqrt(W * _energy_to_peak(K)) < 60.0
    assert _proof_statuses(building) == ["pass", "pass"]


def test_disturbance_energy_making_the_limit_false_is_refused(building: dict) -> None:
    K = np.array(building["gain"]["K"])
    g2 = _energy_to_peak(K)
    W = (1.5 * 60.0) ** 2 / g2              # some plant of the box then reaches |u| = 90 > 60
    doc = copy.deepcopy(building)
    doc["design"]["limits"]["disturbance_energy"] = W
    assert all(s != "pass" for s in _proof_statuses(doc))
    assert verify(doc, grid_points=200).verdict.value != "certified"


def test_initial_box_making_the_limit_false_is_refused(building: dict) -> None:
    K = np.array(building["gain"]["K"])
    Acl, _ = _design_loop(K, 1.8, 2000.0)
    corner = np.array([1.0, -1.0, 1.0, 0, 0, 0, 0, 0])        # x(0) at a corner, u(0) = 0
    ts = np.linspace(0.0, 0.5, 501)
    peak = max(float(np.max(np.abs((scipy.linalg.expm(Acl * t) @ corner)[6:8]))) for t in ts)
    scale = 2.0 * 60.0 / peak                                  # the sampled response reaches 120 > 60
    doc = copy.deepcopy(building)
    doc["design"]["limits"]["initial_state"] = [scale, scale, scale, 0, 0, 0]
    doc["design"]["limits"]["disturbance_energy"] = 0
    assert all(s != "pass" for s in _proof_statuses(doc))
