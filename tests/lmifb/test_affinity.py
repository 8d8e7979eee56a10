"""Tests of lmifb._affinity: the exact multi-affinity analysis and the lifting of the parameter box (issue 10).

Equation numbers refer to the paper in ``../shared/paper/``; the polytope is Eq. (3). Expected coordinates are
written by hand from the rule; ranges are checked against closed forms and against a dense numpy sampling of
the box written here; the property test checks, for random expression trees, that every sampled physical
plant is the multilinear interpolation of the vertices at a point of the coordinate box (so it lies in their
convex hull). Every refusal has a ``match=`` test.
"""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import SEEDS, expression_trees, parameter_boxes

from lmifb import DesignFileError, load_design
from lmifb.design_file import build_plant
from lmifb.model import PolytopicPlant, Scope
from lmifb.result import parametric_to_json

BOX = {"p": {"min": 0.5, "max": 2.0}, "q": {"min": 1.0, "max": 3.0}, "r": {"min": -1.0, "max": 1.0},
       "k": {"min": 1.0, "max": 2.0}, "e": {"min": -1.0, "max": 1.0}, "th": {"min": -0.5, "max": 1.0},
       "m": 3.0, "kg": 2.0}
NUMPY = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "exp": np.exp, "pi": np.pi}


def _numpy_eval(source: str, env: dict[str, Any]) -> Any:
    """The test's own evaluator: Python's parser with numpy functions (the strings are written or drawn
    here, never read from a user)."""
    return eval(compile(source, "<entry>", "eval"), {"__builtins__": {}}, {**NUMPY, **env})  # noqa: S307


def _plant(entries: dict[str, Any], params: dict[str, Any] | None = None, scope: Scope = Scope.BOX,
           max_vertices: int = 256) -> PolytopicPlant:
    """A one-degree-of-freedom plant with the given entries (keys ``A10 A11 B1 H1 C0 C1 D G``)."""
    get = lambda key: entries.get(key, 0)  # noqa: E731
    plant = {"parameters": BOX if params is None else params, "positions": 1,
             "A": [[0, 1], [get("A10"), get("A11")]], "B": [[0], [get("B1") or 1]], "H": [[0], [get("H1")]]}
    output = {"C": [[get("C0"), get("C1")]], "D": [[get("D")]], "G": [[get("G")]]}
    return build_plant(plant, output, scope, max_vertices)


def _coordinates(plant: PolytopicPlant) -> list[tuple[str, str]]:
    return [(c.name, c.kind) for c in plant.parametric.coordinates]


# ---------------------------------------------------------------- exact classification

@pytest.mark.parametrize(("source", "parameters"), [
    ("2*p+q", ["p", "q"]),
    ("p*q", ["p", "q"]),
    ("p*q*r", ["p", "q", "r"]),
    ("k/m", ["k"]),                    # m fixed: a constant denominator
    ("(p+1)*q", ["p", "q"]),
    ("-2*r + 0.5*k - k/2 + sqrt(kg)*e", ["r", "k", "e"]),
])
def test_multi_affine_entries_are_not_lifted(source: str, parameters: list[str]) -> None:
    plant = _plant({"A10": source})
    assert plant.parametric.multi_affine
    assert _coordinates(plant) == [(n, "parameter") for n in parameters]
    assert len(plant.vertices) == 2 ** len(parameters)


@pytest.mark.parametrize(("source", "coordinates"), [
    ("p*q**2", [("p", "parameter"), ("q ** 2", "lifted")]),
    ("kg*e*cos(th)", [("e", "parameter"), ("cos(th)", "lifted")]),
    ("sin(4*pi*p)", [("sin(4 * pi * p)", "lifted")]),
    ("p*p", [("p * p", "lifted")]),
    ("1/p", [("1/(p)", "lifted")]),
    ("sqrt(p)", [("sqrt(p)", "lifted")]),
    ("exp(p)", [("exp(p)", "lifted")]),
])
def test_non_multi_affine_entries_are_lifted(source: str, coordinates: list[tuple[str, str]]) -> None:
    plant = _plant({"A10": source})
    assert not plant.parametric.multi_affine
    assert _coordinates(plant) == coordinates


