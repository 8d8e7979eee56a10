"""The design file's format (issue 12): messages of the schema, inferred positions, units, the scenario
schema against :mod:`lmifb.scenarios`, and docs/design-format.md covering every field.

Equation numbers refer to the paper cited in README.md; the plants are the pendulum, Eqs. (55)-(58), and
the Quanser suspension, Eqs. (61)-(62).
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

from lmifb import scenarios
from lmifb.design_file import load_design, schema, schema_problems
from lmifb.errors import DesignFileError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SUSPENSION = json.loads((EXAMPLES / "quanser_suspension_position.json").read_text())
PENDULUM = json.loads((EXAMPLES / "pendulum_position.json").read_text())


def _with(doc, mutate):
    doc = copy.deepcopy(doc)
    mutate(doc)
    return doc


@pytest.mark.parametrize("value", ["100", [0.8, 1.2], True, None])
def test_a_parameter_that_is_neither_number_nor_interval_says_what_is_expected(value):
    doc = _with(SUSPENSION, lambda d: d["plant"]["parameters"].__setitem__("ks", value))
    assert schema_problems(doc) == [("$.plant.parameters.ks",
                                     f'must be a number or {{"min": ..., "max": ...}}, got {json.dumps(value)}')]


def test_an_interval_with_a_bad_bound_still_names_the_bound():
    doc = _with(SUSPENSION, lambda d: d["plant"]["parameters"].__setitem__("Ms", {"min": "1", "max": 2}))
    assert schema_problems(doc) == [("$.plant.parameters.Ms.min", "'1' is not of type 'number'")]


def test_inferred_positions_are_recorded_and_given_ones_are_not():
    doc = _with(PENDULUM, lambda d: d["plant"].pop("positions"))
    inferred = load_design(doc).plant
    assert inferred.positions_inferred and inferred.q == 1
    assert not load_design(PENDULUM).plant.positions_inferred
    from lmifb.result import plant_to_json

    assert plant_to_json(inferred)["positions_inferred"] is True
    assert plant_to_json(load_design(PENDULUM).plant)["positions_inferred"] is False


def test_the_cli_prints_what_it_inferred(tmp_path):
    import contextlib
    import io

    from lmifb.cli import verify_main

    doc = _with(PENDULUM, lambda d: d["plant"].pop("positions"))
    path = tmp_path / "design.json"
    path.write_text(json.dumps(doc))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = verify_main([str(path), "--out", str(tmp_path / "out"), "--no-pdf", "--no-html", "--no-simulate"])
    assert code == 0
    assert f"{path}: note: positions not given: inferred q = 1 from n = 2 states" in err.getvalue()
    result = json.loads((tmp_path / "out" / "results.json").read_text())
    assert result["plant"]["positions_inferred"] is True


def test_units_are_carried_to_results_json_with_null_where_not_given():
    from lmifb.result import plant_to_json

    units = plant_to_json(load_design(SUSPENSION).plant)["units"]
    assert units == {"states": ["m", "m", "m/s", "m/s"], "inputs": ["N"], "disturbances": ["m/s"],
                     "outputs": ["m", "m"]}
    bare = _with(PENDULUM, lambda d: d["plant"].pop("units"))
    assert plant_to_json(load_design(bare).plant)["units"] == {
        "states": None, "inputs": None, "disturbances": None, "outputs": None}
    only_inputs = _with(PENDULUM, lambda d: d["plant"].__setitem__("units", {"inputs": ["N·m"]}))
    assert plant_to_json(load_design(only_inputs).plant)["units"]["inputs"] == ["N·m"]


def test_units_round_trip_through_results_json():
    import lmifb
    from lmifb.result import Design

    design = lmifb.design(load_design(PENDULUM))
    again = Design.from_json(json.loads(json.dumps(design.to_json())))
    assert again.spec.plant.units == {"states": ("rad", "rad/s"), "inputs": ("N·m",)}


@pytest.mark.parametrize(("where", "mutate", "message"), [
    ("$.plant.units.states", lambda d: d["plant"]["units"].__setitem__("states", ["m"]), "expected 4 units"),
    ("$.output.units", lambda d: d["output"].__setitem__("units", ["m"]), "expected 2 units"),
])
def test_a_unit_list_of_the_wrong_length_is_refused_at_its_path(where, mutate, message):
    with pytest.raises(DesignFileError, match=re.escape(where) + ": " + message):
        load_design(_with(SUSPENSION, mutate))


def test_a_unit_that_is_not_a_string_is_a_schema_problem():
    doc = _with(SUSPENSION, lambda d: d["plant"]["units"].__setitem__("inputs", [1]))
    assert schema_problems(doc) == [("$.plant.units.inputs[0]", "1 is not of type 'string'")]


def _scenario_schema():
    return schema("design")["$defs"]["scenario"]


def test_the_scenario_schema_has_exactly_the_keys_scenarios_validates():
    sc = _scenario_schema()
    assert set(sc["properties"]) == set(scenarios.REQUIRED + scenarios.OPTIONAL)
    assert sc["required"] == list(scenarios.REQUIRED) and sc["additionalProperties"] is False
    assert all(prop.get("description") or "$ref" in prop for prop in sc["properties"].values())


def test_the_disturbance_schema_has_exactly_the_types_and_keys_scenarios_validates():
    dist = schema("design")["$defs"]["disturbance"]
    assert dist["properties"]["type"]["enum"] == list(scenarios._KEYS)
    for branch in dist["allOf"]:
        kind = branch["if"]["properties"]["type"]["const"]
        required, optional = scenarios._KEYS[kind]
        assert set(branch["then"].get("required", [])) == required, kind
        assert set(branch["then"]["properties"]) == required | optional | {"type"}, kind


@pytest.mark.parametrize(("mutate", "where", "message"), [
    (lambda s: s.__setitem__("colour", 1), "$.simulations[0].colour", "unknown key (allowed: name, duration"),
    (lambda s: s.__setitem__("duration", "20"), "$.simulations[0].duration", "'20' is not of type 'number'"),
    (lambda s: s["disturbance"].__setitem__("phase", 0), "$.simulations[0].disturbance.phase",
     "unknown key (allowed: type, amplitude, offset, frequency)"),
    (lambda s: s["disturbance"].__setitem__("amplitude", "big"), "$.simulations[0].disturbance.amplitude",
     "must be a number or a list of numbers, one per disturbance channel"),
    (lambda s: s.__setitem__("plant_parameters", "centre"), "$.simulations[0].plant_parameters",
     "must be 'vertices', 'corners', a list of vertex indices or {parameter: value}, got \"centre\""),
])
def test_scenario_problems_are_named_at_their_path(mutate, where, message):
    doc = _with(SUSPENSION, lambda d: mutate(d["simulations"][0]))
    problems = dict(schema_problems(doc))
    assert where in problems and message in problems[where], problems


def _fields(node, prefix=""):
    """Every property name of the design schema (resolving $defs), with its dotted place."""
    defs = schema("design")["$defs"]
    found = set()
    stack = [(node, prefix)]
    while stack:
        item, where = stack.pop()
        if isinstance(item, dict):
            if "$ref" in item and item["$ref"].startswith("#/$defs/") and where.count(".") < 4:
                stack.append((defs[item["$ref"].split("/")[-1]], where))
            for key, sub in (item.get("properties") or {}).items():
                if sub is not True:
                    found.add(key)
                    stack.append((sub, f"{where}.{key}"))
            for key in ("items", "additionalProperties", "then"):
                if isinstance(item.get(key), dict):
                    stack.append((item[key], where))
            for key in ("oneOf", "anyOf", "allOf"):
                stack += [(sub, where) for sub in item.get(key, [])]
    return found


def test_docs_design_format_documents_every_field():
    text = (ROOT / "docs" / "design-format.md").read_text()
    missing = sorted(f for f in _fields(schema("design")) if f"`{f}`" not in text)
    assert missing == []
    assert "position" in text and "velocity" in text and "disturbance_is" in text
