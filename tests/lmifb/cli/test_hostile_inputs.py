"""Hostile and malformed design files: each exits 2 with a message naming the field (JSON path), never a
traceback, and writes no output folder.

Equation numbers refer to the paper cited in README.md; the base designs are the pendulum,
Eqs. (55)-(58), and a two-vertex numeric plant.
"""

from __future__ import annotations

import copy
import json
import os

import pytest
from _cli_helpers import FAST, example, leftovers, run_cli, write_design

BASE = example("pendulum_position")
VERTEX = {"schema": "lmifb/design/v1", "name": "vertex-plant", "feedback": "position", "region": {"alpha": 1},
          "plant": {"vertices": [{"A": [[0, 1], [-2, 0]], "B": [[0], [1]]},
                                 {"A": [[0, 1], [-3, 0]], "B": [[0], [1]]}]}}


def _set(doc, path, value):
    doc = copy.deepcopy(doc)
    target = doc
    for key in path[:-1]:
        target = target[key]
    if value is _DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return json.dumps(doc)


_DELETE = object()
TEXT = json.dumps(BASE)


def _odd():
    doc = copy.deepcopy(BASE)
    doc["plant"].update(A=[[0, 1, 0], [0, 0, 1], [1, 1, 1]], B=[[0], [0], [1]])
    doc["plant"].pop("positions")
    doc["plant"].pop("names")
    return json.dumps(doc)


def _vertices(mutate):
    doc = copy.deepcopy(VERTEX)
    mutate(doc)
    return json.dumps(doc)


