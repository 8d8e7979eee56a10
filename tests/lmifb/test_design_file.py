"""Tests of lmifb.design_file: strict JSON, the schema, and the meaning checks of design.json.

Equation numbers refer to the paper in ``../shared/paper/``. Every refusal is a :class:`DesignFileError`
naming the JSON path of the problem (or an :class:`AssumptionError` for the kinematic structure of
Eq. (17)); each path below has a ``pytest.raises(..., match=...)`` test.
"""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lmifb import AssumptionError, DesignFileError, DesignSpec, Feedback, Objective, load_design
from lmifb.design_file import parse_json_text, read_json_file
from lmifb.model import Scope

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.json"))


def _doc(name: str = "quanser_suspension_position") -> dict[str, Any]:
    doc = json.loads((EXAMPLES / f"{name}.json").read_text())
    if "output" in doc:     # pinned here: the shipped examples may change their performance output
        doc["output"] = {"C": [[1, 0, 0, 0]], "D": [[0]], "G": [[0]], "names": ["zs-zus"]}
    return doc


def _refused(doc: dict[str, Any], path: str, message: str) -> DesignFileError:
    with pytest.raises(DesignFileError, match=f"{_escape(path)}: .*{message}") as info:
        load_design(doc)
    assert path in [p for p, _ in info.value.problems]
    return info.value


def _escape(path: str) -> str:
    return path.replace("$", r"\$").replace(".", r"\.").replace("[", r"\[").replace("]", r"\]")


# ---------------------------------------------------------------- strict JSON

@pytest.mark.parametrize(("text", "message"), [
    ('{"a": NaN}', "invalid JSON: NaN is not allowed in JSON"),
    ('{"a": Infinity}', "invalid JSON: Infinity is not allowed in JSON"),
    ('{"a": -Infinity}', "invalid JSON: -Infinity is not allowed in JSON"),
    ('{"a": [1e400]}', "invalid JSON: number 1e400 overflows a double"),
    ('{"a": -1e400}', "invalid JSON: number -1e400 overflows a double"),
    ('{"a": 1, "a": 2}', "invalid JSON: duplicate key 'a'"),
    ('{"plant": {"A": 1, "B": 2, "A": 3}}', "invalid JSON: duplicate key 'A'"),
    ('{"a": 1,}', "invalid JSON at line 1 column"),
    ('{"a": 1}\n}', "invalid JSON at line 2 column 1: Extra data"),
    ("[" * 100_000 + "]" * 100_000, "invalid JSON: maximum recursion depth exceeded"),
])
def test_parse_json_text_refusals(text: str, message: str) -> None:
    with pytest.raises(DesignFileError, match=rf"\$: {message}") as info:
        parse_json_text(text)
    assert info.value.problems[0][0] == "$"


def test_parse_json_text_accepts_plain_json() -> None:
    assert parse_json_text('{"a": [1, 2.5e3, -0.0], "b": {"c": null}}') == {"a": [1, 2500.0, -0.0],
                                                                            "b": {"c": None}}


def test_read_json_file_refusals(tmp_path: Path) -> None:
    with pytest.raises(DesignFileError, match="is a directory, not a design file"):
        read_json_file(tmp_path)
    with pytest.raises(DesignFileError, match="cannot read file: No such file or directory"):
        read_json_file(tmp_path / "missing.json")
    bad = tmp_path / "latin1.json"
    bad.write_bytes(b'{"name": "caf\xe9"}')
    with pytest.raises(DesignFileError, match="file is not UTF-8 text"):
        read_json_file(bad)
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 5_000_001)
    with pytest.raises(DesignFileError, match="file is larger than 5000000 bytes"):
        read_json_file(big)


def test_duplicate_key_in_a_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "dup.json"
    path.write_text('{"schema": "lmifb/design/v1", "name": "x", "name": "y"}')
    with pytest.raises(DesignFileError, match=rf"{_escape(str(path))}: \$: invalid JSON: duplicate key 'name'"):
        load_design(path)


def test_design_must_be_an_object(tmp_path: Path) -> None:
    path = tmp_path / "list.json"
    path.write_text("[1, 2]")
    with pytest.raises(DesignFileError, match=r"\$: a design file must be a JSON object"):
        load_design(path)


# ---------------------------------------------------------------- examples

