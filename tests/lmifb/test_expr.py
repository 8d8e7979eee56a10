"""Tests of lmifb._expr, the safe evaluator of design.json matrix entries.

Equation numbers refer to the paper in ``../shared/paper/``. Expected values are closed forms computed with
:mod:`math`; every refusal path of the grammar has a ``pytest.raises(..., match=...)`` test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import expression_trees, hazardous_expression_trees

from lmifb._expr import (
    MAX_DEPTH,
    MAX_LENGTH,
    Expression,
    ExpressionError,
    compile_vector,
    parse_entry,
)

NAMES = frozenset({"Ms", "Mus", "ks", "bs", "bus", "m", "l", "g"})
ENV = {"Ms": 1.455, "Mus": 1.0, "ks": 900.0, "bs": 7.5, "bus": 5.0, "m": 0.1, "l": 0.5, "g": 9.8}


@pytest.mark.parametrize(("source", "expected"), [
    ("-ks/Ms", -900.0 / 1.455),                                   # Eq. (61), A[2][0]
    ("-(bs+bus)/Mus", -12.5),                                      # Eq. (61), A[3][3]
    ("1/(m*l**2)", 1.0 / (0.1 * 0.25)),                            # Eq. (56), B[1]
    ("-g/l", -19.6),                                               # Eq. (58)
    ("+2 - -3", 5.0),
    ("2**-1", 0.5),
    ("sqrt(ks) * cos(0) + sin(pi/2) - exp(0)", 30.0),
    ("pi", math.pi),
    ("  3.5e-1 ", 0.35),
])
def test_expression_values(source: str, expected: float) -> None:
    assert Expression(source, NAMES).evaluate(ENV) == pytest.approx(expected, rel=1e-15)


def test_names_used_excludes_constants_and_functions() -> None:
    e = Expression("sqrt(ks/Ms) + pi * bs", NAMES)
    assert e.names_used == {"ks", "Ms", "bs"}


def test_evaluate_broadcasts_arrays() -> None:
    grid = np.array([1.0, 2.0, 4.0])
    out = Expression("1/Ms", NAMES).evaluate({"Ms": grid})
    np.testing.assert_array_equal(out, 1.0 / grid)


@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(0.1, 1e3))
def test_arithmetic_matches_python(a: float, b: float, c: float) -> None:
    e = Expression("(a + b) * c - a / c + (b - a) ** 2", {"a", "b", "c"})
    expected = (a + b) * c - a / c + (b - a) ** 2
    assert e.evaluate({"a": a, "b": b, "c": c}) == pytest.approx(expected, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize(("source", "message"), [
    ("Mss + 1", "unknown name 'Mss'"),
    ("x1", "unknown name 'x1'"),
    ("__import__('os')", "calling '__import__' is not allowed"),
    ("open('/etc/passwd')", "calling 'open' is not allowed"),
    ("Ms.real", "attribute access is not allowed"),
    ("(1).__class__", "attribute access is not allowed"),
    ("np.sqrt(2)", "calling 'that expression' is not allowed"),
    ("lambda: 1", "'Lambda' is not allowed"),
    ("[1, 2]", "'List' is not allowed"),
    ("Ms if Ms else 1", "'IfExp' is not allowed"),
    ("Ms < 2", "'Compare' is not allowed"),
    ("Ms // 2", "'BinOp' is not allowed"),
    ("Ms % 2", "'BinOp' is not allowed"),
    ("not Ms", "'UnaryOp' is not allowed"),
    ("'abc'", "only numbers are allowed"),
    ("True", "only numbers are allowed"),
    ("1j", "only numbers are allowed"),
    ("sqrt(1, 2)", r"sqrt\(\) takes exactly one argument"),
    ("sqrt(x=1)", r"sqrt\(\) takes exactly one argument"),
    ("1 +", "cannot parse"),
    ("", "cannot parse"),
    ("1e400", "number is not finite"),
])
def test_grammar_refusals(source: str, message: str) -> None:
    with pytest.raises(ExpressionError, match=message):
        Expression(source, NAMES)


def test_huge_tower_exponent_is_refused_at_evaluation() -> None:
    e = Expression("10**10**10", NAMES)       # parses (the grammar allows **), value would be 10**(1e10)
    with pytest.raises(ExpressionError, match=r"exponent .* is too large"):
        e.evaluate({})


def test_exponent_cap_is_inclusive() -> None:
    assert Expression("2**64", NAMES).evaluate({}) == 2.0**64
    with pytest.raises(ExpressionError, match="too large"):
        Expression("2**65", NAMES).evaluate({})


def test_deep_nesting_is_refused() -> None:
    deep = "(" * (MAX_DEPTH + 1) + "1" + ")" * (MAX_DEPTH + 1)
    with pytest.raises(ExpressionError, match="nested deeper than"):
        Expression(deep, NAMES)


def test_deep_tree_without_parentheses_is_refused() -> None:
    chain = "-" * (MAX_DEPTH + 5) + "1"
    with pytest.raises(ExpressionError, match="nested deeper than"):
        Expression(chain, NAMES)


def test_very_long_expression_is_refused() -> None:
    with pytest.raises(ExpressionError, match=f"longer than {MAX_LENGTH}"):
        Expression("1+" * MAX_LENGTH + "1", NAMES)


@pytest.mark.parametrize(("source", "env"), [
    ("1/Ms", {"Ms": 0.0}),
    ("exp(Ms)", {"Ms": 1e4}),
    ("sqrt(Ms)", {"Ms": -1.0}),
    ("Ms**64 * Ms**64 * Ms**64", {"Ms": 1e10}),
])
def test_non_finite_values_are_refused(source: str, env: dict[str, float]) -> None:
    with pytest.raises(ExpressionError, match="cannot be evaluated|does not evaluate to a finite number"):
        Expression(source, NAMES).evaluate(env)


def test_non_string_expression_is_refused() -> None:
    with pytest.raises(ExpressionError, match="must be a string"):
        Expression(3.0, NAMES)  # type: ignore[arg-type]


def test_parse_entry_numbers_and_strings() -> None:
    assert parse_entry(3, NAMES) == 3.0
    assert isinstance(parse_entry(-2.5, NAMES), float)
    entry = parse_entry("ks/Ms", NAMES)
    assert isinstance(entry, Expression)
    assert entry.evaluate(ENV) == pytest.approx(900 / 1.455)


@pytest.mark.parametrize(("value", "message"), [
    (True, "true/false is not a number"),
    (float("nan"), "number is not finite"),
    (float("inf"), "number is not finite"),
    (None, "expected a number or an expression string, got NoneType"),
    ([1.0], "expected a number or an expression string, got list"),
])
def test_parse_entry_refusals(value: object, message: str) -> None:
    with pytest.raises(ExpressionError, match=message):
        parse_entry(value, NAMES)


# compile_vector: the one-call evaluation of a nonlinear plant model's right-hand side

_SIGNALS = ("x1", "x2", "u1", "m")
_VALUES = st.one_of(st.floats(-1e3, 1e3, allow_nan=False), st.sampled_from([0.0, -0.0, 1e200, -1e-200, 700.0]))


def _one_by_one(exprs: list[Expression], env: dict[str, float]) -> list[float] | tuple[type, str]:
    """The reference: :meth:`Expression.evaluate` on each expression, or the error it raises."""
    try:
        return [float(e.evaluate(env)) for e in exprs]
    except Exception as exc:  # noqa: BLE001 -- the error itself is the expected outcome
        return type(exc), str(exc)


def _vector(exprs: list[Expression], order: list[str], values: list[float]) -> list[float] | tuple[type, str]:
    try:
        return compile_vector(exprs, order)(values)
    except Exception as exc:  # noqa: BLE001
        return type(exc), str(exc)


@given(st.lists(expression_trees(_SIGNALS), min_size=1, max_size=3), st.lists(_VALUES, min_size=4, max_size=4))
def test_compile_vector_agrees_with_evaluate(sources: list[str], values: list[float]) -> None:
    exprs = [Expression(s, frozenset(_SIGNALS)) for s in sources]
    env = dict(zip(_SIGNALS, values, strict=True))
    assert _vector(exprs, list(_SIGNALS), values) == _one_by_one(exprs, env)


@given(st.lists(hazardous_expression_trees(_SIGNALS), min_size=1, max_size=3),
       st.lists(_VALUES, min_size=4, max_size=4))
def test_compile_vector_raises_what_evaluate_raises(sources: list[str], values: list[float]) -> None:
    exprs = [Expression(s, frozenset(_SIGNALS)) for s in sources]
    env = dict(zip(_SIGNALS, values, strict=True))
    assert _vector(exprs, list(_SIGNALS), values) == _one_by_one(exprs, env)


def test_compile_vector_names_the_failing_entry() -> None:
    exprs = [Expression("x1 + 1", {"x1", "x2"}), Expression("1/x2", {"x1", "x2"}),
             Expression("sqrt(x1)", {"x1", "x2"})]
    evaluate = compile_vector(exprs, ["x1", "x2"])
    assert evaluate([4.0, 2.0]) == [5.0, 0.5, 2.0]
    with pytest.raises(ExpressionError, match=r"'1/x2' cannot be evaluated \(division by zero"):
        evaluate([4.0, 0.0])
    with pytest.raises(ExpressionError, match=r"'sqrt\(x1\)' cannot be evaluated"):
        evaluate([-1.0, 1.0])
    with pytest.raises(ExpressionError, match=r"'x1 \+ 1' does not evaluate to a finite number"):
        compile_vector(exprs[:1], ["x1"])([1.7e308])
    with pytest.raises(ExpressionError, match=r"exponent 100.0 is too large"):
        compile_vector([Expression("x1**x2", {"x1", "x2"})], ["x1", "x2"])([2.0, 100.0])


def test_compile_vector_later_names_win() -> None:
    """The order is read like a dict built from it: a later duplicate wins."""
    evaluate = compile_vector([Expression("a - b", {"a", "b"})], ["a", "b", "a"])
    assert evaluate([1.0, 2.0, 10.0]) == [8.0]
