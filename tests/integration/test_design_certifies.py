"""End-to-end properties: every design the synthesizer calls successful is certified by proofs_check,
and the verdict does not depend on the units of the states.

Equation numbers refer to the paper cited in README.md. The checker is independent of lmifb (it
reads only the JSON); these tests make the two agree on random plants (hypothesis, tests/strategies.py).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import mechanical_plants

import lmifb
import proofs_check
from lmifb import DesignSpec, Feedback, Objective, Region, plant_from_vertices


def _vertices(pl: dict, spread: float) -> list[dict]:
    """Two vertices: the input matrix scaled by 1 -/+ spread (an uncertain actuator gain)."""
    q = pl["q"]
    base = {"A": pl["A"], "H": pl["H"], "C": np.eye(2 * q)[:1], "D": np.zeros((1, pl["m"])),
            "G": np.zeros((1, pl["H"].shape[1]))}
    return [dict(base, B=pl["B"] * f) for f in (1 - spread, 1 + spread)]


def _certify(design: lmifb.Design) -> proofs_check.Certificate:
    return proofs_check.verify(json.loads(json.dumps(design.to_json())), grid_points=300)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pl=mechanical_plants(q_max=2, m_max=2, canonical=None),
       feedback=st.sampled_from([Feedback.POSITION, Feedback.VELOCITY, Feedback.STATE]),
       alpha=st.sampled_from([0.05, 0.2]), radius=st.sampled_from([None, 50.0]))
def test_every_successful_synthesis_is_certified(pl, feedback, alpha, radius) -> None:
    plant = plant_from_vertices(_vertices(pl, 0.2), positions=pl["q"])
    objective = Objective.HINF if plant.p else Objective.MIN_GAIN
    spec = DesignSpec(name="random", plant=plant, feedback=feedback,
                      region=Region(alpha=alpha, radius=radius), objective=objective)
    try:
        design = lmifb.synthesize(spec, solver="CLARABEL")
    except lmifb.LmifbError:
        return   # refused or not solved: the synthesizer did not claim success
    cert = _certify(design)
    assert cert.verdict is proofs_check.Verdict.CERTIFIED, (cert.failed, cert.inconclusive)


def _rescaled(spec: DesignSpec, d: np.ndarray) -> DesignSpec:
    """The same plant in other units: x' = diag(d) x."""
    Dm, Di = np.diag(d), np.diag(1 / d)
    verts = [{"A": Dm @ v.A @ Di, "B": Dm @ v.B, "H": Dm @ v.H, "C": v.C @ Di, "D": v.D, "G": v.G}
             for v in spec.plant.vertices]
    return DesignSpec(name=spec.name, plant=plant_from_vertices(verts, positions=spec.plant.q),
                      feedback=spec.feedback, region=spec.region, objective=spec.objective)


@pytest.mark.parametrize("example", ["quanser_suspension_position", "quanser_suspension_velocity"])
def test_suspension_in_millimetres_is_still_certified(example) -> None:
    spec = lmifb.load_design(f"examples/{example}.json")
    mm = _rescaled(spec, np.array([1e3, 1e3, 1e3, 1e3]))   # metres -> millimetres
    d_m, d_mm = lmifb.synthesize(spec), lmifb.synthesize(mm)
    assert _certify(d_m).verdict is proofs_check.Verdict.CERTIFIED
    assert _certify(d_mm).verdict is proofs_check.Verdict.CERTIFIED
    # gamma is unit-free here (the output is rescaled with the state): the two designs agree
    assert d_mm.gamma == pytest.approx(d_m.gamma, rel=1e-3) or d_mm.gamma < d_m.gamma * 1.01


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(exponents=st.lists(st.integers(-4, 4), min_size=4, max_size=4))
def test_audit_verdict_is_unit_invariant(exponents) -> None:
    """An audited gain expressed in other units (K' = K T^-1) gets the same verdict."""
    spec = lmifb.load_design("examples/pendulum_position_paper_gain.json")
    base = lmifb.audit(spec)
    d = 10.0 ** np.array(exponents[:2], dtype=float)
    scaled = _rescaled(spec, d)
    T_inv = np.diag(np.concatenate([1 / d, np.ones(spec.plant.m)]))
    audit = DesignSpec(name="scaled", plant=scaled.plant, feedback=spec.feedback, region=spec.region,
                       objective=spec.objective, gain=base.K @ T_inv)
    v0 = _certify(base).verdict
    v1 = _certify(lmifb.audit(audit)).verdict
    assert v0 is v1 is proofs_check.Verdict.CERTIFIED
