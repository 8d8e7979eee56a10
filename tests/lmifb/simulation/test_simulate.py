"""Tests of lmifb.simulation on hand-built results documents (docs/results-format.md).

Equation numbers refer to the paper cited in README.md. The plants are the pendulum, Eqs. (55)-(58),
with the paper's gains (59)-(60), and the Quanser suspension, Eqs. (61)-(62), with gains (64)-(65). The
realized controllers are built here from the contract formulas, independently of lmifb's realization code.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from lmifb.errors import DesignFileError
from lmifb.scenarios import validate_scenarios
from lmifb.simulation import simulate
from lmifb.simulation._metrics import overshoot, settling_time
from lmifb.simulation._signals import Signal

K_PENDULUM_POSITION = [[778.1146, 50.2633, 62.2170]]  # Eq. (59)
K_PENDULUM_VELOCITY = [[7.1160, 0.4215, -11.2841]]  # Eq. (60)
K_SUSPENSION_POSITION = (1e4 * np.array([[-4.4522, 5.6958, 0.1018, 0.0560, 0.0072]])).tolist()  # (64)
K_SUSPENSION_VELOCITY = [[-223.8343, 384.0248, 42.6896, -25.8383, -2.7703]]  # Eq. (65)

SUSPENSION = {"Ms": (1.455, 2.45), "Mus": 1.0, "ks": 900.0, "kus": 2500.0, "bs": 7.5, "bus": 5.0}
SUSPENSION_A = [["0", "0", "1", "-1"], ["0", "0", "0", "1"],
                ["-ks/Ms", "0", "-bs/Ms", "bs/Ms"], ["ks/Mus", "-kus/Mus", "bs/Mus", "-(bs+bus)/Mus"]]
SUSPENSION_B = [["0"], ["0"], ["1/Ms"], ["-1/Mus"]]
SUSPENSION_H = [["0"], ["-1"], ["0"], ["bus/Mus"]]


def _controller(kind, K, S, E, q, n, with_disturbance):
    """Realized controller from the contract formulas (controller section of results-format.md)."""
    K, S, E = (np.asarray(M, dtype=float) for M in (K, S, E))
    m = K.shape[0]
    if kind == "position":
        K1, K2, K3 = K[:, :q], K[:, q:n], K[:, n:]
        L = K2 @ np.linalg.inv(S)
        Bc, Dc = [-K1 + K3 @ L], [-L]
        if with_disturbance:
            Bc.append(-K3 @ L @ E)
            Dc.append(L @ E)
        return {"kind": kind, "Ac": -K3, "Bc": np.hstack(Bc), "Cc": np.eye(m), "Dc": np.hstack(Dc)}
    K3 = -K[:, n:]
    K1, K2 = np.linalg.solve(K3, K[:, :q]), np.linalg.solve(K3, K[:, q:n])
    Bc, Dc = [K3 @ K2 - K1 @ S], [-K3 @ K2]
    if with_disturbance:
        Bc.append(-K1 @ E)
        Dc.append(np.zeros((m, E.shape[1])))
    return {"kind": kind, "Ac": -K3, "Bc": np.hstack(Bc), "Cc": K3, "Dc": np.hstack(Dc)}


def _result(kind, K, vertices, *, S, E, parametric=None, u_max=None):
    A0 = np.asarray(vertices[0]["A"], dtype=float)
    n, q = A0.shape[0], A0.shape[0] // 2
    m, p = np.asarray(vertices[0]["B"]).shape[1], np.asarray(E).shape[1]
    with_disturbance = bool(np.any(np.asarray(E)))
    ctrl = _controller(kind, K, S, E, q, n, with_disturbance)
    plain = {key: np.asarray(value, dtype=float).tolist() for key, value in ctrl.items() if key != "kind"}
    return {
        "schema": "lmifb/result/v1", "name": "test",
        "design": {"feedback": kind, "limits": None if u_max is None else {"u_max": u_max}},
        "plant": {"n": n, "q": q, "m": m, "p": p, "ny": 0, "S": np.asarray(S).tolist(),
                  "E": np.asarray(E).tolist(), "parametric": parametric,
                  "vertices": [{k: np.asarray(v, dtype=float).tolist() for k, v in vert.items()}
                               for vert in vertices]},
        "gain": {"K": np.asarray(K).tolist()},
        "controller": {"kind": kind, "nc": m, **plain},
    }


def _pendulum(kind, K, parametric=True, with_force=False):
    """Pendulum (56)-(58), mass 0.09..0.11 kg; optional torque disturbance w (E = 0)."""
    H = [[0.0], [1.0]] if with_force else [[], []]
    vertices = [{"A": [[0, 1], [-19.6, 0]], "B": [[0], [1 / (mass * 0.25)]], "H": H}
                for mass in (0.09, 0.11)]
    params = {"parameters": {"m": {"min": 0.09, "max": 0.11}, "g": {"value": 9.8}, "l": {"value": 0.5}},
              "interval_parameters": ["m"], "vertex_parameters": [{"m": 0.09}, {"m": 0.11}],
              "expressions": {"A": [["0", "1"], ["-g/l", "0"]], "B": [["0"], ["1/(m*l**2)"]],
                              "H": [["0"], ["1"]] if with_force else [[], []]}}
    return _result(kind, K, vertices, S=[[1.0]], E=[[0.0]] if with_force else [[]],
                   parametric=params if parametric else None)


def _suspension(kind, K, u_max=None):
    """Quanser suspension (61)-(62) as a parametric plant in M_s."""
    params = {name: ({"min": v[0], "max": v[1]} if isinstance(v, tuple) else {"value": v})
              for name, v in SUSPENSION.items()}
    vertices = []
    for Ms in SUSPENSION["Ms"]:
        env = {**{k: v for k, v in SUSPENSION.items() if k != "Ms"}, "Ms": Ms}
        Mus, ks, kus, bs, bus = (env[k] for k in ("Mus", "ks", "kus", "bs", "bus"))
        vertices.append({"A": [[0, 0, 1, -1], [0, 0, 0, 1], [-ks / Ms, 0, -bs / Ms, bs / Ms],
                               [ks / Mus, -kus / Mus, bs / Mus, -(bs + bus) / Mus]],
                         "B": [[0], [0], [1 / Ms], [-1 / Mus]], "H": [[0], [-1], [0], [bus / Mus]]})
    parametric = {"parameters": params, "interval_parameters": ["Ms"],
                  "vertex_parameters": [{"Ms": 1.455}, {"Ms": 2.45}],
                  "expressions": {"A": SUSPENSION_A, "B": SUSPENSION_B, "H": SUSPENSION_H}}
    return _result(kind, K, vertices, S=[[1.0, -1.0], [0.0, 1.0]], E=[[0.0], [-1.0]],
                   parametric=parametric, u_max=u_max)


def _augmented_eigenvalues(kind, A, B, K):
    n, m = B.shape
    if kind == "position":
        A_aug = np.block([[A, B], [np.zeros((m, n + m))]])
        B_aug = np.vstack([np.zeros((n, m)), np.eye(m)])
    else:
        A_aug = np.block([[A, np.zeros((n, m))], [np.zeros((m, n + m))]])
        B_aug = np.vstack([B, -np.eye(m)])
    return np.linalg.eigvals(A_aug - B_aug @ np.asarray(K))


ROAD = {"type": "square", "amplitude": 0.01, "offset": 0.01, "frequency": 0.25}


@pytest.mark.parametrize("kind, K", [("position", K_PENDULUM_POSITION), ("velocity", K_PENDULUM_VELOCITY)])
def test_canonical_realized_loop_equals_design_loop(kind, K):
    result = _pendulum(kind, K, parametric=False)
    out = simulate(result, {"name": "pendulum", "duration": 3.0, "initial_state": [0.2, -0.5],
                            "plant_parameters": "vertices", "samples": 600})
    assert len(out["runs"]) == 2
    for run in out["runs"]:
        assert run["max_abs_difference"] < 1e-6
        assert run["metrics"]["final_state_norm"] < 0.05


@pytest.mark.parametrize("kind, K", [("position", K_SUSPENSION_POSITION),
                                     ("velocity", K_SUSPENSION_VELOCITY)])
def test_suspension_square_road_realized_equals_design(kind, K):
    for Ms in SUSPENSION["Ms"]:
        A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-900 / Ms, 0, -7.5 / Ms, 7.5 / Ms],
                      [900, -2500, 7.5, -12.5]])
        assert np.all(_augmented_eigenvalues(kind, A, np.array([[0], [0], [1 / Ms], [-1]]), K).real < 0)
    scenario = {"name": "road", "duration": 10.0, "initial_state": [0, 0, 0, 0], "disturbance": ROAD,
                "closed_loop_from": 3.0, "plant_parameters": "corners", "samples": 1500}
    out = simulate(_suspension(kind, K), scenario)
    for run in out["runs"]:
        assert run["max_abs_difference"] < 1e-6, run["max_abs_difference_parts"]
        t, u = np.array(run["t"]), np.array(run["u"])
        assert np.all(u[:, t < 3.0] == 0.0) and np.abs(u[:, t > 3.0]).max() > 0.1
        zr = np.array(run["omega"])[0]
        assert zr.min() == pytest.approx(0.0) and zr.max() == pytest.approx(0.02)
        # Fig. 15: zus follows the road, zs settles onto it in closed loop (x1 = zs-zus, x2 = zus-zr)
        zs, zus = np.array(run["absolute_positions"])
        x = np.array(run["x"])
        np.testing.assert_allclose(zs, x[0] + x[1] + zr, atol=1e-10)
        np.testing.assert_allclose(zus, x[1] + zr, atol=1e-10)
        assert abs(zs[-1] - zr[-1]) < 2e-3
    json.dumps(out, allow_nan=False)


def test_position_loop_matches_python_control_forced_response():
    result = _pendulum("position", K_PENDULUM_POSITION, parametric=False, with_force=True)
    x0, t = np.array([0.3, 0.0]), np.linspace(0.0, 2.0, 401)
    out = simulate(result, {"name": "force", "duration": 2.0, "initial_state": x0.tolist(),
                            "disturbance": {"type": "steps", "times": [0.0], "values": [0.5]},
                            "plant_parameters": [1], "samples": 401})
    A, B, H = np.array([[0, 1], [-19.6, 0]]), np.array([[0], [1 / (0.11 * 0.25)]]), np.array([[0], [1.0]])
    K1, K2, K3 = (np.array([[v]]) for v in K_PENDULUM_POSITION[0])
    # closed loop in [x; z]: u = z - K2 d, z' = (-K1 + K3 K2) d - K3 z, Eqs. (32)-(34)
    Cd = np.array([[1.0, 0.0]])
    A_cl = np.block([[A - B @ K2 @ Cd, B], [(-K1 + K3 @ K2) @ Cd, -K3]])
    sys = control.ss(A_cl, np.vstack([H, [[0.0]]]), np.eye(3), np.zeros((3, 1)))
    ref = control.forced_response(sys, t, 0.5 * np.ones_like(t), np.append(x0, 0.0))
    run = out["runs"][0]
    np.testing.assert_allclose(np.array(run["x"]), ref.states[:2], atol=1e-7)
    np.testing.assert_allclose(np.array(run["xi"]), ref.states[2:], atol=1e-6)


def test_nonlinear_pendulum_small_angle_matches_linear_and_quarter_pi_converges():
    A, K = np.array([[0, 1], [-19.6, 0]]), K_PENDULUM_POSITION
    assert np.all(_augmented_eigenvalues("position", A, np.array([[0], [40.0]]), K).real < 0)
    result = _pendulum("position", K)
    model = ["x2", "(u1 - m*g*l*sin(x1))/(m*l**2)"]  # Eq. (55)
    base = {"name": "pendulum", "duration": 5.0, "samples": 1000}
    small = {**base, "initial_state": [0.01, 0.0]}
    linear = simulate(result, small)["runs"][0]
    nonlinear = simulate(result, {**small, "plant": model})["runs"][0]
    gap = np.abs(np.array(linear["x"]) - np.array(nonlinear["x"])).max()
    assert gap < 1e-6  # sin(x) - x = O(x^3) = 1.7e-7 at 0.01 rad
    wide = simulate(result, {**base, "initial_state": [math.pi / 4, 0.0], "plant": model})["runs"][0]
    assert wide["metrics"]["final_state_norm"] < 1e-4
    assert wide["max_abs_difference"] < 1e-6  # the realization is exact for d' = v plants too
    assert wide["metrics"]["settling_time_s"][0] < 4.0  # "stabilize in less than 4 seconds"


def test_saturation_clips_the_applied_input():
    result = _suspension("position", K_SUSPENSION_POSITION, u_max=[5.0])
    out = simulate(result, {"name": "sat", "duration": 6.0, "initial_state": [0, 0, 0, 0],
                            "disturbance": ROAD, "closed_loop_from": 1.0, "saturation": True,
                            "samples": 1200})
    run = out["runs"][0]
    u, command = np.array(run["u"]), np.array(run["u_command"])
    assert np.abs(u).max() <= 5.0 and np.abs(command).max() > 5.0
    assert run["metrics"]["peak_u_within_limit"] is False
    assert run["metrics"]["peak_u"][0] == pytest.approx(np.abs(command).max())
    assert run["max_abs_difference"] < 1e-6
    np.testing.assert_array_equal(u, np.clip(command, -5.0, 5.0))


def test_nonlinear_model_with_state_dependent_disturbance_is_refused():
    result = _suspension("position", K_SUSPENSION_POSITION)
    model = ["x3 - x4", "x4 - w1*x1", "(-900*x1 + u1)/2", "900*x1 - 2500*x2 - u1 + 5*w1"]
    with pytest.raises(DesignFileError, match=r"constant H .*disturbance_is: 'w'"):
        simulate(result, {"name": "bad", "duration": 1.0, "initial_state": [0, 0, 0, 0],
                          "disturbance": ROAD, "plant": model})


def _problems(scenario, **kw):
    args = {"n": 2, "m": 1, "p": 1, "parameter_names": ["m", "g", "l"], **kw}
    return dict(validate_scenarios([scenario], **args))


def test_validate_reports_every_bad_field_with_its_path():
    bad = {"name": "x", "duration": -1.0, "initial_state": [0.1], "colour": "red",
           "disturbance": {"type": "sawtooth"}, "plant": ["x2", "u1 + mass*x1"]}
    problems = _problems(bad)
    assert set(problems) == {"$.simulations[0].duration", "$.simulations[0].initial_state",
                             "$.simulations[0].colour", "$.simulations[0].disturbance.type",
                             "$.simulations[0].plant[1]"}
    assert "> 0" in problems["$.simulations[0].duration"]
    assert "n = 2" in problems["$.simulations[0].initial_state"]
    assert "unknown key" in problems["$.simulations[0].colour"]
    assert "unknown disturbance type 'sawtooth'" in problems["$.simulations[0].disturbance.type"]
    assert "unknown name 'mass'" in problems["$.simulations[0].plant[1]"]


def test_validate_checks_options_and_signal_fields():
    problems = _problems({"name": "y", "duration": 2.0, "initial_state": [0, 0], "closed_loop_from": 3.0,
                          "plant_parameters": {"m": 0.5, "k": 1.0}, "initialization": "warm",
                          "saturation": True, "samples": 1,
                          "disturbance": {"type": "square", "amplitude": [1, 2], "frequency": 0}},
                         parameter_box={"m": (0.09, 0.11)}, has_u_max=False)
    for key, text in [("closed_loop_from", "before the end"), ("plant_parameters.m", "outside"),
                      ("plant_parameters.k", "unknown parameter"), ("initialization", "'paper'"),
                      ("saturation", "u_max"), ("samples", "integer"),
                      ("disturbance.amplitude", "p = 1"), ("disturbance.frequency", "> 0")]:
        assert text in problems[f"$.simulations[0].{key}"], key
    assert validate_scenarios("nope", n=2, m=1, p=0, parameter_names=[]) == [
        ("$.simulations", "must be a list of scenario objects")]
    no_input = validate_scenarios([{"name": "z", "duration": 1, "initial_state": [0, 0],
                                    "disturbance": {"type": "sine", "amplitude": 1, "frequency": 1}}],
                                  n=2, m=1, p=0, parameter_names=[])
    assert no_input and "p = 0" in no_input[0][1]


def test_simulate_raises_design_file_error_with_paths():
    result = _pendulum("position", K_PENDULUM_POSITION)
    with pytest.raises(DesignFileError, match=r"\$\.scenario\.plant_parameters\.m: 0\.2 is outside"):
        simulate(result, {"name": "p", "duration": 1.0, "initial_state": [0, 0],
                          "plant_parameters": {"m": 0.2}})
    with pytest.raises(DesignFileError, match=r"\$\.scenario\.saturation: saturation needs"):
        simulate(result, {"name": "p", "duration": 1.0, "initial_state": [0, 0], "saturation": True})


def test_settling_time_and_overshoot_against_closed_forms():
    tau, t = 0.5, np.linspace(0.0, 10.0, 20001)
    assert settling_time(t, np.exp(-t / tau), 0.0) == pytest.approx(tau * math.log(50.0), abs=1e-3)
    shifted = np.where(t < 1.0, 1.0, np.exp(-(t - 1.0) / tau))
    assert settling_time(t, shifted, 1.0) == pytest.approx(tau * math.log(50.0), abs=1e-3)
    zeta, wn = 0.5, 4.0  # underdamped 2nd order: overshoot exp(-pi zeta / sqrt(1 - zeta^2))
    wd = wn * math.sqrt(1 - zeta**2)
    y = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert overshoot(t, y, 0.0) == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert settling_time(t, np.sin(t), 0.0) is None


def test_signals_square_chirp_steps():
    square = Signal.from_json({"type": "square", "amplitude": 0.01, "offset": 0.01, "frequency": 0.5}, 1)
    assert square.breakpoints(3.0) == [1.0, 2.0]
    np.testing.assert_allclose(square.value(np.array([0.5, 1.5, 2.5]))[0], [0.02, 0.0, 0.02])
    chirp = Signal.from_json({"type": "chirp", "amplitude": 1.0, "f0": 1.0, "f1": 10.0, "duration": 25.0}, 1)
    phase = chirp._chirp_phase(np.array([25.0, 25.0 + 1e-6]))
    assert (phase[1] - phase[0]) / (2 * math.pi * 1e-6) == pytest.approx(10.0, rel=1e-6)
    steps = Signal.from_json({"type": "steps", "times": [1.0, 2.0], "values": [3.0, -1.0]}, 1)
    np.testing.assert_allclose(steps.value(np.array([0.5, 1.0, 1.5, 2.5]))[0], [0.0, 3.0, 3.0, -1.0])


def test_smooth_road_shifted_coordinates_match_unshifted_forced_response():
    """Velocity feedback on a sine road: simulate's x~ = x - H omega against python-control driven by
    w = omega' in the original coordinates, closed loop [x; g] with y_m = [v; w]."""
    result = _suspension("velocity", K_SUSPENSION_VELOCITY)
    a, f, t = 0.01, 1.5, np.linspace(0.0, 2.0, 4001)
    out = simulate(result, {"name": "sine", "duration": 2.0, "initial_state": [0, 0, 0, 0],
                            "disturbance": {"type": "sine", "amplitude": a, "frequency": f},
                            "plant_parameters": {"Ms": 2.0}, "samples": t.size})
    Ms, ctrl = 2.0, result["controller"]
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-900 / Ms, 0, -7.5 / Ms, 7.5 / Ms], [900, -2500, 7.5, -12.5]])
    B, H = np.array([[0], [0], [1 / Ms], [-1]]), np.array([[0], [-1], [0], [5.0]])
    Ac, Bc, Cc, Dc = (np.array(ctrl[k]) for k in ("Ac", "Bc", "Cc", "Dc"))
    Cv = np.hstack([np.zeros((2, 2)), np.eye(2)])
    A_cl = np.block([[A + B @ Dc[:, :2] @ Cv, B @ Cc], [Bc[:, :2] @ Cv, Ac]])
    B_cl = np.vstack([H + B @ Dc[:, 2:], Bc[:, 2:]])
    sys = control.ss(A_cl, B_cl, np.eye(5), np.zeros((5, 1)))
    w = a * 2 * math.pi * f * np.cos(2 * math.pi * f * t)
    ref = control.forced_response(sys, t, w, np.zeros(5))
    run = out["runs"][0]
    np.testing.assert_allclose(np.array(run["x"]), ref.states[:4], atol=2e-6)
    np.testing.assert_allclose(np.array(run["xi"]), ref.states[4:], atol=2e-5)
    assert run["max_abs_difference"] < 1e-6


