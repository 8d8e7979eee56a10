"""Tests of lmifb._interval: outward-rounded interval arithmetic (the enclosures of the lifting, issue 10).

Equation numbers refer to the paper in ``../shared/paper/`` (none are implemented here). Expectations are
exact: ``+ - * /`` and integer powers are checked with :class:`fractions.Fraction` at the endpoints and at
points inside, the functions with mpmath at 40 digits; every refusal has a ``match=`` test.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from lmifb._expr import ExpressionError
from lmifb._interval import Interval, cos, exp, power, power_interval, sin, sqrt

FLOATS = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@st.composite
def intervals(draw, lo=-1e6, hi=1e6):
    a, b = draw(st.floats(lo, hi)), draw(st.floats(lo, hi))
    return Interval(min(a, b), max(a, b))


def _points(x: Interval) -> list[Fraction]:
    lo, hi = Fraction(x.lo), Fraction(x.hi)
    return [lo, hi, (lo + hi) / 2, lo + (hi - lo) / 3]


def _inside(value: Fraction | mpmath.mpf, x: Interval) -> bool:
    return Fraction(x.lo) <= value <= Fraction(x.hi) if isinstance(value, Fraction) else x.lo <= value <= x.hi


@given(intervals(), intervals())
def test_arithmetic_encloses_the_exact_result(a: Interval, b: Interval) -> None:
    for x in _points(a):
        for y in _points(b):
            assert _inside(x + y, a + b) and _inside(x - y, a - b) and _inside(x * y, a * b)
            if not b.lo <= 0 <= b.hi:
                assert _inside(x / y, a / b)
            assert _inside(-x, -a)


def test_every_operation_rounds_one_ulp_outward() -> None:
    one = Interval.point(1.0)
    assert one + one == Interval(math.nextafter(2.0, 0.0), math.nextafter(2.0, 3.0))
    assert one * Interval.point(3.0) == Interval(math.nextafter(3.0, 0.0), math.nextafter(3.0, 4.0))
    assert -Interval(1.0, 2.0) == Interval(-2.0, -1.0)                 # negation is exact


@given(intervals(-30, 30), st.integers(-6, 6))
def test_integer_powers_enclose_the_exact_result(x: Interval, k: int) -> None:
    assume(k >= 0 or min(abs(x.lo), abs(x.hi)) > 1e-50)      # 1/x**|k| would overflow
    if k < 0 and x.lo <= 0 <= x.hi:
        with pytest.raises(ExpressionError, match="division by an interval containing 0"):
            power(x, float(k))
        return
    enclosure = power(x, float(k))
    for t in _points(x):
        assert _inside(t ** k, enclosure)


@pytest.mark.parametrize(("x", "k", "low", "high"), [
    (Interval(-1.0, 2.0), 2, 0.0, 4.0),            # even power, 0 inside: minimum 0
    (Interval(-3.0, -2.0), 2, 4.0, 9.0),
    (Interval(-2.0, 1.0), 3, -8.0, 1.0),           # odd power: monotone
    (Interval(-1.0, 2.0), 0, 1.0, 1.0),
    (Interval(2.0, 4.0), -1, 0.25, 0.5),
])
def test_integer_power_cases(x: Interval, k: int, low: float, high: float) -> None:
    y = power(x, float(k))
    assert y.lo <= low and y.hi >= high
    assert y.lo == pytest.approx(low, rel=1e-14, abs=1e-15) and y.hi == pytest.approx(high, rel=1e-14)


mpmath.mp.dps = 40


@pytest.mark.parametrize(("fn", "reference"), [(sin, mpmath.sin), (cos, mpmath.cos), (exp, mpmath.exp),
                                                (sqrt, mpmath.sqrt)])
@given(x=intervals(0.0, 50.0))
def test_functions_enclose_the_true_values(fn, reference, x: Interval) -> None:
    enclosure = fn(x)
    grid = [mpmath.mpf(x.lo) + (mpmath.mpf(x.hi) - mpmath.mpf(x.lo)) * i / 64 for i in range(65)]
    assert all(enclosure.lo <= reference(t) <= enclosure.hi for t in grid)


@pytest.mark.parametrize(("fn", "x", "low", "high"), [
    (sin, Interval(0.0, math.pi), 0.0, 1.0),               # maximum at pi/2
    (sin, Interval(4.0, 5.0), -1.0, math.sin(4.0)),        # minimum at 3 pi/2
    (cos, Interval(3.0, 3.5), -1.0, math.cos(3.5)),        # minimum at pi
    (cos, Interval(-0.5, 1.0), math.cos(1.0), 1.0),        # maximum at 0
    (cos, Interval(0.1, 0.2), math.cos(0.2), math.cos(0.1)),
    (sin, Interval(0.0, 7.0), -1.0, 1.0),                  # wider than 2 pi
])
def test_trigonometric_extrema(fn, x: Interval, low: float, high: float) -> None:
    y = fn(x)
    assert y.lo <= low and y.hi >= high and -1.0 <= y.lo and y.hi <= 1.0
    assert y.lo == pytest.approx(low, abs=1e-15) and y.hi == pytest.approx(high, abs=1e-15)


def test_non_integer_and_interval_exponents() -> None:
    y = power(Interval(4.0, 9.0), 0.5)
    assert y.lo <= 2.0 and y.hi >= 3.0 and y.hi == pytest.approx(3.0, rel=1e-15)
    z = power_interval(Interval.point(2.0), Interval(-1.0, 3.0))
    assert z.lo <= 0.5 and z.hi >= 8.0


@pytest.mark.parametrize(("call", "message"), [
    (lambda: Interval(1.0, 2.0) / Interval(-1.0, 1.0), r"division by an interval containing 0 \(\[-1, 1\]\)"),
    (lambda: Interval(1.0, 2.0) / Interval(0.0, 1.0), "division by an interval containing 0"),
    (lambda: sqrt(Interval(-1e-300, 1.0)), "sqrt of an interval reaching below 0"),
    (lambda: power(Interval(-1.0, 1.0), 0.5), "non-integer power 0.5 of an interval reaching below 0"),
    (lambda: power(Interval(0.0, 1.0), -0.5), "non-integer power -0.5 of an interval reaching 0"),
    (lambda: power(Interval(1.0, 2.0), 65.0), "exponent 65 is too large"),
    (lambda: power_interval(Interval(0.0, 2.0), Interval(1.0, 2.0)), "needs a base > 0"),
    (lambda: power_interval(Interval(1.0, 2.0), Interval(1.0, 100.0)), "exponent 100 is too large"),
    (lambda: exp(Interval(0.0, 1000.0)), "exp overflows at 1000"),
    (lambda: Interval(1e308, 1e308) + Interval(1e308, 1e308), "interval bound overflows"),
    (lambda: power(Interval(1e200, 1e201), 2.0), "power overflows"),
    (lambda: Interval(2.0, 1.0), "empty interval"),
])
def test_refusals(call, message: str) -> None:
    with pytest.raises(ExpressionError, match=message):
        call()
