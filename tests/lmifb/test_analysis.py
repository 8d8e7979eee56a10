"""lmifb.analyze: the sampled and certified ends of the worst case of a given gain.

The expectations are computed here independently: the Quanser suspension of Eqs. (61)-(62) written out
from its physical parameters (not evaluated by lmifb), eigenvalues with numpy and the H-infinity norm on
a dense frequency grid. Equation numbers refer to the paper cited in README.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import lmifb
from lmifb.analysis import Bound, WorstCase, analyze

ROOT = Path(__file__).resolve().parents[2]
SUSPENSION = ROOT / "examples" / "quanser_suspension_position.json"


def suspension_loop(Ms: float, K: np.ndarray):
    """Closed loop (Eq. (6)) of the position-feedback augmentation (Eqs. (19)-(20)), from scratch."""
    Mus, ks, kus, bs, bus = 1.0, 900.0, 2500.0, 7.5, 5.0
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / Ms, 0, -bs / Ms, bs / Ms],
                  [ks / Mus, -kus / Mus, bs / Mus, -(bs + bus) / Mus]])
    B = np.array([[0], [0], [1 / Ms], [-1 / Mus]])
    H = np.array([[0], [-1], [0], [bus / Mus]])
    A_tp = np.block([[A, B], [np.zeros((1, 5))]])
    B_tp = np.vstack([np.zeros((4, 1)), np.eye(1)])
    C_tp = np.hstack([np.eye(2, 4), np.zeros((2, 1))])
    return A_tp - B_tp @ K, np.vstack([H, np.zeros((1, 1))]), C_tp


def dense_worst(K: np.ndarray) -> dict[str, float]:
    """Dense sampling of Ms (401 points) and of the frequency (4000 points, log-spaced)."""
    omegas = np.logspace(-1, 3, 4000)
    worst = {"hinf": 0.0, "decay-rate": np.inf, "spectral-radius": 0.0}
    for Ms in np.linspace(1.455, 2.45, 401):
        A, H, C = suspension_loop(Ms, K)
        lam = np.linalg.eigvals(A)
        worst["decay-rate"] = min(worst["decay-rate"], -np.max(lam.real))
        worst["spectral-radius"] = max(worst["spectral-radius"], np.max(np.abs(lam)))
        for w in omegas[::4]:
            G = C @ np.linalg.solve(1j * w * np.eye(5) - A, H)
            worst["hinf"] = max(worst["hinf"], np.linalg.norm(G, 2))
    return worst


@pytest.fixture(scope="module")
def suspension():
    design = lmifb.synthesize(lmifb.load_design(SUSPENSION))
    return design, analyze(design, starts=8)


def test_lower_is_below_the_dense_worst_case_which_is_below_every_certificate(suspension) -> None:
    design, wc = suspension
    dense = dense_worst(design.K)
    assert {b.quantity for b in wc.bounds} == {"hinf", "decay-rate", "spectral-radius"}
    for b in wc.bounds:
        d = dense[b.quantity]
        assert b.quadratic is not None and b.parameter_dependent is not None
        for certified in (b.quadratic, b.parameter_dependent):
            lo, hi = b.interval(certified)
            assert lo <= hi
            # dense sample <= true worst <= certificate (largest) / certificate <= true <= dense
            if b.worst_is_largest:
                assert d <= hi, (b.quantity, lo, d, hi)
            else:
                assert lo <= d, (b.quantity, lo, d, hi)
        # the search is at least as good as the dense grid (it optimizes the exact quantity)
        if b.worst_is_largest:
            assert b.sampled >= d * (1 - 1e-3)
        else:
            assert b.sampled <= d * (1 + 1e-3)


def test_the_parameter_dependent_bound_is_never_worse_than_the_common_x(suspension) -> None:
    _, wc = suspension
    for b in wc.bounds:
        if b.worst_is_largest:
            assert b.parameter_dependent <= b.quadratic
        else:
            assert b.parameter_dependent >= b.quadratic
        assert b.ratio(b.parameter_dependent) <= b.ratio(b.quadratic)
    assert wc.bound("hinf").quadratic <= design_gamma(wc) * (1 + 1e-6)


def design_gamma(wc: WorstCase) -> float:
    return wc.bound("hinf").spec


def test_the_worst_parameters_are_reported_in_physical_units(suspension) -> None:
    _, wc = suspension
    assert wc.space == "box"
    for b in wc.bounds:
        assert set(b.where) == {"Ms"} and 1.455 <= b.where["Ms"] <= 2.45


def test_worst_case_round_trips_through_json(suspension) -> None:
    _, wc = suspension
    text = json.dumps(wc.to_json(), allow_nan=False)
    again = WorstCase.from_json(json.loads(text))
    assert again.bounds == wc.bounds and again.name == wc.name
    assert wc.to_json()["bounds"][0]["ratio_parameter_dependent"] == wc.bounds[0].ratio(
        wc.bounds[0].parameter_dependent)
    with pytest.raises(ValueError, match="schema"):
        WorstCase.from_json({"schema": "other"})
    with pytest.raises(KeyError, match="no bound for 'sector-angle'"):
        wc.bound("sector-angle")


def test_every_certificate_is_proved_by_proofs_check(suspension) -> None:
    from proofs_check.pdlf import verify_certificates
    design, wc = suspension
    checks = verify_certificates(design.to_json(), list(wc.certificates))
    assert checks and all(c.passed for c in checks)


def oscillator_design() -> lmifb.Design:
    """Open loop (K = 0) of a unit mass with spring k in [1, 4] and damper 0.4: Hurwitz on the whole
    polytope but without a common quadratic Lyapunov function (A_1 A_2 has a negative eigenvalue)."""
    vertices = [{"A": [[0.0, 1.0], [-k, -0.4]], "B": [[0.0], [1.0]]} for k in (1.0, 4.0)]
    plant = lmifb.plant_from_vertices(vertices, positions=1)
    spec = lmifb.DesignSpec(name="oscillator", plant=plant, feedback=lmifb.Feedback.STATE,
                            gain=np.zeros((1, 2)), gain_source="audit")
    return lmifb.audit(spec)


def test_parameter_dependent_certificate_where_the_common_x_fails() -> None:
    wc = analyze(oscillator_design(), starts=8)
    assert wc.space == "simplex"
    decay = wc.bound("decay-rate")
    assert decay.quadratic is None                       # no common X, even for alpha = 0
    assert decay.parameter_dependent is not None and 0 < decay.parameter_dependent <= 0.2 + 1e-9
    assert abs(decay.sampled - 0.2) < 1e-6               # Re(lambda) = -c/2 at every k
    assert decay.ratio(None) is None and decay.ratio(decay.parameter_dependent) >= 1


def test_analyze_reads_results_and_design_documents(tmp_path, suspension) -> None:
    design, wc = suspension
    path = tmp_path / "results.json"
    path.write_text(json.dumps(design.to_json()))
    again = analyze(path, starts=8, exact=False)
    assert [b.quantity for b in again.bounds] == [b.quantity for b in wc.bounds]
    assert again.bound("hinf").sampled == pytest.approx(wc.bound("hinf").sampled, rel=1e-9)


def test_bound_margin_and_interval() -> None:
    b = Bound("decay-rate", "alpha", False, sampled=10.0, where={}, quadratic=9.0,
              parameter_dependent=9.9, spec=8.0)
    assert b.interval(b.quadratic) == (9.0, 10.0) and b.margin == 2.0
    assert b.ratio(b.parameter_dependent) == pytest.approx(10.0 / 9.9)
