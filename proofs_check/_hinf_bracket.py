"""Part of :mod:`proofs_check.hinf`: the certified bracket of the norm (the level-set iteration).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ._hinf_evaluator import _Evaluator
from ._hinf_hamiltonian import _level_crossings
from ._hinf_modal import _as_system, _balance, _Modal, _stability_of
from ._hinf_peaks import _best_local_maximum, _first_level, _polished_bound, _search_scale

_MAX_ITERATIONS = 30


@dataclass(frozen=True)
class HinfNorm:
    """H-infinity norm of an LTI system.

    ``value`` is a guaranteed LOWER bound of the true norm: :math:`\\bar\\sigma(G(j\\omega))` at the
    frequency ``frequency``, less its floating-point evaluation error bound. For :func:`hinf_norm`
    with ``stability == "stable"`` the true norm lies in ``[value, (1 + rtol) value]``, where ``rtol``
    is the requested tolerance unless floating point cannot resolve it (then the larger, achieved
    one). ``stability`` is ``"stable"``, ``"unstable"`` (proved; ``value = inf``) or ``"undecided"``
    (``value`` is still a lower bound of the norm, ``rtol = inf``); ``stable`` is ``stability ==
    "stable"``.
    """

    value: float
    frequency: float
    stable: bool
    rtol: float
    iterations: int
    method: str
    stability: str = "stable"


def _between_doubles(ev: _Evaluator, w: float) -> float:
    """Relative rise of a resonance peak of half-width ``d`` (the distance to the nearest pole)
    within four floating-point spacings of ``w``: at most :math:`(4\\,\\mathrm{ulp}(w) / d)^2`."""
    if not math.isfinite(w) or ev.n == 0:
        return 0.0
    d = float(np.abs(1j * w - ev.lam).min())
    return float((4.0 * np.spacing(w) / d) ** 2) if d > 0 else math.inf


def _achieved(gamma: float, low: float, rtol: float) -> float:
    return rtol if gamma <= (1.0 + rtol) * low else gamma / low - 1.0


def _hinf_stable(ev: _Evaluator, rtol: float, hint: float = math.nan, first_level=_first_level):
    """The certified iteration; returns (value, frequency, achieved rtol, iterations, method)."""
    low, s, w, rel = first_level(ev, 0.2 * rtol, hint)
    if low <= 0.0:
        # G = 0 only when B, C and D are zero; a first level of 0 otherwise means it underflowed
        if not (np.any(ev.B) and np.any(ev.C)) and not np.any(ev.D):
            return 0.0, w, rtol, 0, "trivial"
        return 0.0, w, math.inf, 0, "underflow"
    for it in range(1, _MAX_ITERATIONS + 1):
        # The level must clear the computed peak by its own error bound, else the peak itself crosses.
        # Between two doubles near w the peak can rise by about (spacing / half-width)^2 above s.
        gamma = max((1.0 + rtol) * low, s * (1.0 + rel) * (1.0 + _between_doubles(ev, w))
                    * (1.0 + 0.5 * rtol))
        cand = _level_crossings(ev.A, ev.B, ev.C, ev.D, gamma)
        if cand.size == 0:
            return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        cand = np.concatenate([[0.0], np.sort(cand)])
        mids = 0.5 * (cand[:-1] + cand[1:])
        # The classical proof: sigma_max below the level at every midpoint. The modal form screens
        # them; the few it cannot place clearly below (the one between the peak's own pair) are
        # evaluated directly, with their error bound.
        tol_m = max(1e-6, 10.0 * ev.modal_error)
        flagged = np.flatnonzero(ev.f_values(mids) > gamma**2 * (1.0 - tol_m))
        if len(flagged) <= 3 and math.isfinite(w) and np.all(
                np.abs(cand[1:] - w) <= 0.5 * _search_scale(ev, np.array([w]))):
            # An interval whose middle half holds w needs no second point: sigma_max(w) is already
            # bounded below the level (any point strictly inside the interval serves the argument).
            near = [float(mids[i]) for i in flagged
                    if not abs(w - mids[i]) <= 0.25 * (cand[i + 1] - cand[i])]
            if not any(sm * (1.0 + rm) > gamma for sm, rm in
                       (ev._accurate_one(m, 0.2 * rtol) for m in near)):
                # ... and the only candidates are the pair that the peak at w (a local maximum of
                # the direct evaluation) puts next to the axis: no interval exceeds the level.
                return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        w2, _ = _best_local_maximum(ev, np.concatenate([cand, mids]))
        if math.isfinite(w) and abs(w2 - w) <= 1e-9 * max(w, 1e-300):
            # Newton from every candidate and midpoint climbed back to the peak already evaluated,
            # which is below the level: no interval where sigma_max > gamma (Notes of hinf_norm).
            return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
        low2, s2, rel2, w2 = _polished_bound(ev, w2, 0.2 * rtol)
        if s2 > gamma:                       # sigma_max above the level: raise it and repeat
            low, s, w, rel = low2, s2, w2, rel2
            continue
        if low2 > low:                       # a better value below the proved level
            low, w = low2, w2
        return low, w, _achieved(gamma, low, rtol), it, "hamiltonian"
    return low, w, math.inf, _MAX_ITERATIONS, "hamiltonian-capped"


def _prepare(A, B, C, D):
    A, B, C, D = _as_system(A, B, C, D)
    As, Bs, Cs = _balance(A, B, C)
    modal = _Modal(As) if As.shape[0] else None
    return As, Bs, Cs, D, modal


def _hinf_norm(A, B, C, D, rtol: float, hint: float = math.nan, first_level=_first_level
               ) -> HinfNorm:
    """:func:`proofs_check.hinf.hinf_norm` (its Notes say what is guaranteed); ``hint`` is one more
    Newton start for the first level, ``first_level`` the function that computes it.

    Floating-point exceptions are silenced once here (a frequency on a pole gives ``inf``, a flat
    peak a zero curvature): every value that matters is tested for finiteness where it is used."""
    with np.errstate(all="ignore"):
        A, B, C, D = _as_system(A, B, C, D)
        f, k, (A, B, C, D) = _normalized(A, B, C, D)
        try:
            h = _hinf_norm_of(A, B, C, D, rtol, math.ldexp(hint, -f) if math.isfinite(hint) else hint,
                              first_level)
        except (OverflowError, ValueError, ZeroDivisionError):
            # a float-range failure inside the method: nothing certified (0 is a lower bound)
            return HinfNorm(0.0, math.nan, False, math.inf, 0, "failed", "undecided")
        return _rescaled(h, f, k)


def _exponent(X: np.ndarray) -> int:
    """e with max|X| in [2^(e-1), 2^e), 0 for a zero or non-finite X."""
    top = float(np.max(np.abs(X), initial=0.0))
    return math.frexp(top)[1] if top > 0.0 and math.isfinite(top) else 0


def _exactly(X: np.ndarray, e: int) -> np.ndarray | None:
    """``X 2^-e`` when that is exact (no entry leaves the normal range), else None."""
    Y = np.ldexp(X, -e)
    return Y if np.array_equal(np.ldexp(Y, e), X) else None


def _normalized(A, B, C, D):
    """Exact power-of-two scalings that leave the norm's computation in the middle of the float range:
    frequency ``s = 2^f s'`` (``A, B -> A 2^-f, B 2^-f``; the norm is the same) and magnitude
    (``B -> B 2^-b``, ``C -> C 2^-c``, ``D -> D 2^-(b+c)``; the norm scales by ``2^-(b+c)``). An oscillator
    at 1e140 rad/s squared its entries out of range, and a gain of 1e160 overflowed its first level
    (fifth red team). A scaling that would not be exact is not made. Returns ``(f, b + c, system)``."""
    f = _exponent(A)
    A1, B1 = _exactly(A, f), _exactly(B, f)
    if A1 is None or B1 is None:
        f, A1, B1 = 0, A, B
    b, c = _exponent(B1), _exponent(C)
    B2, C2, D2 = _exactly(B1, b), _exactly(C, c), _exactly(D, b + c)
    if B2 is None or C2 is None or D2 is None:
        return f, 0, (A1, B1, C, D)
    return f, b + c, (A1, B2, C2, D2)


def _rescaled(h: HinfNorm, f: int, k: int) -> HinfNorm:
    """The result of the normalized system for the given one: the value times ``2^k`` (exact in the
    normal range; out of it the value is rounded down and nothing more is certified), the frequency
    times ``2^f``."""
    value, rtol = h.value, h.rtol
    if math.isfinite(value) and value > 0.0 and k:
        scaled = math.ldexp(value, k) if k < 2100 else math.inf
        if not math.isfinite(scaled):
            value, rtol = float(np.finfo(float).max), math.inf
        elif scaled < np.finfo(float).tiny:
            value, rtol = math.nextafter(scaled, 0.0), math.inf
        else:
            value = scaled
    frequency = math.ldexp(h.frequency, f) if math.isfinite(h.frequency) and f else h.frequency
    return dataclasses.replace(h, value=value, rtol=rtol, frequency=frequency)


def _hinf_norm_of(A, B, C, D, rtol: float, hint: float, first_level) -> HinfNorm:
    As, Bs, Cs, D, modal = _prepare(A, B, C, D)
    if As.shape[0] == 0 or Bs.shape[1] == 0 or Cs.shape[0] == 0:
        value = float(np.linalg.norm(D, 2)) if D.size else 0.0
        return HinfNorm(value, math.inf if value else 0.0, True, rtol, 0,
                        "trivial" if As.shape[0] == 0 else "empty", "stable")
    verdict = _stability_of(As, modal)
    if verdict == "unstable":
        return HinfNorm(math.inf, math.nan, False, rtol, 0, "unstable", verdict)
    ev = _Evaluator(As, Bs, Cs, D, modal)
    if verdict == "undecided":
        low, _, w, _ = first_level(ev)
        return HinfNorm(low, w, False, math.inf, 0, "undecided-stability", verdict)
    value, w, achieved, it, method = _hinf_stable(ev, rtol, hint, first_level)
    return HinfNorm(value, w, True, achieved, it, method, verdict)
