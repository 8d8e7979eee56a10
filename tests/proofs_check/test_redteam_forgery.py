"""Red-team forgeries of certified results documents (pendulum, position feedback; Quanser
suspension, velocity feedback, Theorems 1-2).

Equation numbers refer to the paper in ``../shared/paper/``. Each base document is produced once by
``lmifb-verify`` on a shipped example and is certified; each test edits it and asserts that
``proofs_check.verify`` does not certify the edit. The falsity of each forged claim is shown here with
numpy alone (eigenvalues of the stored design loop, or of the loop wired from the stored controller
matrices), never by asking the checker. The relabelled controller kinds at the end were certified
until ``consistency.kinds`` (proofs_check/names.py) compared the labels with ``design.feedback``.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from lmifb.cli import verify_main
from proofs_check import Verdict, verify

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _certified(example: str, tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp(example)
    code = verify_main([str(EXAMPLES / f"{example}.json"), "--out", str(out), "--no-pdf", "--no-html",
                        "--no-simulate"])
    assert code == 0
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    return _certified("pendulum_position", tmp_path_factory)


@pytest.fixture(scope="module")
def suspension(tmp_path_factory):
    return _certified("quanser_suspension_velocity", tmp_path_factory)


def _edit(doc, change):
    out = copy.deepcopy(doc)
    change(out)
    return out


def _design_poles(doc):
    """numpy eigenvalues of A_aug - B_aug K at every stored augmented vertex."""
    K = np.array(doc["gain"]["K"])
    return [np.linalg.eigvals(np.array(v["A"]) - np.array(v["B"]) @ K) for v in doc["augmented"]["vertices"]]


def _wired_poles(doc, measured):
    """Eigenvalues of plant + stored (Ac, Bc, Cc, Dc) with the controller reading ``measured`` (a
    row selection of the plant state: positions for a position controller, velocities for a velocity
    one; measured disturbances are left out, they do not change the spectrum)."""
    c = doc["controller"]
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.array(c[k], float)) for k in ("Ac", "Bc", "Cc", "Dc"))
    out = []
    for v in doc["plant"]["vertices"]:
        A, B = np.array(v["A"]), np.array(v["B"])
        Cy = np.eye(A.shape[0])[measured]
        Bc_y, Dc_y = Bc[:, :len(measured)], Dc[:, :len(measured)]
        out.append(np.linalg.eigvals(np.block([[A + B @ Dc_y @ Cy, B @ Cc], [Bc_y @ Cy, Ac]])))
    return out


def test_premise_the_bases_are_certified_and_their_loops_are_what_they_claim(pendulum, suspension):
    assert verify(pendulum).verdict is Verdict.CERTIFIED
    assert verify(suspension).verdict is Verdict.CERTIFIED
    for lam in _design_poles(pendulum) + _wired_poles(pendulum, [0]):
        assert lam.real.max() < -2.0 and np.abs(lam).max() < 40.0
    for lam in _design_poles(suspension) + _wired_poles(suspension, [2, 3]):
        assert lam.real.max() < -6.0 and np.abs(lam).max() < 45.0


def _sector_violation(lam, theta_deg):
    return float(np.max(np.abs(lam.imag) - math.tan(math.radians(theta_deg)) * -lam.real))


REGION_FORGERIES = {
    "alpha 2 -> 3": (lambda d: d["design"]["region"].update(alpha=3.0),
                     lambda lam: lam.real.max() > -3.0),
    "alpha 2 -> 2.3": (lambda d: d["design"]["region"].update(alpha=2.3),
                       lambda lam: lam.real.max() > -2.3),
    "radius 40 -> 7.0": (lambda d: d["design"]["region"].update(radius=7.0),
                         lambda lam: np.abs(lam).max() > 7.0),
    "theta 60": (lambda d: d["design"]["region"].update(theta_deg=60.0),
                 lambda lam: _sector_violation(lam, 60.0) > 0),
}


@pytest.mark.parametrize("name", list(REGION_FORGERIES))
def test_a_stronger_region_claim_is_refused(pendulum, name):
    change, violated = REGION_FORGERIES[name]
    assert any(violated(lam) for lam in _design_poles(pendulum))       # the forged claim is false
    assert verify(_edit(pendulum, change)).verdict is not Verdict.CERTIFIED


def _pendulum_poles_at(doc, m, l):
    """Design-loop poles at a physical plant (Eq. (55) linearized: A = [[0, 1], [-g/l, 0]])."""
    K = np.array(doc["gain"]["K"])
    A = np.array([[0.0, 1.0, 0.0], [-9.8 / l, 0.0, 1.0 / (m * l * l)], [0.0, 0.0, 0.0]])
    B = np.array([[0.0], [0.0], [1.0]])
    return np.linalg.eigvals(A - B @ K)


SCOPE_FORGERIES = {
    "m min 0.09 -> 0.01": (lambda d: d["plant"]["parametric"]["parameters"]["m"].update(min=0.01),
                           (0.01, 0.5)),
    "l 0.5 -> 5": (lambda d: d["plant"]["parametric"]["parameters"]["l"].update(value=5.0), (0.1, 5.0)),
}


@pytest.mark.parametrize("name", list(SCOPE_FORGERIES))
def test_a_wider_scope_with_stale_vertices_is_refused(pendulum, name):
    change, (m, l) = SCOPE_FORGERIES[name]
    lam = _pendulum_poles_at(pendulum, m, l)
    assert lam.real.max() > -2.0 or np.abs(lam).max() > 40.0          # a plant of the forged scope
    assert verify(_edit(pendulum, change)).verdict is not Verdict.CERTIFIED


def _set_gain(d, K):
    d["gain"].update(K=K, K1=[[K[0][0]]], K2=[[K[0][1]]], K3=[[K[0][2]]])


CONTROLLER_FORGERIES = {
    "Dc": lambda d: d["controller"].update(Dc=[[-0.95]]),
    "Bc": lambda d: d["controller"].update(Bc=[[7.5]]),
    "Ac": lambda d: d["controller"].update(Ac=[[-7.0]]),
    "S": lambda d: d["plant"].update(S=[[2.0]]),
    "K by 1.01": lambda d: _set_gain(d, [[1.01 * k for k in d["gain"]["K"][0]]]),
}


@pytest.mark.parametrize("name", list(CONTROLLER_FORGERIES))
def test_a_realization_that_is_not_the_design_loop_is_refused(pendulum, name):
    forged = _edit(pendulum, CONTROLLER_FORGERIES[name])
    if name != "S":      # (a forged S changes what the controller must be, not its matrices)
        design = np.sort_complex(np.concatenate(_design_poles(forged)))
        wired = np.sort_complex(np.concatenate(_wired_poles(forged, [0])))
        assert np.abs(design - wired).max() > 1e-6                        # not the same loop
    assert verify(forged).verdict is not Verdict.CERTIFIED


def test_velocity_wiring_of_a_position_design_is_refused(pendulum):
    def change(d):
        d["controller"].update(kind="velocity")
        d["design"].update(feedback="velocity")
        d["augmented"].update(kind="velocity")
    assert verify(_edit(pendulum, change)).verdict is not Verdict.CERTIFIED


def test_measurement_edits_are_refused(pendulum, suspension):
    assert _wired_poles(pendulum, [1])[0].real.max() > 0                 # reading dphi: unstable
    forged = _edit(pendulum, lambda d: d["controller"].update(measurements=["dphi"],
                                                               measurement_kind=["velocity"]))
    assert verify(forged).verdict is not Verdict.CERTIFIED
    assert verify(_edit(pendulum, lambda d: d["plant"]["names"].update(states=["dphi", "phi"]))
                  ).verdict is not Verdict.CERTIFIED
    forged = _edit(suspension, lambda d: d["controller"].update(measurement_kind=["velocity"] * 3))
    assert verify(forged).verdict is not Verdict.CERTIFIED


def _true_norm_lower_bound(doc):
    """max over a frequency grid of sigma_max of the design loop (numpy): a lower bound of the norm."""
    K = np.array(doc["gain"]["K"])
    best = 0.0
    for v in doc["augmented"]["vertices"]:
        A, B, H, C, D, G = (np.array(v[k], float) for k in ("A", "B", "H", "C", "D", "G"))
        Acl, Ccl = A - B @ K, C - D @ K
        for w in np.concatenate([[0.0], np.geomspace(1e-2, 1e3, 3000)]):
            T = Ccl @ np.linalg.solve(1j * w * np.eye(len(A)) - Acl, H) + G
            best = max(best, float(np.linalg.norm(T, 2)))
    return best


@pytest.mark.parametrize("edit", ["gamma", "mu", "both"])
def test_a_gamma_below_the_true_norm_is_refused(suspension, edit):
    norm = _true_norm_lower_bound(suspension)
    g = 0.999 * norm
    assert g < suspension["lmi"]["gamma"]
    changes = {"gamma": {"gamma": g, "mu": None}, "mu": {"mu": g * g, "gamma": None},
               "both": {"mu": g * g, "gamma": g}}
    forged = _edit(suspension, lambda d: d["lmi"].update(changes[edit]))
    assert verify(forged).verdict is not Verdict.CERTIFIED


def test_gamma_and_mu_that_disagree_are_refused(suspension):
    g, mu = suspension["lmi"]["gamma"], suspension["lmi"]["mu"]
    assert verify(_edit(suspension, lambda d: d["lmi"].update(gamma=0.99 * g))).verdict is not Verdict.CERTIFIED
    assert verify(_edit(suspension, lambda d: d["lmi"].update(mu=0.98 * mu))).verdict is not Verdict.CERTIFIED


def test_removing_output_expressions_is_not_certified(suspension):
    """Without C, D, G expressions the stored output vertices are no longer derived from the box."""
    for keys in (["H"], ["C"], ["C", "D", "G"]):
        def change(d, keys=keys):
            for k in keys:
                d["plant"]["parametric"]["expressions"].pop(k)
        assert verify(_edit(suspension, change)).verdict is not Verdict.CERTIFIED


def test_an_input_limit_below_the_proved_bound_is_refused(pendulum):
    K = np.array(pendulum["gain"]["K"])
    # position feedback: u is the third augmented state; from the box corner x(0) = (0.1, -0.1) with
    # u(0) = 0 the loop moves u at once (u' = -K x_aug), so |u| passes 1e-3 within a few ms
    forged = _edit(pendulum, lambda d: d["design"].update(
        limits={"u_max": [1e-3], "initial_state": [0.1, 0.1]}))
    x0 = np.array([0.1, -0.1, 0.0])
    assert abs(float((K @ x0)[0])) > 0.1                # |u'(0)| > 0.1
    assert verify(forged).verdict is not Verdict.CERTIFIED


@pytest.mark.parametrize("limits", [
    {"u_max": [39.2], "initial_state": [0.01, 0.01, 0.0, 0.0], "disturbance_energy": -1e-2},
    {"u_max": [39.2], "initial_state": [-0.01, -0.01, 0.0, 0.0]},
    {"u_max": [39.2], "initial_state": [math.nan, 0.01, 0.0, 0.0]},
    {"u_max": [39.2], "initial_state": [0.01]},
    {"u_max": [-39.2], "initial_state": [0.001, 0.001, 0.0, 0.0]},
    {"u_max": [math.inf], "initial_state": [1e3, 1e3, 1e3, 1e3]},
    {"u_max": [39.2], "initial_state": [0.001, 0.001, 0.0, 0.0], "disturbance_energy": math.inf},
])
def test_vacuous_or_malformed_limit_sets_are_refused(suspension, limits):
    """A negative energy or bound makes the set empty (every claim on it vacuous)."""
    forged = _edit(suspension, lambda d: d["design"].update(limits=limits))
    from proofs_check import ResultFormatError
    with pytest.raises(ResultFormatError, match="limits"):
        verify(forged)


# ------------------------------------------- holes found by the red team, closed (consistency.kinds)

@pytest.mark.parametrize("kind", ["velocity", "state", "not-a-kind"])
def test_a_relabelled_controller_kind_is_not_certified(pendulum, kind):
    forged = _edit(pendulum, lambda d: d["controller"].update(kind=kind))
    if kind == "velocity":
        # the loop as the document now describes it (controller reading dphi) is unstable
        assert max(lam.real.max() for lam in _wired_poles(forged, [1])) > 0
    assert verify(forged).verdict is not Verdict.CERTIFIED


def test_a_velocity_controller_relabelled_position_is_not_certified(suspension):
    forged = _edit(suspension, lambda d: d["controller"].update(kind="position"))
    # read as a position controller (measuring the two positions), the loop leaves the region
    lam = _wired_poles(forged, [0, 1])
    assert max(x.real.max() for x in lam) > -6.0
    assert verify(forged).verdict is not Verdict.CERTIFIED


@pytest.mark.parametrize("edit", [
    lambda d: d["augmented"].update(kind="velocity"),
    lambda d: d["controller"].update(nc=0),
    lambda d: d["controller"].update(nc=1.0),
    lambda d: d["controller"].pop("kind"),
    lambda d: d["controller"].update(measurement_kind=[]),
], ids=["augmented-kind", "nc-zero", "nc-float", "kind-missing", "measurement-kinds-empty"])
def test_a_relabelled_augmented_system_or_controller_order_is_not_certified(pendulum, edit):
    """The other labels a reader of the document trusts: augmented.kind, controller.nc (how lmifb
    reshapes Ac) and the measurement kinds; each must say what design.feedback says."""
    forged = _edit(pendulum, edit)
    assert verify(forged).verdict is not Verdict.CERTIFIED


def test_the_untouched_documents_keep_their_labels(pendulum, suspension):
    for doc in (pendulum, suspension):
        check = next(c for c in verify(doc).checks if c.id == "consistency.kinds")
        assert check.status.value == "pass", check.evidence
