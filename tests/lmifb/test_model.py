"""Tests of lmifb.model and lmifb._parametric: polytopic mechanical plants, Eqs. (1)-(4) and (17).

Equation numbers refer to the paper in ``../shared/paper/``. The kinematic structure ``d' = S v + E w``
(``A[:q,:q] = 0``, ``A[:q,q:] = S`` invertible, ``B[:q] = 0``, ``H[:q] = E``, identical at every vertex) is
checked on random mechanical plants from ``tests/strategies.py``; every refusal has a ``match=`` test.
"""

from __future__ import annotations

import itertools
import re

import control
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import mechanical_plants

from lmifb import AssumptionError, DesignFileError, plant_from_statespace, plant_from_vertices
from lmifb._parametric import compile_matrix, parse_parameters, polytope_vertices
from lmifb.design_file import build_plant
from lmifb.model import ParametricForm, Scope

SUSPENSION_PARAMETERS = {"Ms": {"min": 1.455, "max": 2.45}, "Mus": 1.0, "ks": 900, "kus": 2500,
                         "bs": 7.5, "bus": 5}
SUSPENSION_A = [[0, 0, 1, -1], [0, 0, 0, 1], ["-ks/Ms", 0, "-bs/Ms", "bs/Ms"],
                ["ks/Mus", "-kus/Mus", "bs/Mus", "-(bs+bus)/Mus"]]
SUSPENSION_B = [[0], [0], ["1/Ms"], ["-1/Mus"]]
SUSPENSION_H = [[0], [-1], [0], ["bus/Mus"]]


def _canonical_vertex(q: int = 1, m: int = 1) -> dict[str, np.ndarray]:
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-np.eye(q), -0.1 * np.eye(q)]])
    B = np.vstack([np.zeros((q, m)), np.ones((q, m))])
    return {"A": A, "B": B}


# ---------------------------------------------------------------- plant_from_vertices

@given(mechanical_plants(q_max=4, m_max=3))
def test_mechanical_plants_are_accepted_with_their_s_and_e(pl: dict) -> None:
    ny = 1
    C = np.ones((ny, 2 * pl["q"]))
    v = {"A": pl["A"], "B": pl["B"], "H": pl["H"] if pl["p"] else None, "C": C}
    plant = plant_from_vertices([v, v], positions=pl["q"])
    assert (plant.n, plant.q, plant.m, plant.p, plant.ny) == (2 * pl["q"], pl["q"], pl["m"], pl["p"], ny)
    np.testing.assert_array_equal(plant.S, pl["S"])
    np.testing.assert_array_equal(plant.E, pl["E"])
    expected_canonical = np.array_equal(pl["S"], np.eye(pl["q"])) and not np.any(pl["E"])
    assert plant.canonical is bool(expected_canonical)
    assert plant.vertices[0].D.shape == (ny, pl["m"]) and not np.any(plant.vertices[0].D)
    assert plant.vertices[0].G.shape == (ny, pl["p"])


def test_default_names_and_missing_matrices() -> None:
    plant = plant_from_vertices([_canonical_vertex(2, 1)])
    assert plant.state_names == ("x1", "x2", "x3", "x4")
    assert plant.input_names == ("u1",)
    assert plant.disturbance_names == () and plant.output_names == ()
    assert plant.p == 0 and plant.ny == 0
    assert plant.vertices[0].H.shape == (4, 0) and plant.vertices[0].C.shape == (0, 4)
    assert plant.canonical


def test_one_dimensional_b_is_refused() -> None:
    v = {"A": [[0, 1], [-1, 0]], "B": [0, 2]}
    with pytest.raises(DesignFileError, match=r"\$\.plant\.vertices\[0\]\.B: must be a 2-D matrix, got 1-D"):
        plant_from_vertices([v])


