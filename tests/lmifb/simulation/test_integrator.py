"""The piecewise integrator (:mod:`lmifb.simulation._integrator`): LSODA through ``odeint``, checked
against references computed without it.

Equation numbers refer to the paper cited in README.md (none are used here). References: a linear loop
driven by a chirp or a sine, integrated by scipy's DOP853 (an explicit Runge-Kutta method, not LSODA)
at rtol 1e-12; a finite-time blow-up ``x' = x^2`` whose solution ``1 / (1 - t)`` is known.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from lmifb.errors import SolverError
from lmifb.simulation._integrator import Segment, _segment_samples
from lmifb.simulation._signals import Signal


def _stable_loop(seed: int, dim: int, p: int):
    rng = np.random.default_rng(seed)
    F = rng.standard_normal((dim, dim))
    F -= (np.linalg.eigvals(F).real.max() + 0.5) * np.eye(dim)
    return F, rng.standard_normal((dim, p))


@pytest.mark.parametrize("raw", [
    {"type": "chirp", "amplitude": 0.002, "f0": 1.0, "f1": 10.0, "duration": 6.0},
    {"type": "chirp", "amplitude": [1.0, -0.5], "f0": 0.5, "f1": 3.0, "duration": 2.0},   # then f1
    {"type": "sine", "amplitude": [0.3, 2.0], "frequency": 1.7}])
def test_linear_loop_under_a_smooth_signal_matches_dop853(raw):
    p = 1 if isinstance(raw["amplitude"], float) else 2
    signal = Signal.from_json(raw, p)
    F, G = _stable_loop(3, 5, p)
    y0 = np.linspace(-1.0, 1.0, 5)
    t = np.linspace(0.0, 6.0, 601)[1:]
    seg = Segment(0.0, 6.0, signal.on_segment(0.0, 6.0), None, signal.waveform())
    got = _segment_samples(None, (F, G), y0, seg, t)
    ref = solve_ivp(lambda tt, y: F @ y + G @ signal.value(tt), (0.0, 6.0), y0, method="DOP853",
                    t_eval=t, rtol=1e-12, atol=1e-15).y
    assert got.shape == ref.shape
    assert np.abs(got - ref).max() <= 1e-7 * np.abs(ref).max()


def test_the_same_loop_without_the_waveform_gives_the_same_samples():
    """The waveform path (G amplitude formed once) and the general path (G @ signal(t)) integrate the
    same right-hand side: equal to rounding of the products."""
    raw = {"type": "chirp", "amplitude": [1.0, -0.5], "f0": 0.5, "f1": 3.0, "duration": 4.0}
    signal = Signal.from_json(raw, 2)
    F, G = _stable_loop(5, 4, 2)
    t = np.linspace(0.0, 4.0, 201)[1:]
    y0 = np.ones(4)
    fast = _segment_samples(None, (F, G), y0, Segment(0.0, 4.0, signal.on_segment(0.0, 4.0), None,
                                                      signal.waveform()), t)
    plain = _segment_samples(None, (F, G), y0, Segment(0.0, 4.0, signal.on_segment(0.0, 4.0)), t)
    assert np.abs(fast - plain).max() <= 1e-8 * np.abs(plain).max()


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["sine", "chirp"]), t=st.floats(0.0, 50.0), f0=st.floats(0.01, 20.0),
       f1=st.floats(0.01, 20.0), span=st.floats(0.1, 30.0), amp=st.floats(-5.0, 5.0))
def test_waveform_is_the_signal(kind, t, f0, f1, span, amp):
    raw = ({"type": "sine", "amplitude": [amp, 2 * amp], "frequency": f0} if kind == "sine" else
           {"type": "chirp", "amplitude": [amp, 2 * amp], "f0": f0, "f1": f1, "duration": span})
    signal = Signal.from_json(raw, 2)
    amplitude, wave = signal.waveform()
    expected = signal.value(np.array([t]))[:, 0]          # the vectorized definition
    assert np.allclose(amplitude * wave(t), expected, rtol=1e-9, atol=1e-9 * (1 + abs(amp)))
    assert np.allclose(signal.on_segment(0.0, 1.0)(float(t)), expected, rtol=1e-9,
                       atol=1e-9 * (1 + abs(amp)))


def test_piecewise_constant_signals_have_no_waveform():
    assert Signal.from_json({"type": "square", "amplitude": 1.0, "frequency": 1.0}, 1).waveform() is None
    assert Signal.from_json(None, 1).waveform() is None


def test_a_blow_up_is_a_solver_error_and_prints_nothing(capfd):
    seg = Segment(0.0, 2.0, lambda t: np.zeros(0))
    t = np.linspace(0.0, 2.0, 21)[1:]
    with pytest.raises(SolverError) as info:
        _segment_samples(lambda tt, y, s: y * y, None, np.array([1.0]), seg, t)
    assert info.value.status == "ode-failed" and "[0, 2]" in str(info.value)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_before_the_blow_up_the_solution_is_right():
    """Up to t = 0.5, where the error amplification (1 - t)^-2 of this problem is still 4."""
    seg = Segment(0.0, 0.5, lambda t: np.zeros(0))
    t = np.linspace(0.0, 0.5, 11)[1:]
    got = _segment_samples(lambda tt, y, s: y * y, None, np.array([1.0]), seg, t)[0]
    assert np.allclose(got, 1.0 / (1.0 - t), rtol=1e-7)
    assert math.isclose(got[-1], 2.0, rel_tol=1e-7)