@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=[p.stem for p in EXAMPLE_FILES])
def test_examples_load(path: Path) -> None:
    spec = load_design(path)
    raw = json.loads(path.read_text())
    assert spec.name == raw["name"]
    assert spec.feedback is Feedback(raw["feedback"])
    if "objective" in raw:
        assert spec.objective is Objective(raw["objective"])
    region = raw.get("region") or {}
    assert (spec.region.alpha, spec.region.radius) == (region.get("alpha"), region.get("radius"))
    assert spec.mode == ("audit" if raw.get("gain") else "synthesis")
    assert (spec.gain is None) is (raw.get("gain") is None)
    assert len(spec.plant.vertices) >= 1


def test_objective_defaults() -> None:
    doc = _doc()
    del doc["objective"]
    assert load_design(doc).objective is Objective.HINF
    doc = _doc("pendulum_position")
    del doc["objective"]
    assert load_design(doc).objective is Objective.MIN_GAIN


# ---------------------------------------------------------------- schema

def test_unknown_top_level_key_is_a_schema_problem() -> None:
    doc = _doc()
    doc["regoin"] = {}
    _refused(doc, "$", "Additional properties are not allowed \\('regoin' was unexpected\\)")


def test_schema_reports_every_problem_with_its_path() -> None:
    doc = _doc()
    doc["feedback"] = "acceleration"
    doc["region"]["alpha"] = -1
    err = _refused(doc, "$.feedback", "'acceleration' is not one of")
    assert "$.region.alpha" in [p for p, _ in err.problems]


@pytest.mark.parametrize(("key", "value", "message"), [
    ("theta_deg", 90, "greater than or equal to the maximum of 90"),
    ("theta_deg", 0, "less than or equal to the minimum of 0"),
    ("radius", 0, "less than or equal to the minimum of 0"),
])
def test_region_ranges(key: str, value: float, message: str) -> None:
    doc = _doc()
    doc["region"][key] = value
    _refused(doc, f"$.region.{key}", message)


# ---------------------------------------------------------------- expressions

@pytest.mark.parametrize(("where", "entry", "message"), [
    (("plant", "A", 2, 0), "-ks/Mss", "unknown name 'Mss'"),
    (("plant", "B", 2, 0), "__import__('os').system('true')", "is not allowed"),
    (("plant", "B", 3, 0), "Ms.__class__", "attribute access is not allowed"),
    (("plant", "H", 3, 0), "(lambda: 5)()", "is not allowed"),
    (("plant", "A", 3, 3), "(" * 60 + "1" + ")" * 60, "nested deeper than 50 levels"),
    (("plant", "A", 0, 2), "1 +", "cannot parse"),
    (("plant", "A", 0, 2), True, "True is not of type 'string'"),
    (("plant", "A", 0, 2), float("nan"), "number is not finite"),
    (("plant", "A", 0, 2), float("inf"), "number is not finite"),
    (("output", "C", 0, 0), "zs", "unknown name 'zs'"),
])
def test_bad_expression_names_its_entry(where: tuple, entry: Any, message: str) -> None:
    doc = _doc()
    block, key, i, j = where
    doc[block][key][i][j] = entry
    _refused(doc, f"$.{block}.{key}[{i}][{j}]", message)


def test_every_bad_entry_is_reported_at_once() -> None:
    doc = _doc()
    doc["plant"]["A"][2][0] = "-ks/Mss"
    doc["plant"]["B"][3][0] = "foo"
    err = _refused(doc, "$.plant.A[2][0]", "unknown name")
    assert "$.plant.B[3][0]" in [p for p, _ in err.problems]


def test_exponent_tower_is_refused() -> None:
    # a constant entry is evaluated by the affinity analysis, which names the entry (no longer a corner)
    doc = _doc()
    doc["plant"]["A"][3][1] = "10**10**10"
    with pytest.raises(DesignFileError, match=r"\$\.plant\.A\[3\]\[1\]: '10 \*\* 10 \*\* 10': exponent .* is too large"):
        load_design(doc)


def test_division_by_a_constant_zero_is_refused() -> None:
    doc = _doc("pendulum_position")
    doc["plant"]["A"][1][0] = "-g/(l - 0.5)"
    with pytest.raises(DesignFileError, match=r"\$\.plant\.A\[1\]\[0\]: '-g / \(l - 0.5\)' cannot be evaluated"):
        load_design(doc)


