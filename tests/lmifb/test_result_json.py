"""Tests of the results.json round trip (docs/results-format.md, schema ``lmifb/result/v1``).

Equation numbers refer to the paper in ``../shared/paper/``. ``Design.from_json(json.loads(json.dumps(
d.to_json()))) == d`` for synthesized and audited designs, on parametric and on vertex plants; the gain
blocks are compared with Eqs. (21) and (41) computed here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import control
import numpy as np
import pytest

import lmifb
from lmifb import (
    DesignFileError,
    DesignSpec,
    Feedback,
    Objective,
    Region,
    load_design,
    plant_from_statespace,
    plant_from_vertices,
)
from lmifb.result import Design

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
K_SUSPENSION_VELOCITY = [[-223.8343, 384.0248, 42.6896, -25.8383, -2.7703]]   # Eq. (65)


def _doc(name: str) -> dict[str, Any]:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


def _round_trip(d: Design) -> Design:
    text = json.dumps(d.to_json(), allow_nan=False)          # every number finite
    back = Design.from_json(json.loads(text))
    assert back == d
    assert back.to_json() == d.to_json()
    return back


@pytest.mark.parametrize("name", ["pendulum_position", "quanser_suspension_velocity"])
def test_synthesized_parametric_round_trip(name: str) -> None:
    d = lmifb.synthesize(load_design(_doc(name)), solver="CLARABEL")
    back = _round_trip(d)
    doc = d.to_json()
    assert doc["schema"] == "lmifb/result/v1" and doc["design"]["mode"] == "synthesis"
    assert doc["gain"]["source"] == "synthesized" and doc["lmi"] is not None
    par = doc["plant"]["parametric"]
    assert par["interval_parameters"] == [next(iter(par["parameters"]))]
    # the mass occurs only as 1/(...): one lifted coordinate, so no physical corner per vertex
    assert par["scope"] == "box" and par["multi_affine"] is False and "vertex_parameters" not in par
    (coordinate,) = par["coordinates"]
    assert coordinate["kind"] == "lifted" and coordinate["expression"].startswith("1/(")
    assert len(par["vertex_coordinates"]) == len(doc["plant"]["vertices"]) == 2
    assert [v[coordinate["name"]] for v in par["vertex_coordinates"]] == [coordinate["min"], coordinate["max"]]
    np.testing.assert_array_equal(back.K, d.K)
    np.testing.assert_array_equal(back.X, d.X)
    assert back.spec.plant.parametric.multi_affine == d.spec.plant.parametric.multi_affine
    assert doc["design"]["scope"] == "box" and doc["design"]["max_vertices"] == 256


@pytest.mark.parametrize("feedback", ["position", "velocity", "state"])
def test_audit_round_trip_and_gain_blocks(feedback: str) -> None:
    doc = _doc("quanser_suspension_velocity")
    doc["feedback"] = feedback
    K = np.array(K_SUSPENSION_VELOCITY)
    doc["gain"] = {"K": (K[:, :4] if feedback == "state" else K).tolist(), "source": "Eq. (65)"}
    d = lmifb.audit(load_design(doc))
    out = d.to_json()
    assert out["lmi"] is None and out["solver"] is None and out["gain"]["source"] == "audit"
    assert out["design"]["mode"] == "audit"
    g = {k: None if v is None else np.array(v) for k, v in out["gain"].items() if k != "source"}
    if feedback == "velocity":                                    # Eq. (41)
        K3 = -K[:, 4:]
        np.testing.assert_allclose(g["K3"], K3)
        np.testing.assert_allclose(g["K1"], np.linalg.solve(K3, K[:, :2]), rtol=1e-12)
        np.testing.assert_allclose(g["K2"], np.linalg.solve(K3, K[:, 2:4]), rtol=1e-12)
    elif feedback == "position":                                  # Eq. (21)
        np.testing.assert_array_equal(g["K1"], K[:, :2])
        np.testing.assert_array_equal(g["K2"], K[:, 2:4])
        np.testing.assert_array_equal(g["K3"], K[:, 4:])
    else:
        assert g["K3"] is None
    _round_trip(d)


def test_vertex_plant_round_trip_synthesized_and_audit() -> None:
    par = load_design(_doc("quanser_suspension_velocity"))
    verts = [v.as_dict() for v in par.plant.vertices]
    plant = plant_from_vertices(verts, names={"states": ["a", "b", "va", "vb"]})
    spec = DesignSpec(name="v", plant=plant, feedback=Feedback.VELOCITY, region=Region(alpha=6, radius=45),
                      objective=Objective.HINF)
    d = lmifb.synthesize(spec, solver="CLARABEL")
    assert d.to_json()["plant"]["parametric"] is None
    back = _round_trip(d)
    assert back.spec.plant.parametric is None
    audited = lmifb.audit(DesignSpec(name="v", plant=plant, feedback=Feedback.VELOCITY, gain=d.K))
    _round_trip(audited)


def test_empty_matrices_follow_the_conventions() -> None:
    d = lmifb.synthesize(load_design(_doc("pendulum_position")), solver="CLARABEL")
    doc = d.to_json()
    v = doc["plant"]["vertices"][0]
    assert v["H"] == [[], []] and v["C"] == [] and v["G"] == []
    assert doc["plant"]["p"] == 0 and doc["plant"]["ny"] == 0
    assert doc["controller"]["nc"] == 1 and doc["controller"]["measurement_kind"] == ["position"]


def test_results_schema_validates_when_published() -> None:
    path = Path(lmifb.__file__).parent / "schemas" / "result-v1.json"
    if not path.exists():
        pytest.skip("result schema not shipped")
    import jsonschema

    d = lmifb.synthesize(load_design(_doc("quanser_suspension_position")), solver="CLARABEL")
    jsonschema.validate(json.loads(json.dumps(d.to_json())), json.loads(path.read_text()))


def test_from_json_refuses_another_schema() -> None:
    with pytest.raises(DesignFileError, match=r"\$\.schema: expected 'lmifb/result/v1', got 'lmifb/design/v1'"):
        Design.from_json({"schema": "lmifb/design/v1"})


def test_plant_from_statespace_round_trips_through_results() -> None:
    A = np.array([[0, 1], [-19.6, 0]])
    systems = [control.ss(A, [[0, 0], [b, 1]], [[1, 0]], [[0, 0]]) for b in (44.4444, 36.3636)]
    plant = plant_from_statespace(systems, disturbance_columns=1)
    assert (plant.m, plant.p, plant.ny) == (1, 1, 1)
    spec = DesignSpec(name="ss", plant=plant, feedback=Feedback.POSITION, gain=np.array([[778.1146, 50.2633,
                                                                                           62.2170]]))
    _round_trip(lmifb.audit(spec))


def test_from_json_refuses_vertices_the_parametric_form_does_not_give() -> None:
    doc = lmifb.audit(load_design(_doc("quanser_suspension_position") | {
        "gain": {"K": [[1.0, 2.0, 3.0, 4.0, 5.0]]}})).to_json()
    doc["plant"]["vertices"] = doc["plant"]["vertices"][:1]
    with pytest.raises(DesignFileError, match=r"\$\.plant\.vertices: 1 vertices stored, the parametric form "
                                              r"gives 2 \(scope 'box'\)"):
        Design.from_json(doc)
