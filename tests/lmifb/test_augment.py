"""Tests of lmifb.augment: the design systems of Eqs. (18)-(21) (position) and (37)-(38) (velocity).

Equation numbers refer to the paper cited in README.md. The plant numbers are the paper's: pendulum
Eq. (58) and the Quanser suspension, Eq. (61) with Table 1. The printed vertices (63) disagree with (61)
in ``B`` and ``H`` (``B_1 = [0, 0.7, 0, -1]^T``, ``H = [0, 0, -1, 5]^T``, rows shifted), so the expectation
here is computed by hand from (61) and Table 1; only ``A`` is compared with (63) as printed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from strategies import mechanical_plants

import lmifb
from lmifb import Feedback, load_design, plant_from_vertices
from lmifb.augment import augment, augment_for_state_feedback, augmented_state_names

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _spec(name: str):
    doc = json.loads((EXAMPLES / f"{name}.json").read_text())
    if "output" in doc:     # pinned here: the shipped examples may change their performance output
        doc["output"] = {"C": [[1, 0, 0, 0]], "D": [[0]], "G": [[0]], "names": ["zs-zus"]}
    return load_design(doc)


def test_pendulum_vertices_are_eq_58() -> None:
    plant = _spec("pendulum_position").plant
    # the vertices are the ends of the lifted coordinate 1/(m l**2) (issue 10), min first: m = 0.11 first,
    # the order in which (58) prints them (B_1 = 36.3636)
    for v, mass in zip(plant.vertices, (0.11, 0.09), strict=True):
        np.testing.assert_allclose(v.A, [[0, 1], [-19.6, 0]], rtol=1e-15)
        np.testing.assert_allclose(v.B, [[0], [1 / (mass * 0.5**2)]], rtol=1e-15)
    assert plant.vertices[0].B[1, 0] == pytest.approx(36.3636, abs=5e-5)
    assert plant.vertices[1].B[1, 0] == pytest.approx(44.4444, abs=5e-5)


@pytest.mark.parametrize("vertex", [0, 1])
def test_pendulum_position_augmentation(vertex: int) -> None:
    spec = _spec("pendulum_position")
    b = 1 / ((0.11, 0.09)[vertex] * 0.25)           # vertex order of the coordinate 1/(m l**2)
    a = augment(spec.plant, Feedback.POSITION)[vertex]
    np.testing.assert_allclose(a.A, [[0, 1, 0], [-19.6, 0, b], [0, 0, 0]], rtol=1e-15)   # Eq. (20)
    np.testing.assert_array_equal(a.B, [[0], [0], [1]])
    assert a.H.shape == (3, 0) and a.C.shape == (0, 3)


@pytest.mark.parametrize("vertex", [0, 1])
def test_pendulum_velocity_augmentation(vertex: int) -> None:
    spec = _spec("pendulum_velocity")
    b = 1 / ((0.11, 0.09)[vertex] * 0.25)
    a = augment(spec.plant, Feedback.VELOCITY)[vertex]
    np.testing.assert_allclose(a.A, [[0, 1, 0], [-19.6, 0, 0], [0, 0, 0]], rtol=1e-15)   # Eq. (38)
    np.testing.assert_allclose(a.B, [[0], [b], [-1]], rtol=1e-15)


def _suspension_by_hand(Ms: float) -> dict[str, np.ndarray]:
    Mus, ks, kus, bs, bus = 1.0, 900.0, 2500.0, 7.5, 5.0          # Table 1
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / Ms, 0, -bs / Ms, bs / Ms],
                  [ks / Mus, -kus / Mus, bs / Mus, -(bs + bus) / Mus]])
    return {"A": A, "B": np.array([[0], [0], [1 / Ms], [-1 / Mus]]),
            "H": np.array([[0], [-1], [0], [bus / Mus]])}


# vertex order of the coordinate 1/(Ms), min first: Ms = 2.45 is vertex 0 (Eq. (63) prints Ms = 1.455 first)
@pytest.mark.parametrize(("vertex", "Ms", "a20", "a22"), [(0, 2.45, -367.3, -3.1), (1, 1.455, -618.6, -5.2)])
def test_suspension_vertices_from_table_1(vertex: int, Ms: float, a20: float, a22: float) -> None:
    plant = _spec("quanser_suspension_position").plant
    v, hand = plant.vertices[vertex], _suspension_by_hand(Ms)
    for key in ("A", "B", "H"):
        np.testing.assert_allclose(getattr(v, key), hand[key], rtol=1e-14, atol=0)
    assert v.A[2, 0] == pytest.approx(a20, abs=0.05)        # Eq. (63) as printed, one decimal
    assert v.A[2, 2] == pytest.approx(a22, abs=0.05)
    assert v.A[3].tolist() == [900, -2500, 7.5, -12.5]
    np.testing.assert_array_equal(plant.S, [[1, -1], [0, 1]])      # d' = S v + E w: x1' = x3 - x4
    np.testing.assert_array_equal(plant.E, [[0], [-1]])              # x2' = x4 - w
    assert not plant.canonical


@pytest.mark.parametrize("vertex", [0, 1])
def test_suspension_position_augmentation(vertex: int) -> None:
    spec = _spec("quanser_suspension_position")
    hand = _suspension_by_hand((2.45, 1.455)[vertex])
    a = augment(spec.plant, Feedback.POSITION)[vertex]
    A_tp = np.zeros((5, 5))
    A_tp[:4, :4], A_tp[:4, 4:] = hand["A"], hand["B"]
    np.testing.assert_allclose(a.A, A_tp, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(a.B, [[0], [0], [0], [0], [1]])
    np.testing.assert_allclose(a.H, np.vstack([hand["H"], [[0]]]), rtol=1e-14)
    np.testing.assert_array_equal(a.C, [[1, 0, 0, 0, 0]])   # [C D], C = suspension travel
    np.testing.assert_array_equal(a.D, [[0]])
    np.testing.assert_array_equal(a.G, [[0]])


@pytest.mark.parametrize("vertex", [0, 1])
def test_suspension_velocity_augmentation(vertex: int) -> None:
    spec = _spec("quanser_suspension_velocity")
    hand = _suspension_by_hand((2.45, 1.455)[vertex])
    a = augment(spec.plant, Feedback.VELOCITY)[vertex]
    A_tv = np.zeros((5, 5))
    A_tv[:4, :4] = hand["A"]
    np.testing.assert_allclose(a.A, A_tv, rtol=1e-14, atol=0)
    np.testing.assert_allclose(a.B, np.vstack([hand["B"], [[-1]]]), rtol=1e-14)
    np.testing.assert_allclose(a.H, np.vstack([hand["H"], [[0]]]), rtol=1e-14)
    np.testing.assert_array_equal(a.C, [[1, 0, 0, 0, 0]])
    np.testing.assert_array_equal(a.D, [[0]])


@given(mechanical_plants(q_max=4, m_max=3))
def test_augmentation_blocks_on_random_plants(pl: dict) -> None:
    n, m, p = 2 * pl["q"], pl["m"], pl["p"]
    rng = np.random.default_rng(n * 7 + m)
    C, D, G = rng.normal(size=(2, n)), rng.normal(size=(2, m)), rng.normal(size=(2, p))
    plant = plant_from_vertices([{"A": pl["A"], "B": pl["B"], "H": pl["H"], "C": C, "D": D, "G": G}],
                                positions=pl["q"])
    pos = lmifb.augment_for_position_feedback(plant.vertices[0])
    np.testing.assert_array_equal(pos.A[:n, :n], pl["A"])
    np.testing.assert_array_equal(pos.A[:n, n:], pl["B"])
    assert not np.any(pos.A[n:])
    np.testing.assert_array_equal(pos.B, np.vstack([np.zeros((n, m)), np.eye(m)]))
    np.testing.assert_array_equal(pos.H, np.vstack([pl["H"], np.zeros((m, p))]))
    np.testing.assert_array_equal(pos.C, np.hstack([C, D]))
    assert pos.D.shape == (2, m) and not np.any(pos.D)
    np.testing.assert_array_equal(pos.G, G)
    vel = lmifb.augment_for_velocity_feedback(plant.vertices[0])
    np.testing.assert_array_equal(vel.A[:n, :n], pl["A"])
    assert not np.any(vel.A[:, n:]) and not np.any(vel.A[n:])
    np.testing.assert_array_equal(vel.B, np.vstack([pl["B"], -np.eye(m)]))
    np.testing.assert_array_equal(vel.C, np.hstack([C, np.zeros((2, m))]))
    np.testing.assert_array_equal(vel.D, D)
    assert augment_for_state_feedback(plant.vertices[0]) is plant.vertices[0]


def test_augmented_state_names() -> None:
    plant = _spec("quanser_suspension_position").plant
    assert augmented_state_names(plant, Feedback.POSITION) == ("zs-zus", "zus-zr", "dzs", "dzus", "Fc")
    assert augmented_state_names(plant, Feedback.VELOCITY) == ("zs-zus", "zus-zr", "dzs", "dzus", "z1")
    assert augmented_state_names(plant, Feedback.STATE) == ("zs-zus", "zus-zr", "dzs", "dzus")