def test_at_is_the_convex_combination_of_eq_3() -> None:
    v1, v2 = _canonical_vertex(), _canonical_vertex()
    v2 = {"A": v2["A"] * np.array([[1, 1], [3, 5]]), "B": 4 * v2["B"]}
    plant = plant_from_vertices([v1, v2])
    mid = plant.at([0.25, 0.75])
    np.testing.assert_allclose(mid.A, 0.25 * v1["A"] + 0.75 * v2["A"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(mid.B, 0.25 * v1["B"] + 0.75 * v2["B"], rtol=0, atol=1e-15)


@pytest.mark.parametrize("beta", [[0.5, 0.6], [1.2, -0.2], [1.0], [0.5, 0.25, 0.25]])
def test_at_refuses_points_off_the_simplex(beta: list[float]) -> None:
    plant = plant_from_vertices([_canonical_vertex(), _canonical_vertex()])
    with pytest.raises(ValueError, match="unit simplex of dimension 2"):
        plant.at(beta)


def _kinematic_cases() -> list[tuple[str, list[dict], str]]:
    good = _canonical_vertex()
    bad_a = {"A": [[0.5, 1], [-1, 0]], "B": good["B"]}
    bad_b = {"A": good["A"], "B": [[1.0], [1.0]]}
    other_s = {"A": [[0, 2.0], [-1, 0]], "B": good["B"]}
    h1 = {**good, "H": [[0.0], [1.0]]}
    h2 = {**good, "H": [[0.3], [1.0]]}
    singular_s = {"A": np.array([[0, 0, 1, 1], [0, 0, 1, 1], [-1, 0, 0, 0], [0, -1, 0, 0]]),
                  "B": [[0], [0], [1], [0]]}
    return [
        ("A[:q,:q]", [bad_a], r"A\[:q,:q\] must be 0 .*vertex 1 has A\[:q,:q\] != 0 with q = 1"),
        ("B[:q]", [good, bad_b], r"B\[:q\] must be 0 .*vertex 2 has B\[:q\] != 0"),
        ("S differs", [good, other_s], r"S = A\[:q,q:\] must be the same at every vertex; vertex 2"),
        ("E differs", [h1, h2], r"E = H\[:q\] must be the same at every vertex; vertex 2"),
        ("S singular", [singular_s], r"S = A\[:q,q:\] must be invertible .*smallest singular value"),
    ]


@pytest.mark.parametrize(("label", "vertices", "message"), _kinematic_cases(),
                         ids=[c[0] for c in _kinematic_cases()])
def test_kinematic_violations_raise_assumption_error(label: str, vertices: list[dict], message: str) -> None:
    with pytest.raises(AssumptionError, match=message):
        plant_from_vertices(vertices)


@given(mechanical_plants(q_max=3, m_max=2), st.data())
def test_any_perturbation_of_the_kinematic_rows_is_refused(pl: dict, data: st.DataObject) -> None:
    q = pl["q"]
    i, j = data.draw(st.integers(0, q - 1)), data.draw(st.integers(0, q - 1))
    A = pl["A"].copy()
    A[i, j] = 0.25
    with pytest.raises(AssumptionError, match=r"A\[:q,:q\] must be 0"):
        plant_from_vertices([{"A": A, "B": pl["B"]}])
    B = pl["B"].copy()
    B[i, 0] = -0.5
    with pytest.raises(AssumptionError, match=r"B\[:q\] must be 0"):
        plant_from_vertices([{"A": pl["A"], "B": B}])
    A2 = pl["A"].copy()
    A2[i, q + j] += 0.125
    with pytest.raises(AssumptionError, match="must be the same at every vertex; vertex 2"):
        plant_from_vertices([{"A": pl["A"], "B": pl["B"]}, {"A": A2, "B": pl["B"]}])


@pytest.mark.parametrize(("vertices", "kwargs", "path", "message"), [
    ([], {}, r"\$\.plant\.vertices", "at least one vertex is required"),
    ([{"A": [[0, 1, 0], [0, 0, 1], [0, 0, 0]], "B": [[0], [0], [1]]}], {},
     r"\$\.plant\.positions", "n = 3 states must be 2\\*positions"),
    ([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]]}], {"positions": 2},
     r"\$\.plant\.positions", "n = 2 states must be 2\\*positions \\(positions = 2\\)"),
    ([{"A": [[0, 1]], "B": [[0]]}], {}, r"\$\.plant\.vertices\[0\]\.A", "must be square and non-empty"),
    ([{"A": [[0, 1], [-1, 0]], "B": [[0], [1], [2]]}], {}, r"\$\.plant\.vertices\[0\]\.B",
     "expected shape 2xNone, got 3x1"),
    ([{"A": [[0, 1], [-1, 0]], "B": np.zeros((2, 0))}], {}, r"\$\.plant\.B", "at least one input"),
    ([{"A": [[0, 1], [-1, float("nan")]], "B": [[0], [1]]}], {}, r"\$\.plant\.vertices\[0\]\.A",
     "entries must be finite numbers"),
    ([{"A": [[0, 1], [-1, float("inf")]], "B": [[0], [1]]}], {}, r"\$\.plant\.vertices\[0\]\.A",
     "entries must be finite numbers"),
    ([{"A": [[[0, 1], [-1, 0]]], "B": [[0], [1]]}], {}, r"\$\.plant\.vertices\[0\]\.A", "must be a 2-D matrix"),
    ([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]]}, {"A": [[0, 1], [-1, 0]], "B": [[0, 0], [1, 1]]}], {},
     r"\$\.plant\.vertices\[1\]\.B", "expected shape 2x1, got 2x2"),
    ([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "H": [[0], [1]]}, {"A": [[0, 1], [-1, 0]], "B": [[0], [1]]}],
     {}, r"\$\.plant\.vertices\[1\]\.H", "missing \\(vertex 1 has H\\)"),
    ([{"A": [[0, 1], [-1, 0]], "B": [[0], [1]], "C": [[1, 0, 0]]}], {}, r"\$\.plant\.vertices\[0\]\.C",
     "expected shape Nonex2, got 1x3"),
])
def test_malformed_vertices_raise_design_file_error(vertices: list, kwargs: dict, path: str,
                                                    message: str) -> None:
    with pytest.raises(DesignFileError, match=f"{path}: .*{message}") as info:
        plant_from_vertices(vertices, **kwargs)
    assert info.value.problems