CASES = {
    # strict JSON
    "malformed": ('{"schema": "lmifb/design/v1", "name": ', "invalid JSON at line 1"),
    "truncated": (TEXT[: len(TEXT) // 2], "invalid JSON"),
    "duplicate-key": ('{"schema": "lmifb/design/v1", "schema": "x"}', "duplicate key 'schema'"),
    "nan": (TEXT.replace('"alpha": 2', '"alpha": NaN'), "NaN is not allowed"),
    "infinity": (TEXT.replace('"alpha": 2', '"alpha": Infinity'), "Infinity is not allowed"),
    "minus-infinity": (TEXT.replace('"radius": 40', '"radius": -Infinity'), "-Infinity is not allowed"),
    "1e400": (TEXT.replace('"alpha": 2', '"alpha": 1e400'), "1e400 overflows a double"),
    "1e400-in-matrix": (TEXT.replace("[0, 1]", "[0, 1e400]"), "1e400 overflows a double"),
    "deep-json": ("[" * 100_000 + "]" * 100_000, "invalid JSON"),
    "not-utf8": (None, "not UTF-8"),
    "empty-file": ("", "invalid JSON at line 1 column 1"),
    "top-level-array": ("[1, 2]", "$: a design file must be a JSON object"),
    # types and unknown keys (JSON Schema)
    "string-for-number": (_set(BASE, ["region", "alpha"], "2"), "$.region.alpha: '2' is not of type"),
    "bool-in-matrix": (_set(BASE, ["plant", "A"], [[0, True], ["-g/l", 0]]), "$.plant.A[0][1]"),
    "string-in-numeric-matrix": (_vertices(lambda d: d["plant"]["vertices"][0]["A"][0].__setitem__(0, "x")),
                                 "$.plant.vertices[0].A[0][0]: 'x' is not of type 'number'"),
    "unknown-key": (_set(BASE, ["colour"], "red"), "'colour' was unexpected"),
    "unknown-nested-key": (_set(BASE, ["region", "beta"], 1), "$.region: Additional properties"),
    "missing-plant": (_set(BASE, ["plant"], _DELETE), "'plant' is a required property"),
    "wrong-schema": (_set(BASE, ["schema"], "lmifb/design/v9"), "$.schema"),
    # expressions
    "unknown-name": (_set(BASE, ["plant", "A"], [[0, 1], ["-g/L", 0]]), "$.plant.A[1][0]: unknown name 'L'"),
    "import": (_set(BASE, ["plant", "A"], [[0, 1], ["__import__('os')", 0]]),
               "$.plant.A[1][0]: calling '__import__' is not allowed"),
    "attribute": (_set(BASE, ["plant", "A"], [[0, 1], ["g.real", 0]]), "$.plant.A[1][0]: attribute access"),
    "dunder-attribute": (_set(BASE, ["plant", "B"], [[0], ["().__class__"]]), "$.plant.B[1][0]"),
    "lambda": (_set(BASE, ["plant", "A"], [[0, 1], ["(lambda: 1)()", 0]]), "$.plant.A[1][0]: calling"),
    "power-tower": (_set(BASE, ["plant", "A"], [[0, 1], ["10**10**10", 0]]), "exponent"),
    "200-deep-parentheses": (_set(BASE, ["plant", "A"], [[0, 1], ["(" * 200 + "1" + ")" * 200, 0]]),
                             "$.plant.A[1][0]: expression is nested deeper than 50 levels"),
    "100kB-string": (_set(BASE, ["plant", "A"], [[0, 1], ["1+" * 50_000 + "1", 0]]), "$.plant.A[1][0]"),
    "division-by-zero": (_set(BASE, ["plant", "A"], [[0, 1], ["-g/0", 0]]), "division by zero"),
    "pole-inside-box": (_set(BASE, ["plant", "B"], [[0], ["1/(m-0.1)"]]),      # no enclosure of 1/(m - 0.1)
                        "$.plant.B[1][0]: lifting 1/(m - 0.1) over the parameter box: division by an interval "
                        "containing 0"),
    # shapes and structure
    "ragged": (_set(BASE, ["plant", "A"], [[0, 1], [0]]), "$.plant.A: ragged matrix"),
    "wrong-shape-B": (_set(BASE, ["plant", "B"], [[0], [1], [2]]), "$.plant.B: expected shape 2x1, got 3x1"),
    "n-zero": (_set(BASE, ["plant", "A"], []), "$.plant.A: must be a non-empty square matrix"),
    "odd-n": (_odd(), "got odd n = 3"),
    "positions-inconsistent": (_set(BASE, ["plant", "positions"], 2), "$.plant.positions"),
    "kinematic-relation": (_set(BASE, ["plant", "A"], [[1, 1], ["-g/l", 0]]), "A[:q,:q] must be 0"),
    "empty-vertex-list": (_vertices(lambda d: d["plant"].__setitem__("vertices", [])),
                          "$.plant.vertices: [] should be non-empty"),
    "vertices-of-different-sizes": (
        _vertices(lambda d: d["plant"]["vertices"].append(
            {"A": [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0]], "B": [[0], [0], [1], [1]]})),
        "$.plant.vertices: vertices have different sizes"),
    "vertex-B-of-other-shape": (_vertices(lambda d: d["plant"]["vertices"][1].__setitem__("B", [[0, 1], [1, 0]])),
                                "$.plant.vertices[1].B: expected shape 2x1, got 2x2"),
    "interval-min-gt-max": (_set(BASE, ["plant", "parameters", "m"], {"min": 0.2, "max": 0.1}),
                            "$.plant.parameters.m: interval has min > max"),
    # region, limits, gain
    "alpha-negative": (_set(BASE, ["region", "alpha"], -1), "$.region.alpha"),
    "radius-zero": (_set(BASE, ["region", "radius"], 0), "$.region.radius"),
    "radius-negative": (_set(BASE, ["region", "radius"], -5), "$.region.radius"),
    "theta-zero": (_set(BASE, ["region", "theta_deg"], 0), "$.region.theta_deg"),
    "theta-90": (_set(BASE, ["region", "theta_deg"], 90), "$.region.theta_deg"),
    "theta-120": (_set(BASE, ["region", "theta_deg"], 120), "$.region.theta_deg"),
    "alpha-not-below-radius": (_set(BASE, ["region"], {"alpha": 50, "radius": 40}), "need alpha < radius"),
    "u-max-zero": (_set(BASE, ["limits"], {"u_max": [0]}), "$.limits.u_max[0]"),
    "u-max-negative": (_set(BASE, ["limits"], {"u_max": [-1]}), "$.limits.u_max[0]"),
    "u-max-wrong-count": (_set(BASE, ["limits"], {"u_max": [1, 2]}), "$.limits.u_max: expected 1 values"),
    "gain-wrong-shape": (_set(BASE, ["gain"], {"K": [[1, 2]]}), "$.gain.K: expected 1x3"),
    "gain-ragged": (_set(BASE, ["gain"], {"K": [[1, 2, 3], [1]]}), "$.gain.K: expected 1x3"),
    "gain-empty": (_set(BASE, ["gain"], {"K": []}), "$.gain.K"),
    # assumptions of the method
    "det-A-zero-velocity-feedback": (
        _vertices(lambda d: (d.__setitem__("feedback", "velocity"),
                             d["plant"]["vertices"][0].__setitem__("A", [[0, 1], [0, 0]]))),
        "Theorem 4"),
    "simulation-unknown-key": (_set(BASE, ["simulations"], [{"name": "s", "duration": 1, "initial_state": [0, 0],
                                                             "colour": 1}]), "$.simulations[0].colour"),
}


def _assert_refused(res, needle, out):
    assert res.code == 2, (res.code, res.out, res.err)
    assert "Traceback" not in res.err and "internal error" not in res.err
    assert needle in res.err, res.err[:2000]
    assert not out.exists()
    assert leftovers(out.parent) == []


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_design_exits_2_with_the_json_path(tmp_path, case):
    text, needle = CASES[case]
    path = tmp_path / "design.json"
    if text is None:
        path.write_bytes(b'{"name": "\xff\xfe"}')
    else:
        path.write_text(text)
    out = tmp_path / "out"
    _assert_refused(run_cli([path, "--out", out, *FAST]), needle, out)


def test_hostile_design_json_mode_is_one_object(tmp_path):
    path = write_design(tmp_path, CASES["import"][0])
    res = run_cli([path, "--out", tmp_path / "out", "--json", *FAST])
    payload = res.json()
    assert res.code == 2 and payload["verdict"] == "bad-input" and "__import__" in payload["error"]


def test_directory_as_input_exits_2(tmp_path):
    out = tmp_path / "out"
    _assert_refused(run_cli([tmp_path, "--out", out, *FAST]), "is a directory", out)


def test_unreadable_file_exits_2(tmp_path):
    path = write_design(tmp_path, BASE)
    path.chmod(0)
    try:
        if os.access(path, os.R_OK):
            pytest.skip("running as root: chmod 000 does not make the file unreadable")
        out = tmp_path / "out"
        _assert_refused(run_cli([path, "--out", out, *FAST]), "cannot read file", out)
    finally:
        path.chmod(0o644)


def test_oversized_file_exits_2(tmp_path):
    path = tmp_path / "big.json"
    path.write_text('{"description": "' + "x" * 5_100_000 + '"}')
    out = tmp_path / "out"
    _assert_refused(run_cli([path, "--out", out, *FAST]), "larger than", out)


def test_every_problem_is_reported_not_just_the_first(tmp_path):
    doc = copy.deepcopy(BASE)
    doc["region"] = {"alpha": -1, "radius": 0}
    doc["colour"] = "red"
    res = run_cli([write_design(tmp_path, doc), "--out", tmp_path / "out", *FAST])
    assert res.code == 2
    assert "$.region.alpha" in res.err and "$.region.radius" in res.err and "'colour'" in res.err


def test_hostile_input_through_the_console_script(tmp_path):
    from _cli_helpers import run_script

    path = write_design(tmp_path, CASES["import"][0])
    res = run_script("lmifb-verify", [path, "--out", tmp_path / "out", *FAST])
    assert res.code == 2 and "__import__" in res.err and "Traceback" not in res.err
    assert not (tmp_path / "out").exists()
