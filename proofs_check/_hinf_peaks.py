"""Part of :mod:`proofs_check.hinf`: local maxima of :math:`\\bar\\sigma` and certified lower bounds.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
"""

from __future__ import annotations

import math

import numpy as np

from ._hinf_evaluator import _Evaluator
from ._hinf_modal import EPS

_NEWTON_STEPS = 24
_NEWTON_STARTS = 4       # first level: Newton from the 4 best of 0 and the modal frequencies


def _newton_step(f, f1, f2, scale):
    """Newton step on f (a gradient step of length ``scale`` where f is not concave); 0 where the
    predicted gain f1^2 / (2 |f2|) is below 1e-13 f (the value is then settled; the location is
    refined by the direct evaluation of :func:`_polished_bound`)."""
    concave = f2 < 0
    step = np.where(concave, -f1 / f2, np.sign(f1) * scale)
    step[(concave & (f1 * f1 <= -2e-13 * f * f2)) | ~np.isfinite(step)] = 0.0
    return np.minimum(np.maximum(step, -scale), scale)


def _newton_peaks(ev: _Evaluator, w0: np.ndarray, scale: np.ndarray):
    r"""Local maxima of :math:`\bar\sigma^2` from the starts ``w0``: Newton steps (gradient steps of
    length ``scale`` where the function is not concave), a step that does not increase the value is
    cut by 4 and retried; returns the best frequency seen from each start and its (search) value.

    Every start is evaluated at every iteration while any is still moving (a handful of starts: one
    batched evaluation costs about as much as a smaller one); the settled ones keep their point."""
    f, f1, f2 = ev.f_derivatives(w0)
    w, best_f = w0.copy(), np.where(np.isfinite(f), f, -np.inf)
    step = _newton_step(f, f1, f2, scale)
    tiny = 1e-10 * scale
    live = np.abs(step) > tiny
    cuts = np.zeros(w0.size, int)
    for _ in range(_NEWTON_STEPS):
        if not live.any():
            break
        wn = np.where(live, np.maximum(w + step, 0.0), w)
        fn, f1n, f2n = ev.f_derivatives(wn)
        up = live & np.isfinite(fn) & (fn > best_f)
        rejected = live & ~up
        w = np.where(up, wn, w)
        best_f = np.where(up, fn, best_f)
        step = np.where(up, _newton_step(fn, f1n, f2n, scale), np.where(rejected, 0.25 * step, step))
        cuts = np.where(up, 0, cuts + rejected)
        live &= (np.abs(step) > tiny) & (cuts < 4)
    return w, best_f


def _search_scale(ev: _Evaluator, w: np.ndarray) -> np.ndarray:
    """Newton step cap at ``w``: the distance to the nearest pole (the width of a resonance there)."""
    d = np.abs(1j * w[:, None] - ev.lam[None, :]).min(axis=1)
    return np.maximum(d, 1e-12 * np.maximum(w, 1.0))


def _best_local_maximum(ev: _Evaluator, starts: np.ndarray):
    """Newton from ``starts``; returns the frequency of the best local maximum and its search value."""
    starts = np.unique(starts)
    w, f = _newton_peaks(ev, starts, _search_scale(ev, starts))
    j = int(np.argmax(np.where(np.isfinite(f), f, -np.inf)))
    return float(w[j]), float(f[j])


def _polished_bound(ev: _Evaluator, w: float, want: float):
    """:func:`_lower_bound` after up to two Newton steps on sigma_max^2 with derivatives from the
    direct LU of each evaluation (:meth:`_Evaluator.direct`), so that the frequency is the local
    maximum to the resolution of the direct evaluation (the modal form that located it may be some
    ulps off on a sharp peak); the bound is computed once, at the best point (any frequency gives a
    lower bound). Returns (lower bound, sigma_max, relative error bound, frequency)."""
    if not math.isfinite(w) or ev.n == 0 or ev.modal_error <= 0.05 * want:
        # (the modal form is then good to 0.05 want near the peak: polishing could not gain more)
        return (*_lower_bound(ev, w, want), w)
    scale = float(_search_scale(ev, np.array([w]))[0])
    best_w, best_f = w, -math.inf
    for _ in range(3):
        f, step, gain = ev.direct(w)
        if not f > best_f:
            break
        best_w, best_f = w, f
        # settled: the step would gain less than 1e-14 f (far below the 0.5 rtol the level clears)
        if not math.isfinite(step) or abs(step) < 0.5 * np.spacing(w) or gain <= 1e-14 * f:
            break
        w = max(w + max(-scale, min(scale, step)), 0.0)
    return (*_lower_bound(ev, best_w, want), best_w)


def _lower_bound(ev: _Evaluator, w: float, want: float = 0.0):
    """(guaranteed lower bound, computed sigma_max, relative error bound) at ``w``; the exact
    residuals are used when the ``longdouble`` bound exceeds ``want``."""
    s, rel = ev._accurate_one(w, want) if math.isfinite(w) else (ev.sigma_d, 10 * EPS)
    low = s * (1.0 - rel) if math.isfinite(s) and rel < 1.0 else 0.0
    return low, s, rel


def _first_level(ev: _Evaluator, want: float = 0.0, hint: float = math.nan):
    r"""Best of :math:`\bar\sigma(D)` (infinity) and the peak found by Newton from 0 and every
    modal frequency :math:`\mathrm{Im}\,\lambda_i \ge 0`, :math:`|\lambda_i|` (real poles)."""
    lam = ev.lam
    starts = np.concatenate([[0.0], lam.imag[lam.imag > 0], np.abs(lam.real[lam.imag == 0])])
    if starts.size > _NEWTON_STARTS:    # Newton from the most promising only (the level test checks)
        f = ev.f_values(starts)
        starts = starts[np.argsort(np.where(np.isfinite(f), f, -np.inf))[::-1][:_NEWTON_STARTS]]
    if math.isfinite(hint):
        starts = np.append(starts, abs(hint))   # a Newton start only: any hint is safe
    low, s, rel, w = _polished_bound(ev, _best_local_maximum(ev, starts)[0], want)
    d_low = ev.sigma_d * (1.0 - 10 * EPS)
    if d_low >= low:
        return d_low, ev.sigma_d, math.inf, 10 * EPS
    return low, s, w, rel