@pytest.mark.parametrize(("source", "low", "high"), [
    ("1/p", 0.5, 2.0),
    ("sqrt(p)", math.sqrt(0.5), math.sqrt(2.0)),
    ("exp(p)", math.exp(0.5), math.exp(2.0)),
    ("cos(th)", math.cos(1.0), 1.0),              # maximum at th = 0 inside the interval
    ("sin(4*pi*p)", -1.0, 1.0),
    ("r**2", 0.0, 1.0),                           # even power of an interval containing 0
    ("r**3", -1.0, 1.0),
    ("q**-2", 1 / 9, 1.0),
    ("2**q", 2.0, 8.0),
])
def test_enclosures_are_tight_for_monotone_pieces(source: str, low: float, high: float) -> None:
    (c,) = [c for c in _plant({"A10": source}).parametric.coordinates if c.kind == "lifted"]
    assert c.lo <= low and c.hi >= high
    assert c.lo == pytest.approx(low, rel=1e-14, abs=1e-300) and c.hi == pytest.approx(high, rel=1e-14)


def test_the_vertices_are_the_lifted_form_at_the_corners() -> None:
    plant = _plant({"A10": "kg*e*cos(th)"})
    (e, c) = plant.parametric.coordinates
    corners = list(itertools.product((e.lo, e.hi), (c.lo, c.hi)))    # first coordinate slowest
    assert [v.A[1, 0] for v in plant.vertices] == [2.0 * a * b for a, b in corners]


def test_one_atom_for_every_division_by_the_same_denominator() -> None:
    plant = _plant({"A10": "-ks/Ms", "A11": "-bs/Ms", "B1": "1/Ms"},
                   {"Ms": {"min": 1.455, "max": 2.45}, "ks": 900, "bs": 7.5})
    assert _coordinates(plant) == [("1/(Ms)", "lifted")]
    assert len(plant.vertices) == 2


@pytest.mark.parametrize(("entries", "coordinates"), [
    ({"A10": "p/(1+p)"}, ["p", "1/(1 + p)"]),                     # a product with its own coordinate
    ({"A10": "p**1*q"}, ["p", "q"]),                               # literal exponent 1
    ({"A10": "p**0*q"}, ["q"]),                                    # literal exponent 0
    ({"A10": "p**1.0"}, ["p ** 1.0"]),                             # a float exponent is lifted, as in proofs_check
    ({"A10": "sin(1e17*p) - sin(1.00000000000000001e17*p)"},     # one double, two decimals: two atoms
     ["sin(1e+17 * p)", "sin(1e+17 * p)'"]),
    ({"A10": "sin(0.10*p) - sin(1e-1*p)"}, ["sin(0.1 * p)"]),     # one decimal spelled twice: one atom
    ({"A10": "p**(2-1)"}, ["p ** (2 - 1)"]),                       # not a literal: lifted
    ({"A10": "2**p"}, ["2 ** p"]),
    ({"A10": "sin(1/p)"}, ["sin(1 / p)"]),                         # taken whole: no nested atom
    ({"A10": "(1/p)*(1/p)"}, ["1 / p * (1 / p)"]),                 # the inner 1/(p) is used nowhere else
    ({"A10": "(1/p)*(1/p) + 1/p"}, ["1/(p)", "1 / p * (1 / p)"]),  # created first, inside the product
    ({"A10": "(1/p)/p"}, ["1 / p / p"]),
    ({"A10": "exp(q)", "B1": "sin(p)", "C0": "p"}, ["p", "exp(q)", "sin(p)"]),   # parameters, then A, B, C
    ({"A10": "sqrt(kg)*p + m"}, ["p"]),                            # constants are evaluated
    ({"A10": "p", "G": "sin(q)", "H1": "exp(r)"}, ["p", "exp(r)", "sin(q)"]),   # H before G
])
def test_coordinates_follow_the_rule(entries: dict[str, str], coordinates: list[str]) -> None:
    assert [name for name, _ in _coordinates(_plant(entries))] == coordinates


def test_an_unused_interval_parameter_is_not_a_coordinate() -> None:
    plant = _plant({"A10": "p"})
    assert plant.parametric.interval_names == ("p", "q", "r", "k", "e", "th")
    assert _coordinates(plant) == [("p", "parameter")] and len(plant.vertices) == 2


def test_a_parameter_only_inside_atoms_is_not_a_coordinate() -> None:
    # the Quanser case: Ms only through 1/Ms, so the proof is on the box with two vertices
    plant = _plant({"A10": "exp(p)", "A11": "1/q"})
    assert _coordinates(plant) == [("exp(p)", "lifted"), ("1/(q)", "lifted")]


def test_an_interval_one_ulp_wide_is_a_coordinate() -> None:
    lo = 1.0
    plant = _plant({"A10": "p*q"}, {"p": {"min": lo, "max": math.nextafter(lo, 2.0)}, "q": 2.0})
    assert _coordinates(plant) == [("p", "parameter")]
    assert [v.A[1, 0] for v in plant.vertices] == [2.0, 2.0 * math.nextafter(lo, 2.0)]


