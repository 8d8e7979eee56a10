"""The checker's own H-infinity norm of the design closed loops (Theorem 1, LMI (12)).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").
Theorem 1 claims that the closed loop of Eq. (6) satisfies :math:`\\|T_{wz}\\|_\\infty < \\gamma =
\\sqrt{\\mu}` at every vertex.  This module computes that norm independently of the LMI:

* :func:`stability` -- ``stable`` / ``unstable`` / ``undecided`` from an a-posteriori enclosure of the
  spectrum (Bauer--Fike in Gershgorin form on the computed eigenvectors), with a Lyapunov certificate
  as the second opinion.
* :func:`hinf_norm` -- a lower bound from the peaks of :math:`\\bar\\sigma(G(j\\omega))` (Newton from
  every modal frequency), certified by the Hamiltonian level-set test (Boyd--Balakrishnan 1990,
  Bruinsma--Steinbuch 1990): :math:`\\gamma` is a singular value of :math:`G(j\\omega)` iff
  :math:`j\\omega` is an eigenvalue of :math:`\\mathcal{H}(\\gamma)`.
* :func:`hinf_norm_grid` -- frequency grid plus golden-section refinement; a guaranteed lower bound.
* :func:`check_hinf` -- one :class:`~proofs_check._check.Check` per vertex.

Every matrix is first balanced by an exact power-of-two diagonal similarity (``A -> T^{-1} A T``,
``B -> T^{-1} B``, ``C -> C T``), which leaves :math:`G` unchanged bit for bit and keeps lightly damped,
stiff loops (entries :math:`\\omega^2` next to 1) from losing digits.

The eigenvalues of :math:`\\mathcal{H}(\\gamma)` come from SLICOT's structure-preserving ``MB03XD``
(backward stable like the dense QR algorithm, about a third of its work; :mod:`._hinf_symplectic`) from
order 16 on when slycot is installed, else from numpy's dense ``eigvals``; the same band decides the
candidate crossings on both paths. The implementation is split by idea: :mod:`._hinf_modal` (balancing,
stability), :mod:`._hinf_evaluator` and :mod:`._hinf_exact_sum` (:math:`\\bar\\sigma` and its bound),
:mod:`._hinf_peaks` (Newton, lower bounds), :mod:`._hinf_hamiltonian` (the level test),
:mod:`._hinf_bracket` (the iteration), :mod:`._hinf_response` (frequency response, grid).
"""

from __future__ import annotations

import math

import numpy as np

from ._check import Check
from ._hinf_bracket import HinfNorm, _normalized, _prepare
from ._hinf_bracket import _hinf_norm as _certified_norm
from ._hinf_evaluator import _Evaluator
from ._hinf_hamiltonian import _level_crossings
from ._hinf_modal import EPS, _as_system, is_hurwitz, stability
from ._hinf_peaks import _best_local_maximum, _first_level, _lower_bound
from ._hinf_response import evaluation_tolerance, frequency_response, hinf_norm_grid, sigma_max

__all__ = ["HinfNorm", "check_hinf", "evaluation_tolerance", "frequency_response", "hinf_norm",
           "hinf_norm_grid", "hinf_norm_many", "is_hurwitz", "level_test", "sigma_max", "stability"]

_GRID_SLACK = 100.0      # hinf-grid compares against the level (1 + 100 rtol) * value


