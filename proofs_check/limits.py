"""Input limits ``|u_i(t)| <= u_max_i``: proved by an invariant ellipsoid, or refuted by a simulation.

Equation numbers refer to the paper in ``../shared/paper/``; the argument is written out in
``docs/proofs.md``, section "Input limits". Family ``limits``:

* ``limits.u{i}.proof`` (synthesis mode, when ``design.limits`` states a set: ``initial_state`` =
  per-state bounds ``|x_j(0)| <= b_j`` and/or ``disturbance_energy`` = ``W >= ||w||_2^2``). With the
  stored common Lyapunov matrix ``X`` of Theorems 1-2, ``V(x) = x^T X^-1 x`` on the augmented state of
  the design loop (Eq. (6)) obeys ``V' <= mu |w|^2 - |z|^2`` (LMI (12)) or ``V' < 0`` (LMIs (14), (16),
  or the (1,1) block of (12)), so ``V(x(t)) <= rho = rho_0 + mu W`` with ``rho_0 = max V`` over the
  initial set, and ``|u_i(t)| <= sqrt(rho F_i X F_i^T)`` where ``u = F x`` (``F = [0 I]`` for position
  feedback, where ``u`` is a state of the augmented system; ``F = -K`` for velocity and state feedback).
  ``V`` is convex, so ``rho_0`` is attained at a corner of the box: ``c^T X^-1 c <= rho_0`` is the Schur
  complement ``[[rho_0, c^T], [c, X]] >= 0`` at every corner ``c``. It is evaluated in exact integer
  arithmetic on the stored (dyadic) numbers: with a floating-point solve ``y ~ X^-1 c`` and the exact
  residual ``r = c - X y``, ``c^T X^-1 c = y^T X y + 2 y^T r + r^T X^-1 r`` and
  ``0 <= r^T X^-1 r <= |r|^2 / lambda_lo`` (``lambda_lo`` a rigorous lower bound of ``lambda_min``,
  Weyl plus the eigensolver bound, after an exact power-of-two Jacobi scaling). Beyond
  :data:`MAX_CORNER_STATES` nonzero bounds the corners are replaced by the rigorous bound
  ``V(c) <= (sum_j b_j |X^-1/2 T0 e_j|)^2 <= (sum_j b_j |D T0 e_j|)^2 / lambda_lo``. The final
  comparison ``rho F_i X F_i^T < u_max_i^2`` is exact (rational).
* ``limits.u{i}.simulations``: the peak of the *commanded* (unsaturated) input of every stored
  simulation run must not exceed ``u_max_i``. Sampled evidence: a run above the limit refutes the
  limit (fail); runs within it prove nothing.

When ``u_max`` is given without a set, nothing about the limit is proved and no ``.proof`` check is
made; the simulation check's title says so ("NOT PROVED"), and so do the report and the CLI.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from typing import Any

import numpy as np

from ._check import Check, Status
from ._data import ResultData, ResultFormatError
from .exact import Dyadic, exact_X
from .lmi import hinf_level

FAMILY = "limits"
MAX_CORNER_STATES = 12           # 2^(12-1) = 2048 corners (V is even: c and -c give the same value)
EPS = float(np.finfo(float).eps)
SIM_DIGITS_TOLERANCE = 5e-10     # stored samples keep 10 significant digits (lmifb/simulation)


def parse_limits(data: ResultData) -> dict[str, Any] | None:
    """``design.limits`` as ``{"u_max": [m floats], "initial_state": [n] | None, "W": float | None}``."""
    raw = (data.raw.get("design") or {}).get("limits")
    if not raw or raw.get("u_max") is None:
        return None

    def floats(key: str, size: int) -> list[float] | None:
        value = raw.get(key)
        if value is None:
            return None
        try:
            out = [float(v) for v in value]
        except (TypeError, ValueError):
            raise ResultFormatError(f"$.design.limits.{key}: not a list of numbers") from None
        if len(out) != size or not all(math.isfinite(v) and v >= 0 for v in out):
            raise ResultFormatError(f"$.design.limits.{key}: expected {size} finite numbers >= 0")
        return out

    u_max = floats("u_max", data.m)
    box = floats("initial_state", data.n)
    energy = None if raw.get("disturbance_energy") is None else _energy(raw["disturbance_energy"])
    return {"u_max": u_max, "initial_state": box, "W": energy}


def _energy(value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ResultFormatError("$.design.limits.disturbance_energy: not a number") from None
    if not (math.isfinite(x) and x >= 0):
        raise ResultFormatError("$.design.limits.disturbance_energy: must be a finite number >= 0")
    return x


def set_words(limits: dict[str, Any], feedback: str) -> str:
    """The set of the claim in words (what the initial state and the disturbance may be)."""
    box, energy = limits["initial_state"], limits["W"]
    parts = []
    if box is None or not any(box):
        parts.append("x(0) = 0")
    else:
        parts.append("x(0) in the box |x_j(0)| <= b_j, b = [" + ", ".join(f"{b:g}" for b in box) + "]")
    parts.append(integrator_words(feedback))
    parts.append("w = 0" if not energy else f"every disturbance with ||w||_2^2 <= {energy:g}")
    return ", ".join(parts)


def integrator_words(feedback: str) -> str:
    return {"position": "input u(0) = 0, i.e. controller state z(0) = K2 S^-1 (d(0) - E omega(0)) (Eq. (33))",
            "velocity": "integrator z(0) = 0, i.e. controller state g(0) = -K1 d(0) (Fig. 5)",
            "state": "no controller state"}[feedback]


def check_limits(data: ResultData) -> list[Check]:
    """Family ``limits`` (see the module docstring)."""
    limits = parse_limits(data)
    if limits is None:
        return []
    stated = limits["initial_state"] is not None or limits["W"] is not None
    checks = proof_checks(data, limits) if stated else []
    return checks + simulation_checks(data, limits, stated)


# --- the proof -------------------------------------------------------------------------------------

def initial_map(data: ResultData) -> list[list[Fraction]]:
    """``T0`` (n_aug x n): the augmented state at t = 0 is ``T0 x(0) = [x(0); 0]`` (``x(0)`` for state
    feedback), i.e. the controller's extra state starts at 0 in the design coordinates
    (:func:`integrator_words`)."""
    n, extra = data.n, data.n_aug - data.n
    return [[Fraction(int(i == j)) for j in range(n)] for i in range(n + extra)]


def _up(x: Fraction) -> float:
    """Smallest float >= x (x >= 0)."""
    f = float(x)
    return math.nextafter(f, math.inf) if Fraction(f) < x else f


def _jacobi(X: np.ndarray) -> np.ndarray:
    diag = np.sqrt(np.abs(np.diag(X)))
    return np.exp2(np.round(-np.log2(np.where(diag > 0, diag, 1.0))))


def _lambda_lower(Xhat: Dyadic) -> float:
    """Rigorous lower bound of ``lambda_min`` of the exact ``Xhat`` (Weyl: rounding to floats plus the
    backward error of the symmetric eigensolver); <= 0 when nothing can be proved."""
    value = np.array([[float(Fraction(int(x), 1 << Xhat.shift)) for x in row] for row in Xhat.N])
    rounding = np.abs(value) * (EPS / 2)                      # float(exact) is within half an ulp
    lam = np.linalg.eigvalsh(0.5 * (value + value.T))
    k = value.shape[0]
    bound = (float(np.linalg.norm(rounding, "fro")) + 4.0 * k * EPS * float(np.max(np.abs(lam)))) * (1 + 1e-6)
    return float(lam[0]) - bound


def corner_values(Xhat: Dyadic, C: list[list[Fraction]], lam_lo: float) -> tuple[Fraction, Fraction]:
    """``(max_k nominal, max_k upper)`` of ``c_k^T Xhat^-1 c_k`` over the columns ``c_k`` of ``C``
    (exact rationals; nominal = ``y^T X y + 2 y^T r``, upper adds ``|r|^2 / lam_lo``)."""
    K = len(C[0])
    denom = math.lcm(*(x.denominator for row in C for x in row))
    NC = np.array([[int(x * denom) for x in row] for row in C], dtype=object)       # C = NC / denom
    Xf = np.array([[float(Fraction(int(x), 1 << Xhat.shift)) for x in row] for row in Xhat.N])
    Cf = np.array([[float(x) for x in row] for row in C])
    Y = np.linalg.solve(Xf, Cf)
    Y = Y + np.linalg.solve(Xf, Cf - Xf @ Y)                                          # one refinement
    Yd = Dyadic.from_float(Y)
    sx, sy = Xhat.shift, Yd.shift
    XY = np.dot(Xhat.N, Yd.N)                                                         # / 2^(sx+sy)
    NR = NC * (1 << (sx + sy)) - XY * denom                                           # / (denom 2^(sx+sy))
    dR = denom << (sx + sy)
    lam = Fraction(lam_lo)
    best_nominal = best_upper = Fraction(0)
    for k in range(K):
        y, xy, r = Yd.N[:, k], XY[:, k], NR[:, k]
        yXy = Fraction(int(np.dot(y, xy)), 1 << (2 * sy + sx))
        yr = Fraction(int(np.dot(y, r)), dR << sy)
        nominal = yXy + 2 * yr
        upper = nominal + Fraction(int(np.dot(r, r)), dR * dR) / lam
        best_nominal, best_upper = max(best_nominal, nominal), max(best_upper, upper)
    return best_nominal, best_upper


def initial_level(data: ResultData, box: list[float] | None, D: np.ndarray, Xhat: Dyadic,
                  lam_lo: float) -> tuple[Fraction, Fraction, dict[str, Any]]:
    """``rho_0`` (nominal, rigorous upper) of ``V`` over the initial box, in the scaled coordinates
    ``c_hat = D c`` (``V(c) = c_hat^T Xhat^-1 c_hat`` with ``Xhat = D X D``)."""
    if box is None or not any(box):
        return Fraction(0), Fraction(0), {"method": "x(0) = 0", "corners": 0}
    T0 = initial_map(data)
    Dq = [Fraction(float(d)) for d in D]
    active = [j for j, b in enumerate(box) if b > 0]
    cols = [[Dq[i] * T0[i][j] * Fraction(box[j]) for i in range(len(T0))] for j in active]   # D T0 b_j e_j
    if len(active) <= MAX_CORNER_STATES:
        signs = [(1,) + s for s in itertools.product((1, -1), repeat=len(active) - 1)]
        C = [[sum((s[t] * cols[t][i] for t in range(len(active))), Fraction(0)) for s in signs]
             for i in range(len(T0))]
        nominal, upper = corner_values(Xhat, C, lam_lo)
        return nominal, upper, {"method": "maximum of V over the corners of the box (V is convex)",
                                "corners": len(signs)}
    norms = [math.sqrt(_up(sum((x * x for x in col), Fraction(0)))) * (1 + 2 * EPS) for col in cols]
    total = Fraction(sum(norms)) * Fraction(1 + 4 * len(norms) * EPS)
    bound = total * total / Fraction(lam_lo)
    return bound, bound, {"method": "(sum_j b_j |D T0 e_j|)^2 / lambda_min(D X D) (more than "
                                    f"{MAX_CORNER_STATES} nonzero bounds: no corner enumeration)",
                          "corners": 0}


def input_weights(data: ResultData, Xs: Dyadic) -> list[Fraction]:
    """``F_i X F_i^T`` exactly: ``X[n+i, n+i]`` (position) or ``K_i X K_i^T`` (velocity, state)."""
    if data.feedback == "position":
        return [Fraction(int(Xs.N[data.n + i, data.n + i]), 1 << Xs.shift) for i in range(data.m)]
    K = Dyadic.from_float(data.K)
    S = K @ Xs @ K.T
    return [Fraction(int(S.N[i, i]), 1 << S.shift) for i in range(data.m)]


def proof_checks(data: ResultData, limits: dict[str, Any]) -> list[Check]:
    """``limits.u{i}.proof`` for every input."""
    words = set_words(limits, data.feedback)
    energy = limits["W"] or 0.0
    ids = [(f"{FAMILY}.u{i + 1}.proof", _title(i, limits["u_max"][i], words)) for i in range(data.m)]
    mu = hinf_level(data) if energy > 0 else 0.0
    reason = None
    if data.X is None:
        reason = ("no common Lyapunov matrix X is stored (audit mode, or a parameter-dependent "
                  "certificate), so the invariant ellipsoid cannot be formed; the input limit is NOT proved")
    elif energy > 0 and mu is None:
        reason = ("disturbance_energy needs the H-infinity LMI (12) (a stored mu or gamma): without it "
                  "V' <= mu |w|^2 is not available; the input limit is NOT proved")
    if reason is not None:
        return [Check.from_margin(cid, FAMILY, title, -math.inf, 0.0, {"reason": reason, "statement": words})
                for cid, title in ids]
    assert data.X is not None and mu is not None
    Xs = exact_X(data)               # (X + X^T) / 2 exactly, or V V^T for a stored factor
    D = _jacobi(np.asarray(data.X, dtype=float))
    Dd = Dyadic.from_float(np.diag(D))
    Xhat = Dd @ Xs @ Dd
    lam_lo = _lambda_lower(Xhat)
    if lam_lo <= 0:
        return [Check.from_margin(cid, FAMILY, title, math.nan, 0.0,
                                  {"reason": "lambda_min(D X D) could not be bounded away from 0",
                                   "statement": words}) for cid, title in ids]
    rho_nom, rho_up, how = initial_level(data, limits["initial_state"], D, Xhat, lam_lo)
    extra = Fraction(mu) * Fraction(energy)
    weights = input_weights(data, Xs)
    checks = []
    for i, (cid, title) in enumerate(ids):
        u = limits["u_max"][i]
        square_up = (rho_up + extra) * weights[i]
        proved = square_up < Fraction(u) ** 2                       # exact decision
        nominal = math.sqrt(float((rho_nom + extra) * weights[i]))
        upper = math.sqrt(_up(square_up)) * (1 + 2 * EPS)
        tolerance = (upper - nominal) + 4 * EPS * max(u, upper)
        check = Check.from_margin(cid, FAMILY, title, u - nominal, tolerance, {
            "statement": words, "u_max": u, "bound": upper, "bound_nominal": nominal,
            "rho0": _up(rho_up), "mu": mu, "disturbance_energy": energy, "F_X_Ft": float(weights[i]),
            "lambda_min_lower_DXD": lam_lo, **how, "exact_decision": "proved" if proved else "not proved",
            "relies_on": "V' <= mu |w|^2 - |z|^2 (LMI (12)) or V' < 0 (LMIs (14)/(16)) for the stored "
                         "K with the stored X: lmi.* and lmi-exact.gain"})
        if check.status is Status.PASS and not proved:              # cannot happen; never pass unproved
            check = Check(cid, FAMILY, title, Status.INCONCLUSIVE, check.margin, check.tolerance,
                          check.evidence)
        checks.append(check)
    return checks


def _title(i: int, u: float, words: str) -> str:
    return f"|u{i + 1}(t)| <= u_max = {u:g} for all t >= 0, for {words} (invariant ellipsoid of X)"


# --- the simulations -------------------------------------------------------------------------------

def simulation_runs(data: ResultData) -> list[dict[str, Any]]:
    """Every stored run (an entry is one run, or a scenario holding ``runs``)."""
    out = []
    for entry in data.raw.get("simulations") or []:
        if isinstance(entry, dict):
            out += [r for r in (entry.get("runs") or [entry]) if isinstance(r, dict)]
    return out


def run_peaks(run: dict[str, Any], m: int) -> list[float]:
    """Peak |u_i| of a run: the commanded (unsaturated) input ``u_command`` when stored (saturated
    runs), else ``u`` (no saturation: commanded = applied), and never below the stored metric."""
    series = run.get("u_command") if run.get("u_command") is not None else run.get("u")
    peaks = [0.0] * m
    try:
        arr = np.abs(np.asarray(series, dtype=float)).reshape(m, -1) if series is not None else None
    except (TypeError, ValueError):
        raise ResultFormatError(f"$.simulations: run {run.get('name')!r}: u is not an m x T array") from None
    if arr is not None and arr.size:
        peaks = [float(v) for v in arr.max(axis=1)]
    stored = (run.get("metrics") or {}).get("peak_u") or []
    for i, v in enumerate(stored[:m]):
        if isinstance(v, (int, float)) and math.isfinite(v):
            peaks[i] = max(peaks[i], float(v))
    return peaks


def simulation_checks(data: ResultData, limits: dict[str, Any], stated: bool) -> list[Check]:
    """``limits.u{i}.simulations``: no stored run exceeds u_max (sampled evidence)."""
    runs = simulation_runs(data)
    if not runs:
        return []
    peaks = [run_peaks(r, data.m) for r in runs]
    checks = []
    for i in range(data.m):
        u = limits["u_max"][i]
        worst = max(range(len(runs)), key=lambda k: peaks[k][i])
        peak = peaks[worst][i]
        note = ("sampled evidence" if stated else
                "sampled evidence only: the limit itself is NOT PROVED, no initial-state set is stated")
        title = (f"stored simulations: peak |u{i + 1}| <= u_max = {u:g} ({note}; a run above it "
                 "refutes the limit)")
        over = [{"run": str(r.get("name")), "peak": p[i]} for r, p in zip(runs, peaks, strict=True) if p[i] > u]
        checks.append(Check.from_margin(f"{FAMILY}.u{i + 1}.simulations", FAMILY, title, u - peak,
                                        SIM_DIGITS_TOLERANCE * max(u, peak), {
                                            "u_max": u, "peak": peak, "worst_run": str(runs[worst].get("name")),
                                            "runs": len(runs), "runs_over_limit": over[:20],
                                            "compared": "u_command (unsaturated) when stored, else u",
                                            "proved": False}))
    return checks