# ---------------------------------------------------------------- scope

def test_polytope_scope_uses_the_corners_of_the_box_and_does_not_cover_it() -> None:
    params = {"p": {"min": 0.0, "max": 1.0}}
    corners = _plant({"A10": "sin(4*pi*p)"}, params, Scope.POLYTOPE)
    assert _coordinates(corners) == [("p", "parameter")] and not corners.parametric.multi_affine
    values = [v.A[1, 0] for v in corners.vertices]
    assert max(abs(v) for v in values) < 1e-15          # sin(0) and sin(4 pi)
    # ... but the physical plant at p = 1/8 has A[1,0] = 1: the corners' hull misses it
    assert abs(math.sin(4 * math.pi / 8) - 1.0) < 1e-15
    box = _plant({"A10": "sin(4*pi*p)"}, params)
    (c,) = box.parametric.coordinates
    assert (c.lo, c.hi) == (-1.0, 1.0)
    block = parametric_to_json(corners.parametric)
    assert block["scope"] == "polytope" and block["vertex_parameters"] == [{"p": 0.0}, {"p": 1.0}]
    assert "vertex_parameters" not in parametric_to_json(box.parametric)


def test_results_block_names_the_coordinates() -> None:
    block = parametric_to_json(_plant({"A10": "kg*e*cos(th)"}).parametric)
    assert block["multi_affine"] is False and block["scope"] == "box"
    assert [(c["name"], c["kind"], c["expression"]) for c in block["coordinates"]] == [
        ("e", "parameter", "e"), ("cos(th)", "lifted", "cos(th)")]
    assert block["coordinates"][0]["min"] == -1.0 and block["coordinates"][0]["max"] == 1.0
    assert [set(v) for v in block["vertex_coordinates"]] == [{"e", "cos(th)"}] * 4


# ---------------------------------------------------------------- refusals

@pytest.mark.parametrize(("entries", "message"), [
    ({"A10": "1/(p - 1)"}, r"\$\.plant\.A\[1\]\[0\]: lifting 1/\(p - 1\) over the parameter box: division by an "
                           r"interval containing 0"),
    ({"C1": "q/(r + 0.5)"}, r"\$\.output\.C\[0\]\[1\]: lifting 1/\(r \+ 0\.5\) over the parameter box: division "
                            r"by an interval containing 0"),
    ({"A10": "sqrt(th)"}, r"\$\.plant\.A\[1\]\[0\]: lifting sqrt\(th\) .*sqrt of an interval reaching below 0"),
    ({"A10": "th**0.5"}, r"non-integer power 0\.5 of an interval reaching below 0"),
    ({"A10": "r**-1"}, r"division by an interval containing 0"),
    ({"A10": "exp(1000*p)"}, r"lifting exp\(1000 \* p\) .*exp overflows"),
    ({"A10": "p**100"}, r"exponent 100 is too large"),
    ({"A10": "th**p"}, r"parameter-dependent exponent needs a base > 0"),
])
def test_an_atom_without_an_enclosure_is_refused(entries: dict[str, str], message: str) -> None:
    with pytest.raises(DesignFileError, match=message):
        _plant(entries)


def test_a_kinematic_row_that_depends_on_a_parameter_is_refused() -> None:
    raw = {"parameters": {"p": {"min": -1.0, "max": 1.0}}, "A": [[0, "2/(exp(p)+exp(-p))"], [-1, -1]],
           "B": [[0], [1]]}
    with pytest.raises(DesignFileError, match=re.escape(
            "$.plant.A[0][1]: depends on interval parameter 'p'; the kinematic rows d' = S v + E w must not "
            "depend on interval parameters (the position-only / velocity-only realization uses one S and E)")):
        build_plant(raw, None)


def test_the_vertex_limit_names_the_lifted_coordinates_and_the_count() -> None:
    with pytest.raises(DesignFileError, match=re.escape(
            "$.max_vertices: the polytope would have 2**3 = 8 vertices, above the limit max_vertices = 4; "
            "interval parameters: q; lifted coordinates: sin(p) (first at $.plant.A[1][0]); "
            "1/(r + 2) (first at $.output.C[0][0])")):
        _plant({"A10": "sin(p)*q", "C0": "1/(r+2)"}, max_vertices=4)
    assert len(_plant({"A10": "sin(p)*q", "C0": "1/(r+2)"}, max_vertices=8).vertices) == 8


