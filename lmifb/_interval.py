"""Rigorous interval arithmetic with outward rounding, for enclosing a sub-expression over the parameter box.

Equation numbers refer to the paper in ``../shared/paper/`` (this module implements none: it serves the
lifting of non-multi-affine entries, issue 10, in :mod:`lmifb._affinity`). Its one job: given intervals
that contain the true arguments, return an interval that contains the true result.

Rounding rule (the checker, ``proofs_check``, uses the same one):

* ``+ - * /``: the round-to-nearest result, then one ulp outward (:func:`math.nextafter`). Round to
  nearest is within half an ulp of the exact value, so one ulp outward encloses it. Negation is exact
  and not widened.
* ``sqrt exp sin cos`` and powers with a non-integer or interval exponent: the library value, then two
  ulps outward (libm is accurate to well under one ulp for these); then clamped to the function's range
  (``sqrt``, ``exp`` and even powers are ``>= 0``, ``sin``/``cos`` lie in ``[-1, 1]``).
* integer powers ``x**k``: ``|x|**k`` by ``k - 1`` multiplications, each rounded one ulp outward, with
  the even/odd case analysis (an even power of an interval containing 0 has lower bound 0).
* ``sin``/``cos``: the endpoint values, widened, and ``+-1`` wherever a critical point ``k pi/2`` may lie
  in the interval (a near-miss counts as inside: that only widens the bound to its true global value).

Every refusal raises :class:`~lmifb._expr.ExpressionError` with the reason: division by an interval that
contains 0, ``sqrt`` of an interval reaching below 0, a non-integer power of an interval reaching below 0,
overflow.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ._expr import MAX_EXPONENT, ExpressionError

_HALF_PI = math.pi / 2
_TRIG_EXACT_LIMIT = 1e15      # beyond this k pi/2 cannot be located in floats: use [-1, 1]


def _down(x: float, ulps: int = 1) -> float:
    for _ in range(ulps):
        x = math.nextafter(x, -math.inf)
    return x


def _up(x: float, ulps: int = 1) -> float:
    for _ in range(ulps):
        x = math.nextafter(x, math.inf)
    return x


@dataclass(frozen=True)
class Interval:
    """A closed interval ``[lo, hi]`` of finite floats (``lo <= hi``)."""

    lo: float
    hi: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi)):
            raise ExpressionError(f"interval bound overflows ([{self.lo}, {self.hi}])")
        if self.lo > self.hi:
            raise ExpressionError(f"empty interval [{self.lo}, {self.hi}]")

    @classmethod
    def point(cls, x: float) -> Interval:
        """The degenerate interval ``[x, x]`` (a constant, no rounding error attached)."""
        return cls(float(x), float(x))

    def contains(self, x: float) -> bool:
        return self.lo <= x <= self.hi

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Interval) -> Interval:
        return Interval(_down(self.lo + other.lo), _up(self.hi + other.hi))

    def __sub__(self, other: Interval) -> Interval:
        return Interval(_down(self.lo - other.hi), _up(self.hi - other.lo))

    def __mul__(self, other: Interval) -> Interval:
        products = [a * b for a in (self.lo, self.hi) for b in (other.lo, other.hi)]
        return Interval(_down(min(products)), _up(max(products)))

    def __truediv__(self, other: Interval) -> Interval:
        if other.lo <= 0.0 <= other.hi:
            raise ExpressionError(f"division by an interval containing 0 ([{other.lo:.17g}, {other.hi:.17g}])")
        quotients = [a / b for a in (self.lo, self.hi) for b in (other.lo, other.hi)]
        return Interval(_down(min(quotients)), _up(max(quotients)))

    def __str__(self) -> str:
        return f"[{self.lo:.17g}, {self.hi:.17g}]"


def _guarded(fn: Callable[[float], float], x: float, what: str) -> float:
    try:
        return fn(x)
    except (OverflowError, ValueError):
        raise ExpressionError(f"{what} overflows at {x:.17g}") from None


def sqrt(x: Interval) -> Interval:
    """Enclosure of :math:`\\sqrt{x}`; refuses an interval that reaches below 0."""
    if x.lo < 0.0:
        raise ExpressionError(f"sqrt of an interval reaching below 0 ({x})")
    return Interval(max(0.0, _down(math.sqrt(x.lo), 2)), _up(math.sqrt(x.hi), 2))


def exp(x: Interval) -> Interval:
    """Enclosure of :math:`e^x` (monotone)."""
    lo, hi = _guarded(math.exp, x.lo, "exp"), _guarded(math.exp, x.hi, "exp")
    return Interval(max(0.0, _down(lo, 2)), _up(hi, 2))


def _trig(x: Interval, fn: Callable[[float], float], top: int, bottom: int) -> Interval:
    """``fn`` is 1 at ``k pi/2`` with ``k = top (mod 4)`` and -1 at ``k = bottom (mod 4)``."""
    if x.hi - x.lo >= 2 * math.pi or max(abs(x.lo), abs(x.hi)) > _TRIG_EXACT_LIMIT:
        return Interval(-1.0, 1.0)
    a, b = fn(x.lo), fn(x.hi)
    lo, hi = max(-1.0, _down(min(a, b), 2)), min(1.0, _up(max(a, b), 2))
    for k in range(math.floor(x.lo / _HALF_PI) - 1, math.ceil(x.hi / _HALF_PI) + 2):
        critical = k * _HALF_PI
        slack = 1e-12 * max(1.0, abs(critical))   # float k pi/2 is within a few ulps of the true one
        if x.lo - slack <= critical <= x.hi + slack:
            hi = 1.0 if k % 4 == top else hi
            lo = -1.0 if k % 4 == bottom else lo
    return Interval(lo, hi)


def sin(x: Interval) -> Interval:
    """Enclosure of :math:`\\sin x`: maxima at :math:`\\pi/2 + 2k\\pi`, minima at :math:`-\\pi/2 + 2k\\pi`."""
    return _trig(x, math.sin, top=1, bottom=3)


def cos(x: Interval) -> Interval:
    """Enclosure of :math:`\\cos x`: maxima at :math:`2k\\pi`, minima at :math:`\\pi + 2k\\pi`."""
    return _trig(x, math.cos, top=0, bottom=2)


def _magnitude_power(m: float, k: int, upward: bool) -> float:
    """A bound of ``m**k`` for ``m >= 0`` by ``k - 1`` multiplications rounded one ulp in one direction."""
    step = _up if upward else _down
    r = m
    for _ in range(k - 1):
        r = step(r * m)
        if not math.isfinite(r):
            raise ExpressionError(f"power overflows ({m:.17g}**{k})")
    return r


def _integer_power(x: Interval, k: int) -> Interval:
    """Enclosure of ``x**k`` for an integer ``k >= 1``, with the even/odd case analysis."""
    if k == 1:
        return x
    if k % 2 == 1:                  # odd: monotone increasing, sign preserved
        lo = (-_magnitude_power(-x.lo, k, True) if x.lo < 0 else _magnitude_power(x.lo, k, False))
        hi = (-_magnitude_power(-x.hi, k, False) if x.hi < 0 else _magnitude_power(x.hi, k, True))
        return Interval(lo, hi)
    if x.lo <= 0.0 <= x.hi:         # even, 0 inside: the minimum is 0 itself
        return Interval(0.0, _magnitude_power(max(-x.lo, x.hi), k, True))
    small, large = sorted((abs(x.lo), abs(x.hi)))
    return Interval(_magnitude_power(small, k, False), _magnitude_power(large, k, True))


def _check_exponent(k: float) -> None:
    if abs(k) > MAX_EXPONENT:
        raise ExpressionError(f"exponent {k:g} is too large (|exponent| <= {MAX_EXPONENT:g})")


def power(x: Interval, k: float) -> Interval:
    """Enclosure of ``x**k`` for a constant exponent ``k``.

    Integer ``k``: exact case analysis (negative ``k`` divides 1 by ``x**|k|``). Non-integer ``k``: needs
    ``x >= 0`` (``x > 0`` when ``k < 0``); ``x**k`` is monotone there, so the endpoints bound it.
    """
    _check_exponent(k)
    if float(k).is_integer():
        if k == 0:
            return Interval.point(1.0)
        positive = _integer_power(x, int(abs(k)))
        return positive if k > 0 else Interval.point(1.0) / positive
    if x.lo < 0.0 or (k < 0 and x.lo == 0.0):
        raise ExpressionError(f"non-integer power {k:g} of an interval reaching {'below ' if x.lo < 0 else ''}0 ({x})")
    return _monotone_power_corners([x.lo, x.hi], [k])


def power_interval(x: Interval, y: Interval) -> Interval:
    """Enclosure of ``x**y`` for an interval exponent; needs ``x > 0``, where ``x**y`` is monotone in each
    argument, so the four corners bound it."""
    _check_exponent(max(abs(y.lo), abs(y.hi)))
    if x.lo <= 0.0:
        raise ExpressionError(f"a power with a parameter-dependent exponent needs a base > 0, got {x}")
    return _monotone_power_corners([x.lo, x.hi], [y.lo, y.hi])


def _monotone_power_corners(bases: list[float], exponents: list[float]) -> Interval:
    try:
        values = [math.pow(a, b) for a in bases for b in exponents]
    except (OverflowError, ValueError, ZeroDivisionError):
        raise ExpressionError(f"power overflows over {bases} ** {exponents}") from None
    return Interval(max(0.0, _down(min(values), 2)), _up(max(values), 2))


FUNCTIONS: dict[str, Callable[[Interval], Interval]] = {"sqrt": sqrt, "exp": exp, "sin": sin, "cos": cos}