def test_wrong_number_of_names_is_refused() -> None:
    with pytest.raises(DesignFileError, match=r"\$\.plant\.names\.states: expected 2 names, got 3"):
        plant_from_vertices([_canonical_vertex()], names={"states": ["a", "b", "c"]})


# ---------------------------------------------------------------- plant_from_statespace

@given(mechanical_plants(q_max=3, m_max=2))
def test_plant_from_statespace_with_python_control(pl: dict) -> None:
    n, m, p = 2 * pl["q"], pl["m"], pl["p"]
    C = np.arange(2 * n, dtype=float).reshape(2, n)
    D = np.ones((2, m + p))
    sys = control.ss(pl["A"], np.hstack([pl["B"], pl["H"]]), C, D)
    plant = plant_from_statespace([sys, sys], positions=pl["q"], disturbance_columns=p, output_rows=1)
    v = plant.vertices[1]
    np.testing.assert_array_equal(v.A, pl["A"])
    np.testing.assert_array_equal(v.B, pl["B"])
    np.testing.assert_array_equal(v.H, pl["H"])
    np.testing.assert_array_equal(v.C, C[:1])
    np.testing.assert_array_equal(v.D, D[:1, :m])
    np.testing.assert_array_equal(v.G, D[:1, m:])
    assert (plant.m, plant.p, plant.ny, len(plant.vertices)) == (m, p, 1, 2)
    np.testing.assert_array_equal(plant.S, pl["S"])


def test_plant_from_statespace_validates_kinematics() -> None:
    sys = control.ss([[0.1, 1], [-1, 0]], [[0], [1]], [[1, 0]], [[0]])
    with pytest.raises(AssumptionError, match=r"A\[:q,:q\] must be 0"):
        plant_from_statespace([sys])


# ---------------------------------------------------------------- parametric forms

def _suspension_plant():
    return build_plant({"parameters": SUSPENSION_PARAMETERS, "A": SUSPENSION_A, "B": SUSPENSION_B,
                        "H": SUSPENSION_H, "positions": 2}, {"C": [[1, 0, 0, 0]]})


def test_suspension_is_reparametrized_by_one_over_ms() -> None:
    # Ms occurs only as /Ms (Eq. (61)): one lifted coordinate 1/Ms, whose two ends are the physical plants
    plant = _suspension_plant()
    par = plant.parametric
    assert par is not None and par.interval_names == ("Ms",)
    assert not par.multi_affine
    assert [(c.name, c.kind) for c in par.coordinates] == [("1/(Ms)", "lifted")]
    (c,) = par.coordinates
    assert c.lo <= 1 / 2.45 and c.hi >= 1 / 1.455
    assert c.lo == pytest.approx(1 / 2.45, rel=1e-15) and c.hi == pytest.approx(1 / 1.455, rel=1e-15)
    assert len(plant.vertices) == 2
    for vertex, ms in zip(plant.vertices, (2.45, 1.455), strict=True):   # min of 1/Ms is Ms = 2.45
        np.testing.assert_allclose(vertex.A[2], [-900 / ms, 0, -7.5 / ms, 7.5 / ms], rtol=1e-14)
        np.testing.assert_allclose(vertex.B[2], [1 / ms], rtol=1e-14)


def test_affine_entry_is_recognized() -> None:
    raw = {"parameters": {"k": {"min": 1, "max": 3}, "c": {"min": 0.1, "max": 0.2}},
           "A": [[0, 1], ["-k", "-2*c + 0.5*k - k/2"]], "B": [[0], ["1 + 0*k"]]}
    par = build_plant(raw, None).parametric
    assert par is not None
    assert par.multi_affine
    assert [(c.name, c.kind, c.lo, c.hi) for c in par.coordinates] == [("k", "parameter", 1.0, 3.0),
                                                                      ("c", "parameter", 0.1, 0.2)]