def hinf_norm(A, B, C, D, rtol: float = 1e-9) -> HinfNorm:
    """H-infinity norm with a certified bracket.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices of :math:`G(s) = D + C (sI - A)^{-1} B`.
    rtol : float
        Requested relative accuracy: the true norm lies in ``[value, (1 + rtol) value]``.

    Returns
    -------
    HinfNorm
        ``value`` is a lower bound (an attained :math:`\\bar\\sigma`, less its evaluation error
        bound); ``rtol`` is the achieved bracket (the requested one unless floating point cannot
        resolve it, ``inf`` if the iteration did not close). ``stability`` is from
        :func:`stability`; an unstable system has ``value = inf``, an undecided one keeps a finite
        lower bound with ``rtol = inf``.

    Notes
    -----
    What is guaranteed, and how (``value = v``, ``rtol = r``):

    1. *Lower bound* :math:`v \\le \\|G\\|_\\infty`. Newton on :math:`\\bar\\sigma^2(\\omega)` (exact
       derivatives of the modal form) from 0 and the best modal frequencies, polished by Newton steps
       from a direct LU of :math:`j\\omega I - A`. At the final frequency :math:`\\bar\\sigma` is
       computed with one correction from an extended-precision residual (``longdouble``, or an
       error-free TwoProduct/TwoSum residual when that is not enough), and :math:`v` is that value
       less an a-posteriori bound of its error (:meth:`_Evaluator.accurate`; rigorous up to a
       second-order term that is itself bounded with a factor 2). So :math:`v` is at most
       :math:`\\bar\\sigma` at an actual frequency: a lower bound.
    2. *Upper bound* :math:`\\|G\\|_\\infty \\le (1 + r)\\,v`. The level
       :math:`\\gamma = (1 + r_0) v` is raised, if needed, above the computed peak plus its error
       bound and above the rise of the peak between adjacent doubles (a resonance a few thousand
       ulps wide cannot be sampled closer); :math:`r = \\gamma / v - 1`. The eigenvalues of
       :math:`\\mathcal{H}(\\gamma)` within ``1e-6 ||H||`` of the axis are the candidate crossings
       (with 0). Every interval where :math:`\\bar\\sigma > \\gamma` has both ends among the true
       crossings, so it contains a midpoint of consecutive candidates (the classical argument;
       any point strictly inside serves as well, so an interval whose middle half holds the peak
       frequency already bounded below the level needs no second evaluation);
       the midpoints are evaluated, and Newton runs from every candidate and midpoint, so that a
       crossing whose computed frequency is off (stiff or lightly damped loops, where the
       eigenvalues of :math:`\\mathcal{H}` lose digits) still leads to the peak. If nothing reaches
       :math:`\\gamma` the bracket is proved; otherwise the level is raised and the test repeated.
       The residual assumption is the band: a true crossing is computed within ``1e-6 ||H||`` of
       the axis (its eigenvalue condition number is below about :math:`10^{-6} / (n\\epsilon)`).
    3. *When it cannot*: ``rtol`` comes back larger than requested (the evaluation error or the
       double spacing dominates, e.g. :math:`\\zeta = 10^{-13}` at :math:`\\omega = 10^5`), ``inf``
       with method ``hamiltonian-capped`` if the iteration did not close, and stability
       ``undecided`` gives ``rtol = inf``. A requested 1e-9 is never reported unless it is proved.
    """
    return _hinf_norm(A, B, C, D, rtol)


def _hinf_norm(A, B, C, D, rtol: float, hint: float = math.nan) -> HinfNorm:
    # ``_first_level`` is looked up here at each call, so that a test can replace it on this module.
    return _certified_norm(A, B, C, D, rtol, hint, first_level=_first_level)


def hinf_norm_many(systems, rtol: float = 1e-9) -> list[HinfNorm]:
    """:func:`hinf_norm` of many systems, e.g. the closed loops on a grid of the polytope.

    Each system is certified on its own (same bracket as :func:`hinf_norm`); the previous system's
    peak frequency is added to the Newton starts, which on neighbouring grid points usually makes
    the first value the norm, so one Hamiltonian eigenvalue computation per system suffices.
    """
    out: list[HinfNorm] = []
    hint = math.nan
    for system in systems:
        A, B, C, D = system
        h = _hinf_norm(A, B, C, D, rtol=rtol, hint=hint)
        out.append(h)
        if h.stable and math.isfinite(h.frequency):
            hint = h.frequency
    return out