def test_the_vertex_limit_applies_to_the_polytope_scope_too() -> None:
    params = {f"p{j}": {"min": 0.0, "max": 1.0} for j in range(9)}
    with pytest.raises(DesignFileError, match=r"2\*\*9 = 512 vertices, above the limit max_vertices = 256"):
        _plant({"A10": "+".join(params)}, params, Scope.POLYTOPE)


# ---------------------------------------------------------------- property: the box lies in the hull

def _multilinear(plant: PolytopicPlant, coords: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Interpolation of the vertex matrices at coordinate values (first coordinate slowest)."""
    cs = plant.parametric.coordinates
    t = [(x - c.lo) / (c.hi - c.lo) for x, c in zip(coords, cs, strict=True)]
    out = {}
    for key in ("A", "B", "H", "C", "D", "G"):
        total = 0.0
        for index, vertex in enumerate(plant.vertices):
            bits = [(index >> (len(cs) - 1 - j)) & 1 for j in range(len(cs))]
            weight = np.prod([tj if b else 1 - tj for tj, b in zip(t, bits, strict=True)], axis=0)
            total = total + np.multiply.outer(weight, getattr(vertex, key))
        out[key] = total
    return out


ENTRY_KEYS = ("A10", "A11", "B1", "H1", "C0", "D", "G")


@settings(max_examples=100)      # derandomized in the ci profile; the tree space is large
@given(box=parameter_boxes(), data=st.data(), seed=SEEDS)
def test_every_sampled_plant_of_the_box_lies_in_the_hull_of_the_vertices(box, data, seed) -> None:
    keys = data.draw(st.lists(st.sampled_from(ENTRY_KEYS), min_size=1, max_size=3, unique=True))
    entries = {key: data.draw(expression_trees(box, max_depth=3)) for key in keys}
    params = {k: {"min": lo, "max": hi} for k, (lo, hi) in box.items()}
    try:
        plant = _plant(entries, params, max_vertices=256)
    except DesignFileError as exc:     # legitimate refusals of a random tree (not a soundness question)
        assume(not re.search(r"overflows|too large|max_vertices", str(exc)))
        raise
    rng = np.random.default_rng(seed)
    names = list(box)
    corners = np.array(list(itertools.product(*box.values()))).T
    sample = np.hstack([corners, np.array([rng.uniform(lo, hi, 300) for lo, hi in box.values()])])
    env = dict(zip(names, sample, strict=True))
    coords = []
    for c in plant.parametric.coordinates:
        values = env[c.name] if c.kind == "parameter" else _numpy_eval(c.expression, env)
        values = np.broadcast_to(np.asarray(values, dtype=float), sample.shape[1:])
        assert np.all((c.lo <= values) & (values <= c.hi)), f"{c.expression} leaves [{c.lo}, {c.hi}]"
        coords.append(values)
    interpolated = _multilinear(plant, coords) if coords else None
    for key in ENTRY_KEYS:
        physical = np.broadcast_to(_numpy_eval(str(entries.get(key, 0 if key != "B1" else 1)), env),
                                   sample.shape[1:])
        matrix, i, j = {"A10": ("A", 1, 0), "A11": ("A", 1, 1), "B1": ("B", 1, 0), "H1": ("H", 1, 0),
                        "C0": ("C", 0, 0), "D": ("D", 0, 0), "G": ("G", 0, 0)}[key]
        vertex_values = np.array([getattr(v, matrix)[i, j] for v in plant.vertices])
        got = interpolated[matrix][:, i, j] if interpolated is not None else vertex_values[0]
        scale = max(1.0, float(np.max(np.abs(vertex_values))), float(np.max(np.abs(physical))))
        np.testing.assert_allclose(got, physical, rtol=0, atol=1e-9 * scale, err_msg=f"{key} = {entries.get(key)}")


# ---------------------------------------------------------------- the shipped examples

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.json"))
EXPECTED_COORDINATES = {"quanser_suspension": ["1/(Ms)"], "pendulum": ["1/(m * l ** 2)"],
                        "mimo_building": ["k", "1/(m)"]}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_shipped_examples_are_proved_on_the_box(path: Path) -> None:
    spec = load_design(path)
    (names,) = [v for k, v in EXPECTED_COORDINATES.items() if path.stem.startswith(k)]
    par = spec.plant.parametric
    assert spec.scope is Scope.BOX and [c.name for c in par.coordinates] == names
    assert len(spec.plant.vertices) == 2 ** len(names)