def test_zero_initialization_and_w_given_disturbance():
    result = _suspension("velocity", K_SUSPENSION_VELOCITY)
    scenario = {"name": "w", "duration": 3.0, "initial_state": [0.01, 0, 0, 0], "disturbance_is": "w",
                "disturbance": {"type": "sine", "amplitude": 0.05, "frequency": 2.0}, "samples": 600}
    paper = simulate(result, scenario)["runs"][0]
    zero = simulate(result, {**scenario, "initialization": "zero"})["runs"][0]
    for run in (paper, zero):
        assert run["max_abs_difference"] < 1e-6
        assert run["w"] is not None and run["omega"] is not None
    assert np.abs(np.array(paper["xi"])[:, 0]).max() > 0  # g(0) = -K1 d(0)
    assert np.array(zero["xi"])[0, 0] == 0.0
    omega, t = np.array(paper["omega"])[0], np.array(paper["t"])
    np.testing.assert_allclose(omega, 0.05 / (4 * math.pi) * (1 - np.cos(4 * math.pi * t)), atol=1e-9)


@pytest.mark.parametrize("start", [0.0, 0.5])
def test_initial_state_is_the_physical_state_on_a_raised_road(start):
    """The road starts at 0.02 m (square wave, first half-period high); x(0) is still the given state."""
    result = _suspension("position", K_SUSPENSION_POSITION)
    x0 = [0.001, -0.002, 0.01, 0.0]
    run = simulate(result, {"name": "raised", "duration": 1.0, "initial_state": x0, "disturbance": ROAD,
                            "closed_loop_from": start, "samples": 101})["runs"][0]
    np.testing.assert_allclose(np.array(run["x"])[:, 0], x0, atol=1e-12)
    assert run["omega"][0][0] == pytest.approx(0.02)
    assert run["max_abs_difference"] < 1e-6