def level_test(A, B, C, D, gamma: float) -> tuple[float, float]:
    r"""One level-set step: the largest :math:`\sigma_{\max}` found by Newton from the candidate
    crossings of level ``gamma`` and the midpoints between consecutive ones, and its frequency.

    For a stable system with :math:`\gamma > \sigma_{\max}(D)`: if the returned value is
    ``<= gamma`` then :math:`\|G\|_\infty \le \gamma` (see :func:`hinf_norm`).
    """
    As, Bs, Cs, D, modal = _prepare(A, B, C, D)
    if As.shape[0] == 0 or Bs.shape[1] == 0 or Cs.shape[0] == 0:
        return (float(np.linalg.norm(D, 2)) if D.size else 0.0), math.inf
    with np.errstate(all="ignore"):
        ev = _Evaluator(As, Bs, Cs, D, modal)
        cand = np.unique(np.concatenate([[0.0], _level_crossings(As, Bs, Cs, D, gamma)]))
        w, _ = _best_local_maximum(ev, np.concatenate([cand, 0.5 * (cand[:-1] + cand[1:])]))
        return _lower_bound(ev, w)[1], w


def _undecided_checks(i, exact, gamma, prefix, subject=""):
    ev = {"norm_lower": exact.value, "gamma": gamma, "method": exact.method,
          "stability": exact.stability, "note": "closed-loop stability cannot be decided in floating "
          "point (an eigenvalue within its error bound of the imaginary axis)"}
    return (Check.from_margin(f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}{subject}: closed-loop stability "
                              "undecided, H-infinity norm not certified (Theorem 1)", math.nan,
                              math.inf, ev),
            Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}{subject}: stability "
                              "undecided, no self-consistency check", math.nan, math.inf, ev))


def _vertex_checks(i, system, gamma, rtol, prefix, subject=""):
    exact = hinf_norm(*system, rtol=rtol)
    if exact.stability == "undecided":
        return _undecided_checks(i, exact, gamma, prefix, subject)
    if exact.stability == "unstable":
        ev = {"norm": "inf", "gamma": gamma, "method": exact.method, "stable": False,
              "stability": "unstable"}
        return (Check.from_margin(f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}{subject}: closed loop proved "
                                  "unstable, H-infinity norm infinite (Theorem 1)", -math.inf,
                                  rtol, ev),
                Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}{subject}: both "
                                  "methods report an unstable closed loop", math.inf, 1e-9, ev))
    # value <= ||T|| <= (1 + rtol) value, evaluation error included: the margin's own rounding is all
    # that is left for the tolerance.
    tol = exact.rtol * exact.value / gamma + 4 * EPS
    ev = {"norm": exact.value, "norm_upper": exact.value * (1 + exact.rtol),
          "frequency": exact.frequency, "gamma": gamma, "method": exact.method,
          "iterations": exact.iterations, "rtol": exact.rtol, "stability": exact.stability}
    hinf = Check.from_margin(
        f"{prefix}.v{i + 1}", "hinf", f"vertex {i + 1}{subject}: ||T_wz||_inf < gamma "
        + ("(Theorem 1, LMI (12))" if not subject else "(the claim of Theorem 1)"),
        (gamma - exact.value) / gamma, tol, ev)
    return hinf, _grid_check(i, system, exact, prefix, subject)


def _grid_check(i, system, exact, prefix, subject=""):
    """``hinf-grid``: the grid's best point and one more level test at ``(1 + 100 rtol) value``, both
    as certified lower bounds (:func:`_lower_bound`), must not exceed that certified upper bound."""
    with np.errstate(all="ignore"):
        # the same exact power-of-two normalization as the bracket (frequency 2^f, magnitude 2^k)
        f, k, normal = _normalized(*_as_system(*system))
        try:
            return _grid_check_of(i, normal, exact, prefix, f, k, subject)
        except (OverflowError, ValueError, ZeroDivisionError) as exc:
            return Check.from_margin(f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}{subject}: grid "
                                     "lower bound <= Hamiltonian upper bound (self-consistency)",
                                     math.nan, 4 * EPS, {"reason": f"{type(exc).__name__}: {exc}"})


