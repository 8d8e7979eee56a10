"""Interval arithmetic with outward rounding, for the enclosures of the checker's scope derivation.

An :class:`Interval` ``[lo, hi]`` of binary64 numbers encloses a set of reals. Every operation returns an
interval that contains every exact result for arguments in the operands: the float result of each end
is moved outward by one ulp after ``+ - * /`` (IEEE 754 rounds each of them correctly, so one ulp is
enough) and by two ulps (sqrt) or by an absolute ``4 eps`` (sin, cos, whose values are at most 1) or a
relative four ulps (exp, log) after the library functions, which are accurate to well under one ulp on
every platform numpy/CPython support. This is the INTLAB / VSDP habit in its simplest form: no directed
rounding modes, outward steps instead.

Operations that the real function does not allow on the whole interval (a division by an interval that
contains 0, ``sqrt`` or ``log`` of an interval reaching below 0, an overflow) raise
:class:`IntervalError`: the caller cannot enclose the family there and must say so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_EPS = 2.0 ** -52
_INF = math.inf


class IntervalError(ArithmeticError):
    """An operation cannot be enclosed on the given interval (pole, domain error, overflow)."""


def _down(x: float, steps: int = 1) -> float:
    for _ in range(steps):
        x = math.nextafter(x, -_INF)
    return x


def _up(x: float, steps: int = 1) -> float:
    for _ in range(steps):
        x = math.nextafter(x, _INF)
    return x


def _finite(lo: float, hi: float, what: str) -> Interval:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise IntervalError(f"{what} overflows")
    return Interval(lo, hi)


@dataclass(frozen=True)
class Interval:
    """A closed interval ``[lo, hi]`` with ``lo <= hi`` (both finite)."""

    lo: float
    hi: float

    @classmethod
    def point(cls, x: float) -> Interval:
        """The exact binary64 number ``x``."""
        return cls(float(x), float(x))

    @classmethod
    def decimal(cls, x: int | float) -> Interval:
        """A number read from decimal text: an ``int`` (written without point or exponent) below 2^53
        is exact; anything else stands for a real within half an ulp of its binary64 value (the text
        ``1.0000000000000001`` reads as 1.0 but is not 1), so it is widened one ulp each way."""
        if isinstance(x, bool):
            raise IntervalError("a boolean is not a number")
        try:
            v = float(x)
        except OverflowError:
            raise IntervalError(f"the literal {str(x)[:20]}... is too large for binary64") from None
        if not math.isfinite(v):
            raise IntervalError(f"the literal {x!r} is not a finite binary64 number")
        if isinstance(x, int) and abs(x) < 2 ** 53:
            return cls(v, v)
        return _finite(_down(v), _up(v), "literal")

    @property
    def mid(self) -> float:
        return 0.5 * self.lo + 0.5 * self.hi

    @property
    def radius(self) -> float:
        """An upper bound of ``max |x - mid|`` over the interval."""
        return _up(max(self.hi - self.mid, self.mid - self.lo), 2)

    def contains_zero(self) -> bool:
        return self.lo <= 0.0 <= self.hi

    def __add__(self, other: Interval) -> Interval:
        return _finite(_down(self.lo + other.lo), _up(self.hi + other.hi), "sum")

    def __sub__(self, other: Interval) -> Interval:
        return _finite(_down(self.lo - other.hi), _up(self.hi - other.lo), "difference")

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __mul__(self, other: Interval) -> Interval:
        ends = [self.lo * other.lo, self.lo * other.hi, self.hi * other.lo, self.hi * other.hi]
        return _finite(_down(min(ends)), _up(max(ends)), "product")

    def __truediv__(self, other: Interval) -> Interval:
        if other.contains_zero():
            raise IntervalError(f"division by an interval containing 0 ([{other.lo:.6g}, {other.hi:.6g}])")
        ends = [self.lo / other.lo, self.lo / other.hi, self.hi / other.lo, self.hi / other.hi]
        return _finite(_down(min(ends)), _up(max(ends)), "quotient")


def square(x: Interval) -> Interval:
    """``x**2`` (tight when 0 is inside)."""
    hi = _up(max(x.lo * x.lo, x.hi * x.hi))
    lo = 0.0 if x.contains_zero() else _down(min(x.lo * x.lo, x.hi * x.hi))
    return _finite(lo, hi, "square")


def power_int(x: Interval, k: int) -> Interval:
    """``x**k`` for an integer ``k`` by repeated squaring (even powers stay non-negative)."""
    if k < 0:
        return Interval.point(1.0) / power_int(x, -k)
    result, base = Interval.point(1.0), x
    while k:
        if k & 1:
            result = result * base
        k >>= 1
        if k:
            base = square(base)
    return result


def sqrt(x: Interval) -> Interval:
    if x.lo < 0.0:
        raise IntervalError(f"sqrt of an interval reaching below 0 ([{x.lo:.6g}, {x.hi:.6g}])")
    return Interval(max(0.0, _down(math.sqrt(x.lo), 2)), _up(math.sqrt(x.hi), 2))


_TINY = 2.0 ** -1070   # 16 subnormal ulps: covers the absolute error of a result in the subnormal range


def _rel_out(lo: float, hi: float) -> tuple[float, float]:
    """Four ulps relative, plus an absolute margin for results that underflow (a subnormal has fewer
    significant bits, and an underflow to 0 hides a positive value)."""
    return lo - 4 * _EPS * abs(lo) - _TINY, hi + 4 * _EPS * abs(hi) + _TINY


def exp(x: Interval) -> Interval:
    try:
        lo, hi = _rel_out(math.exp(x.lo), math.exp(x.hi))
    except OverflowError:
        raise IntervalError("exp overflows") from None
    return _finite(max(0.0, lo), hi, "exp")


def log(x: Interval) -> Interval:
    if x.lo <= 0.0:
        raise IntervalError(f"log of an interval reaching 0 or below ([{x.lo:.6g}, {x.hi:.6g}])")
    a, b = math.log(x.lo), math.log(x.hi)
    return Interval(_down(a - 4 * _EPS * abs(a), 2), _up(b + 4 * _EPS * abs(b), 2))


def _hits(x: Interval, offset: float) -> bool:
    """Whether ``offset + 2 k pi`` lies in ``x`` for some integer k (with a generous slack)."""
    slack = 1e-12 * (1.0 + abs(x.lo) + abs(x.hi))
    k = math.ceil((x.lo - slack - offset) / (2 * math.pi))
    return offset + 2 * math.pi * k <= x.hi + slack


def _periodic(x: Interval, f, top: float, bottom: float) -> Interval:
    if x.hi - x.lo >= 2 * math.pi:
        return Interval(-1.0, 1.0)
    a, b = f(x.lo), f(x.hi)
    lo, hi = min(a, b) - 4 * _EPS, max(a, b) + 4 * _EPS
    if _hits(x, top):
        hi = 1.0
    if _hits(x, bottom):
        lo = -1.0
    return Interval(max(-1.0, lo), min(1.0, hi))


def sin(x: Interval) -> Interval:
    return _periodic(x, math.sin, math.pi / 2, -math.pi / 2)


def cos(x: Interval) -> Interval:
    return _periodic(x, math.cos, 0.0, math.pi)


def power(x: Interval, y: Interval) -> Interval:
    """``x**y``: repeated squaring for an exact integer exponent, else ``exp(y log x)`` (needs x > 0)."""
    if y.lo == y.hi and y.lo == int(y.lo) and abs(y.lo) <= 1024:
        return power_int(x, int(y.lo))
    return exp(y * log(x))


FUNCTIONS = {"sqrt": sqrt, "sin": sin, "cos": cos, "exp": exp}
PI = Interval(_down(math.pi), _up(math.pi))

__all__ = ["FUNCTIONS", "Interval", "IntervalError", "PI", "cos", "exp", "log", "power",
           "power_int", "sin", "sqrt", "square"]