def test_division_of_a_parameter_by_a_constant_zero_is_refused() -> None:
    doc = _doc()
    doc["plant"]["A"][2][0] = "-Ms/(bus - 5)"
    with pytest.raises(DesignFileError, match=r"\$\.plant\.A\[2\]\[0\]: division by zero: bus - 5 = 0"):
        load_design(doc)


# ---------------------------------------------------------------- shapes

def test_ragged_matrix() -> None:
    doc = _doc()
    doc["plant"]["A"][1] = [0, 0, 0]
    _refused(doc, "$.plant.A", r"ragged matrix: rows have lengths \[3, 4\]")


@pytest.mark.parametrize(("block", "key", "value", "path", "message"), [
    ("plant", "B", [[0], [0], ["1/Ms"]], "$.plant.B", "expected shape 4x1, got 3x1"),
    ("plant", "H", [[0, 1], [-1, 1], [0, 1], ["bus/Mus", 1]], None, None),
    ("output", "C", [[1, 0, 0]], "$.output.C", "expected shape 1x4, got 1x3"),
    ("output", "D", [[0, 0]], "$.output.D", "expected shape 1x1, got 1x2"),
    ("output", "G", [[0], [0]], "$.output.G", "expected shape 1x1, got 2x1"),
    ("plant", "A", [[0, 1, 0], [0, 0, 1], [0, 0, 0]], "$.plant.positions", "n = 3 states must equal 2\\*positions"),
    ("plant", "A", [[0, 1], [1, 0], [0, 0]], "$.plant.A", "must be a non-empty square matrix"),
])
def test_wrong_shapes(block: str, key: str, value: Any, path: str | None, message: str | None) -> None:
    doc = _doc()
    doc[block][key] = value
    if path is None:   # H with 2 columns makes G (1x1) the wrong shape
        _refused(doc, "$.output.G", "expected shape 1x2, got 1x1")
    else:
        _refused(doc, path, message)