def _grid_check_of(i, system, exact, prefix, f: int = 0, k: int = 0, subject: str = ""):
    """On the normalized ``system`` (``exact`` is of the given one: its value is scaled by 2^-k)."""
    grid = hinf_norm_grid(*system)
    As, Bs, Cs, D, modal = _prepare(*system)
    evaluator = _Evaluator(As, Bs, Cs, D, modal)
    grid_low = _lower_bound(evaluator, grid.frequency)[0]
    upper = math.ldexp(exact.value, -k) * (1 + _GRID_SLACK * max(exact.rtol, EPS))
    found, found_w = 0.0, math.nan
    if upper > 0 and As.shape[0] and Bs.shape[1] and Cs.shape[0]:
        cand = np.unique(np.concatenate([[0.0], _level_crossings(As, Bs, Cs, D, upper)]))
        found_w, _ = _best_local_maximum(evaluator, np.concatenate([cand, 0.5 * (cand[:-1] +
                                                                                  cand[1:])]))
        found = _lower_bound(evaluator, found_w)[0]
    if upper > 0:
        margin = (upper - max(grid_low, found)) / upper
    else:
        margin = math.inf if grid.value == 0 else -math.inf
    def up(x: float, e: int) -> float:       # back to the given system's units, for the evidence
        return math.ldexp(x, e) if math.isfinite(x) and e else x
    gev = {"grid": up(grid.value, k), "grid_lower_bound": up(grid_low, k),
           "grid_frequency": up(grid.frequency, f), "exact": exact.value,
           "certified_upper": up(upper, k), "level_test_max": up(found, k),
           "level_test_frequency": up(found_w, f), "points": grid.iterations}
    return Check.from_margin(
        f"{prefix}-grid.v{i + 1}", "hinf-grid", f"vertex {i + 1}{subject}: grid lower bound <= Hamiltonian "
        "upper bound (self-consistency)", margin, 4 * EPS, gev)


def check_hinf(closed_loops, gamma: float | None, label_prefix: str = "hinf",
               rtol: float = 1e-9, subject: str = "") -> list[Check]:
    """H-infinity checks of the design closed loops, one pair per vertex.

    Parameters
    ----------
    closed_loops : list of tuple
        ``(A_cl, H_cl, C_cl, G_cl)`` per plant vertex (Eq. (6)).
    gamma : float or None
        Claimed bound :math:`\\gamma = \\sqrt{\\mu}` (Theorem 1); ``None`` returns ``[]``.
    label_prefix : str
        Ids are ``{label_prefix}.v{i}`` and ``{label_prefix}-grid.v{i}`` (1-based ``i``).
    rtol : float
        Requested accuracy of :func:`hinf_norm`.
    subject : str
        Words after "vertex i" in the titles naming which loop it is (empty: the design loop).

    Returns
    -------
    list of Check
        Family ``hinf``: margin :math:`(\\gamma - \\|T\\|_\\infty)/\\gamma`, tolerance
        ``rtol * norm / gamma`` with the achieved ``rtol`` of :func:`hinf_norm` (whose bracket
        already contains the evaluation error); a loop proved unstable fails, a loop whose
        stability is undecided gives an inconclusive pair (margin NaN).
        Family ``hinf-grid``: margin ``(upper - grid) / upper`` with
        ``upper = (1 + 100 rtol) value`` certified by one more level test; the grid's best point and
        the level test's are certified lower bounds, so it fails only if one of them provably
        exceeds what the Hamiltonian method certified.
    """
    if gamma is None:
        return []
    checks: list[Check] = []
    for i, system in enumerate(closed_loops):
        checks.extend(_vertex_checks(i, tuple(np.asarray(X, float) for X in system), gamma, rtol,
                                     label_prefix, subject))
    return checks