def test_state_feedback_and_vertex_only_selection():
    A, B = np.array([[0, 1], [-19.6, 0]]), np.array([[0], [40.0]])
    K = np.array([[2.0, 0.3]])
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)
    vertices = [{"A": A, "B": B, "H": np.zeros((2, 0))}]
    result = _result("position", K_PENDULUM_POSITION, vertices, S=[[1.0]], E=np.zeros((1, 0)))
    result["gain"]["K"] = K.tolist()
    result["controller"] = {"kind": "state", "nc": 0, "Ac": [], "Bc": [], "Cc": [[]], "Dc": (-K).tolist()}
    out = simulate(result, {"name": "sf", "duration": 2.0, "initial_state": [0.1, 0.0], "samples": 201})
    run = out["runs"][0]
    assert run["plant_point"] == {"beta": [1.0]} and run["xi"] == []
    assert run["max_abs_difference"] == 0.0
    t = np.array(run["t"])
    ref = control.forced_response(control.ss(A - B @ K, np.zeros((2, 1)), np.eye(2), 0), t, 0 * t, [0.1, 0.0])
    np.testing.assert_allclose(np.array(run["x"]), ref.states, atol=1e-8)
    with pytest.raises(DesignFileError, match=r"vertex index 3 out of range"):
        simulate(result, {"name": "sf", "duration": 1.0, "initial_state": [0, 0], "plant_parameters": [3]})


def test_incomplete_result_is_reported_with_paths():
    result = _pendulum("position", K_PENDULUM_POSITION)
    del result["gain"]["K"]
    result["controller"]["kind"] = "magic"
    with pytest.raises(DesignFileError, match=r"\$\.gain\.K: required(.|\n)*\$\.controller\.kind: must be one of"):
        simulate(result, {"name": "p", "duration": 1.0, "initial_state": [0, 0]})