def test_odd_state_count_without_positions() -> None:
    doc = _doc("pendulum_position")
    del doc["plant"]["positions"]
    doc["plant"]["A"] = [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
    doc["plant"]["B"] = [[0], [0], [1]]
    del doc["plant"]["names"]
    _refused(doc, "$.plant.A", "got odd n = 3")


def test_vertex_plants_of_different_sizes() -> None:
    doc = _doc("pendulum_position")
    doc["plant"] = {"vertices": [{"A": [[0, 1], [-1, 0]], "B": [[0], [1]]},
                                 {"A": np.zeros((4, 4)).tolist(), "B": [[0], [0], [1], [1]]}]}
    _refused(doc, "$.plant.vertices", r"vertices have different sizes: \[2, 4\]")


def test_vertex_plant_output_cannot_use_names() -> None:
    doc = _doc("pendulum_position")
    doc["plant"] = {"vertices": [{"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "H": [[0], [1]]}]}
    doc["output"] = {"C": [["k", 0]]}
    _refused(doc, "$.output.C[0][0]", "unknown name 'k'")


# ---------------------------------------------------------------- meaning

def test_interval_with_min_above_max() -> None:
    doc = _doc()
    doc["plant"]["parameters"]["Ms"] = {"min": 2.45, "max": 1.455}
    _refused(doc, "$.plant.parameters.Ms", r"interval has min > max \(2.45 > 1.455\)")


@pytest.mark.parametrize(("alpha", "radius"), [(48, 48), (50, 48)])
def test_alpha_at_least_radius_is_an_empty_region(alpha: float, radius: float) -> None:
    doc = _doc()
    doc["region"] = {"alpha": alpha, "radius": radius}
    _refused(doc, "$.region", "empty region: .*need alpha < radius")


def test_hinf_without_disturbance() -> None:
    doc = _doc("pendulum_position")
    doc["objective"] = "hinf"
    _refused(doc, "$.objective", "'hinf' needs a disturbance \\(plant H\\) and a performance output")


def test_hinf_without_output() -> None:
    doc = _doc()
    del doc["output"]
    _refused(doc, "$.objective", "'hinf' needs a disturbance")


def test_u_max_needs_one_value_per_input() -> None:
    doc = _doc()
    doc["limits"] = {"u_max": [1.0, 2.0]}
    _refused(doc, "$.limits.u_max", "expected 1 values \\(one per input\\), got 2")


@pytest.mark.parametrize(("feedback", "K", "message"), [
    ("position", [[1, 2, 3, 4]], "expected 1x5 for position feedback"),
    ("state", [[1, 2, 3, 4, 5]], "expected 1x4 for state feedback"),
    ("velocity", [[1, 2], [3]], "got ragged"),
])
def test_audit_gain_shape(feedback: str, K: list, message: str) -> None:
    doc = _doc()
    doc["feedback"] = feedback
    doc["gain"] = {"K": K}
    _refused(doc, "$.gain.K", message)


def test_audit_gain_is_kept() -> None:
    doc = _doc()
    doc["gain"] = {"K": [[1, 2, 3, 4, 5]], "source": "paper Eq. (64)"}
    spec = load_design(doc)
    assert spec.mode == "audit" and spec.gain_source == "paper Eq. (64)"
    np.testing.assert_array_equal(spec.gain, [[1, 2, 3, 4, 5]])


def test_kinematic_violation_in_a_file(tmp_path: Path) -> None:
    doc = _doc()
    doc["plant"]["A"][0][0] = 1.0
    path = tmp_path / "design.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(AssumptionError, match=rf"{_escape(str(path))}: kinematic structure: A\[:q,:q\] must be 0"):
        load_design(path)


@pytest.mark.parametrize(("key", "row", "col", "value"), [
    ("A", 0, 2, "1 + 0*Ms"),     # the same S at both corners, but decided on the tree: refused (issue 16.1)
    ("A", 0, 2, "Ms"),
    ("H", 1, 0, "-Ms"),
    ("B", 1, 0, "0*Ms"),
])
def test_kinematic_rows_must_not_depend_on_interval_parameters(key: str, row: int, col: int, value: str) -> None:
    doc = _doc()
    doc["plant"][key][row][col] = value
    _refused(doc, f"$.plant.{key}[{row}][{col}]",
             r"depends on interval parameter 'Ms'; the kinematic rows d' = S v \+ E w must not depend on "
             r"interval parameters \(the position-only / velocity-only realization uses one S and E\)")


def test_kinematic_rows_may_use_fixed_parameters() -> None:
    doc = _doc()
    doc["plant"]["A"][0][2] = "Mus"          # fixed parameter (value 1): a constant, accepted
    assert load_design(doc).plant.S[0, 0] == 1.0


@pytest.mark.parametrize(("change", "message"), [      # parameter-dependent rows: the test above
    (("B", 1, 0, "0.5"), r"B\[:q\] must be 0"),
    (("A", 1, 2, "1"), r"S = A\[:q,q:\] must be invertible"),
])
def test_kinematics_from_expressions(change: tuple, message: str) -> None:
    doc = _doc()
    key, i, j, value = change
    doc["plant"][key][i][j] = value
    if (key, i, j) == ("A", 1, 2):      # S = [[1, -1], [1, -1]]
        doc["plant"]["A"][1][3] = -1
    with pytest.raises(AssumptionError, match=message):
        load_design(doc)


def test_load_design_does_not_mutate_its_input() -> None:
    doc = _doc()
    before = copy.deepcopy(doc)
    load_design(doc)
    assert doc == before


# ---------------------------------------------------------------- scope, vertex limit, binding (issue 10)

def test_source_sha256_is_the_hash_of_the_canonical_document(tmp_path: Path) -> None:
    doc = _doc()
    doc["description"] = "Ms ∈ [1.455, 2.45]"            # non-ASCII: hashed as UTF-8, not escaped
    path = tmp_path / "design.json"
    path.write_text(json.dumps(doc, indent=4), encoding="utf-8")      # formatting does not matter
    canonical = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    expected = hashlib.sha256(canonical).hexdigest()
    assert load_design(path).source_sha256 == expected
    assert load_design(doc).source_sha256 == expected
    assert load_design(doc).to_json()["source_sha256"] == expected
    doc["region"]["alpha"] = 7
    assert load_design(doc).source_sha256 != expected


def test_a_spec_built_in_python_has_no_source_hash() -> None:
    spec = load_design(_doc())
    assert DesignSpec(name="x", plant=spec.plant, feedback=Feedback.POSITION).source_sha256 is None


def test_scope_and_vertex_limit_defaults() -> None:
    spec = load_design(_doc())
    assert spec.scope is Scope.BOX and spec.max_vertices == 256
    assert spec.to_json()["scope"] == "box" and spec.to_json()["max_vertices"] == 256


def test_polytope_scope_uses_the_corners_of_the_physical_box() -> None:
    doc = _doc()
    doc["scope"] = "polytope"
    spec = load_design(doc)
    assert spec.scope is Scope.POLYTOPE and spec.to_json()["scope"] == "polytope"
    par = spec.plant.parametric
    assert [(c.name, c.kind, c.lo, c.hi) for c in par.coordinates] == [("Ms", "parameter", 1.455, 2.45)]
    assert [v.B[2, 0] for v in spec.plant.vertices] == [1 / 1.455, 1 / 2.45]   # min of Ms first


def test_box_scope_vertices_are_ordered_by_the_lifted_coordinate() -> None:
    spec = load_design(_doc())
    (c,) = spec.plant.parametric.coordinates
    assert c.name == "1/(Ms)"
    assert [v.B[2, 0] for v in spec.plant.vertices] == [c.lo, c.hi]     # 1/Ms min first: Ms = 2.45


def test_vertex_limit_from_the_file() -> None:
    doc = _doc()
    doc["max_vertices"] = 1
    _refused(doc, "$.max_vertices", r"2\*\*1 = 2 vertices, above the limit max_vertices = 1; interval "
                                    r"parameters: none; lifted coordinates: 1/\(Ms\) \(first at \$\.plant\.A\[2\]\[0\]\)")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("max_vertices", 5000, "5000 is greater than the maximum of 4096"),
    ("max_vertices", 0, "0 is less than the minimum of 1"),
    ("max_vertices", 2.5, "2.5 is not of type 'integer'"),
    ("scope", "hull", "'hull' is not one of"),
])
def test_scope_and_vertex_limit_schema(key: str, value: Any, message: str) -> None:
    doc = _doc()
    doc[key] = value
    _refused(doc, f"$.{key}", message)


def _vertex_doc() -> dict[str, Any]:
    doc = _doc()
    spec = load_design(doc)
    doc["plant"] = {"vertices": [{k: v.tolist() for k, v in vertex.as_dict().items() if k in "ABH"}
                                 for vertex in spec.plant.vertices], "positions": 2}
    return doc


def test_a_vertex_plant_has_the_polytope_scope() -> None:
    assert load_design(_vertex_doc()).scope is Scope.POLYTOPE
    doc = _vertex_doc()
    doc["scope"] = "box"
    _refused(doc, "$.scope", "'box' needs a parameter box")


def test_design_spec_refuses_a_scope_that_is_not_the_plant_s() -> None:
    plant = load_design(_doc()).plant
    with pytest.raises(DesignFileError, match=r"\$\.scope: 'polytope' differs from the plant's scope 'box'"):
        DesignSpec(name="x", plant=plant, feedback=Feedback.POSITION, scope=Scope.POLYTOPE)
    with pytest.raises(DesignFileError, match=r"\$\.max_vertices: must be in 1\.\.4096, got 0"):
        DesignSpec(name="x", plant=plant, feedback=Feedback.POSITION, max_vertices=0)


@pytest.mark.parametrize(("region", "path", "words"), [
    ({"alpha": 10 ** 400, "radius": 10 ** 401}, "$.region.alpha", "too large for binary64"),
    ({"alpha": 2 ** 53, "radius": 2 ** 53 + 1}, "$.region", "one binary64 number"),
])
def test_region_numbers_binary64_cannot_resolve_are_refused_with_a_true_message(region, path, words):
    """10**400 is no double (a refusal, not an OverflowError); 2^53 < 2^53 + 1 is a region that is not
    empty but that the design's binary64 arithmetic cannot tell from an empty one (sixth red team)."""
    doc = json.loads((EXAMPLES / "pendulum_position.json").read_text(encoding="utf-8"))
    doc.pop("simulations", None)
    doc["region"] = region
    with pytest.raises(DesignFileError) as info:
        load_design(doc)
    problems = info.value.problems
    assert any(p == path and words in msg for p, msg in problems), problems
    assert not any("empty region" in msg for _, msg in problems)