def test_a_ratio_gets_the_numerator_and_the_reciprocal_as_coordinates() -> None:
    raw = {"parameters": {"k": {"min": 1, "max": 3}, "m": {"min": 1, "max": 2}},
           "A": [[0, 1], ["-k/m", 0]], "B": [[0], [1]]}
    plant = build_plant(raw, None)
    assert [c.name for c in plant.parametric.coordinates] == ["k", "1/(m)"]
    # vertices: (k, 1/m) in {1, 3} x {1/2, 1}, first coordinate slowest
    np.testing.assert_allclose([-v.A[1, 0] for v in plant.vertices], [0.5, 1.0, 1.5, 3.0], rtol=1e-15)


def test_vertex_order_is_lexicographic_first_parameter_slowest() -> None:
    raw = {"parameters": {"a": {"min": 1, "max": 2}, "fixed": 7, "b": {"min": 10, "max": 20},
                          "c": {"min": 100, "max": 200}},
           "A": [[0, 1], ["-(a + b + c)", "-fixed"]], "B": [[0], [1]]}
    plant = build_plant(raw, None)
    assert plant.parametric.interval_names == ("a", "b", "c")
    expected_corners = list(itertools.product((1.0, 2.0), (10.0, 20.0), (100.0, 200.0)))
    corners = plant.parametric.corners()
    assert [(c["a"], c["b"], c["c"]) for c in corners] == expected_corners
    assert [-v.A[1, 0] for v in plant.vertices] == [sum(c) for c in expected_corners]
    assert all(v.A[1, 1] == -7.0 for v in plant.vertices)
    assert plant.parametric.vertex_coordinates() == corners


def test_evaluate_uses_the_nominal_value_for_missing_names() -> None:
    par = _suspension_plant().parametric
    mid = par.evaluate({})
    assert mid.A[2, 0] == pytest.approx(-900 / ((1.455 + 2.45) / 2), rel=1e-14)


def test_point_parameters_are_not_vertices() -> None:
    raw = {"parameters": {"k": 2.0}, "A": [[0, 1], ["-k", 0]], "B": [[0], [1]]}
    plant = build_plant(raw, None)
    assert len(plant.vertices) == 1 and plant.parametric.interval_names == ()
    assert plant.vertices[0].A[1, 0] == -2.0


@pytest.mark.parametrize(("spec", "message"), [
    ({"k": {"min": 3, "max": 1}}, r"\$\.plant\.parameters\.k: interval has min > max \(3 > 1\)"),
    ({"pi": 3}, "'pi' is reserved"),
    ({"sqrt": 3}, "'sqrt' is reserved"),
    ({"k": float("inf")}, "bounds must be finite numbers"),
])
def test_parameter_problems(spec: dict, message: str) -> None:
    _, problems = parse_parameters(spec)
    assert problems
    assert any(re.search(message, f"{p}: {m}") for p, m in problems)


def test_compile_matrix_reports_ragged_and_non_list() -> None:
    _, problems = compile_matrix([[1, 2], [3]], set(), "$.plant.A")
    assert problems == [("$.plant.A", "ragged matrix: rows have lengths [1, 2]")]
    _, problems = compile_matrix("1", set(), "$.plant.A")
    assert problems == [("$.plant.A", "must be a list of rows")]


def test_corner_evaluation_failure_is_a_design_file_error() -> None:
    compiled, _ = compile_matrix([[0, 1], ["1/k", 0]], {"k"}, "$.plant.A")
    shapes = {"A": (2, 2), "B": (2, 0), "H": (2, 0), "C": (0, 2), "D": (0, 0), "G": (0, 0)}
    form = ParametricForm(parameters={"k": (0.0, 1.0)}, interval_names=("k",),
                          sources={"A": [["0", "1"], ["1/k", "0"]]}, compiled={"A": compiled},
                          shapes=shapes, scope=Scope.POLYTOPE, multi_affine=False)
    with pytest.raises(DesignFileError, match=r"\$\.plant: at parameters \{'k': 0.0\}: '1/k' cannot be evaluated"):
        polytope_vertices(form)


def test_expression_singular_on_the_box_is_a_design_file_error() -> None:
    # the enclosure of 1/k over k in [0, 1] does not exist (the old message said "inside the parameter box")
    raw = {"parameters": {"k": {"min": 0.0, "max": 1.0}}, "A": [[0, 1], ["1/k", 0]], "B": [[0], [1]]}
    with pytest.raises(DesignFileError, match=r"\$\.plant\.A\[1\]\[0\]: lifting 1/\(k\) over the parameter box: "
                                              r"division by an interval containing 0"):
        build_plant(raw, None)
