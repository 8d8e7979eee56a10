"""The realized (position-only / velocity-only) closed loop is equivalent to the design closed loop.

Equation numbers refer to the paper in ``../shared/paper/``. From the gain ``K`` alone the checker derives
``K1, K2, K3`` (Eq. (21) / Eq. (41)) and the controller of the change of variables:

* position, ``L = K2 S^-1``, ``z = u + L (d - E omega)`` (Eq. (28) generalized), ``omega' = w``:
  ``Ac = -K3``, ``Bc = [-K1 + K3 L, -K3 L E]``, ``Cc = I``, ``Dc = [-L, L E]``, ``y_m = [d; omega]``
  (Eqs. (31)-(34));
* velocity, ``g = z - K1 d`` (Fig. 5): ``Ac = -K3``, ``Bc = [K3 K2 - K1 S, -K1 E]``, ``Cc = K3``,
  ``Dc = [-K3 K2, 0]``, ``y_m = [v; w]``;
* state: ``Dc = -K``, ``y_m = x``.

Independently, the realized loop is assembled from the plant vertex and the STORED controller
(``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m``) and compared with the design loop
``A_aug - B_aug K`` (Eq. (6)) through the similarity ``T`` of the change of variables: controller
matrices, ``T A_d = A_r T``, ``T H_d = H_r``, ``C_d = C_r T``, transfer functions, trajectories, and the
decay of a wrong initialization. These hold for any gain, stabilizing or not.

Thresholds. No threshold is a fixed number: each is an a-priori bound of the floating-point error of the
two computations being compared, derived from the conditioning of this problem (``u`` is the unit
roundoff ``eps / 2``, ``c = 32`` a safety factor for the constants of the textbook bounds, ``N`` the
dimension involved):

* ``equivalence.controller`` -- each controller matrix ``Y`` is a sum of products of ``K1, K2, K3, L, S,
  E`` with ``L = K2 S^-1`` (position) or ``K1, K2 = K3^-1 K[:, :n]`` (velocity). With the componentwise
  bound ``|fl(Y) - Y| <= N u sum |factors|`` and the relative error ``N u kappa`` of the solve
  (``kappa = cond(S)`` or ``cond(K3)``), both for lmifb's computation and for ours:

  .. math:: \\tau_Y = 2 c N u \\, \\kappa \\, \\| \\textstyle\\sum |\\text{factors}| \\| / \\|Y\\|.

* ``equivalence.similarity`` -- the residuals are relative to ``||T|| (||A_d|| + ||A_r||)`` (etc.);
  forming ``A_d = A_aug - B_aug K`` and ``A_r`` (plant + stored controller) costs the growth factors
  ``g_d = (||A_aug|| + ||B_aug|| ||K||) / ||A_d||``, ``g_r`` likewise, and the stored controller may
  differ from the exact one by ``tau_c = max_Y tau_Y`` amplified by
  ``a = (||B_u|| (||D_c|| + ||C_c||) + ||B_c|| + ||A_c||) / (||A_d|| + ||A_r||)``:

  .. math:: \\tau_{sim} = c N u (g_d + g_r) + \\tau_c \\, a.

* ``equivalence.tf`` -- both transfer functions are evaluated on power-of-two balanced realizations
  (exact similarities). At each frequency, with ``R = sI - A = P L U`` (partial pivoting) and
  ``x = R^-1 H`` (the factors are computed, not assumed), and the realized loop is the similarity image of the
  design loop up to the measured relative residual ``rho`` of ``equivalence.similarity`` (amplified by
  ``kappa(T_b)``). To first order, for each of the two evaluations

  .. math:: e = \\frac{\\gamma_{3N}\\, \\bigl\\| |C R^{-1}|\\, P |L||U|\\, |x| \\bigr\\|
                 + (N+1) u \\| |C| |x| + |G| \\|}{\\|G(s)\\|}, \\qquad
            \\tau_{tf}(\\omega) = 2\\,\\bigl(e_d + e_r + \\kappa(T_b)\\, \\rho\\, \\|A\\|\\,
            \\|C R^{-1}\\| \\|x\\| / \\|G(s)\\|\\bigr)

  (componentwise first-order bounds in the style of Skeel: a solve is exact for ``R + dR`` with
  ``|dR| <= gamma_3N P |L||U|``).

* ``equivalence.trajectory`` -- both loops are simulated on balanced realizations (exact ZOH
  steps ``x+ = Phi x + Gamma w``) and compared through ``T_b``, the similarity in balanced coordinates.
  Each step commits a relative rounding error ``e = c u (N + ||A_r dt||) kappa(T_b)`` (the product
  and the backward error ~ ``u ||A dt||`` of the Pade exponential, both simulations); such errors are
  not aligned from step to step, so over ``N_s`` steps they accumulate like ``sqrt(N_s)`` and are
  amplified at most by the transient growth ``P = max_k ||Phi^k||`` of the loop. The systematic part
  (the realized loop is the similarity image of the design loop only up to the residuals
  ``delta = ||T_b A_d - A_r T_b|| ||T_b^-1||``, ``r_H = ||T_b H_d - H_r||``) is propagated in full.
  With ``y_j = T_b x_j`` the design trajectory and ``w_j`` the disturbance:

  .. math:: \\tau_{traj} = e\\, P \\sqrt{N_s} + \\max_k \\sum_{j < k} \\|\\Phi^{k-1-j}\\|\\,
            dt\\,(\\delta \\|y_j\\| + r_H \\|w_j\\|) / \\max_i \\|y_i\\|.

  This check is evidence that the two loops behave alike; the identity itself is
  ``equivalence.similarity``.

A difference above its threshold fails. A threshold above :data:`MAX_RELATIVE_THRESHOLD` (``1e-3``)
is too weak to support the claim: the check is then *inconclusive* (the problem is too ill-conditioned
for this comparison), never a pass.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ._check import Check
from ._data import ResultData, Vertex
from ._loop_comparison import (
    EPS,
    SAFETY,
    UNIT_ROUNDOFF,
    _gap_check,
    _norm,
    _rel,
    _tf_check,
    _trajectory_check,
    balanced_system,
)
from ._loop_comparison import MAX_RELATIVE_THRESHOLD as MAX_RELATIVE_THRESHOLD
from .augment import augment, closed_loop


def _uses_w(data: ResultData) -> bool:
    return data.feedback != "state" and bool(np.any(data.E != 0))


def gain_blocks(data: ResultData) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``K1, K2, K3`` from ``K`` (Eq. (21), Eq. (41)); raises ``LinAlgError`` if ``K3`` is singular."""
    K, q, n = data.K, data.q, data.n
    if data.feedback == "state":
        return K[:, :q], K[:, q:n], None
    if data.feedback == "position":
        return K[:, :q], K[:, q:n], K[:, n:]
    K3 = -K[:, n:]  # Eq. (41)
    if np.linalg.cond(K3) > 1e12:
        raise np.linalg.LinAlgError(f"K3 = -K[:, n:] is singular (cond = {np.linalg.cond(K3):.3g})")
    return np.linalg.solve(K3, K[:, :q]), np.linalg.solve(K3, K[:, q:n]), K3


def expected_controller(data: ResultData) -> dict[str, np.ndarray]:
    """The controller the change of variables prescribes for the stored ``K``."""
    K1, K2, K3 = gain_blocks(data)
    S, E, m = data.S, data.E, data.m
    if data.feedback == "state":
        return {"Ac": np.zeros((0, 0)), "Bc": np.zeros((0, data.n)), "Cc": np.zeros((m, 0)),
                "Dc": -data.K}
    assert K3 is not None  # gain_blocks returns None only for state feedback
    if data.feedback == "position":
        L = np.linalg.solve(S.T, K2.T).T  # L = K2 S^-1
        Bc, Dc, Cc = -K1 + K3 @ L, -L, np.eye(m)  # Eqs. (31)-(34)
        Bw, Dw = -K3 @ L @ E, L @ E
    else:
        Bc, Dc, Cc = K3 @ K2 - K1 @ S, -K3 @ K2, K3
        Bw, Dw = -K1 @ E, np.zeros((m, data.p))
    if _uses_w(data):
        Bc, Dc = np.hstack([Bc, Bw]), np.hstack([Dc, Dw])
    return {"Ac": -K3, "Bc": Bc, "Cc": Cc, "Dc": Dc}


def realized_controller(data: ResultData) -> dict[str, np.ndarray] | None:
    """The stored ``Ac, Bc, Cc, Dc`` when they fit the realization K's change of variables gives
    (shapes), else None (``equivalence.realization`` fails then and says why); the controller the
    realized-loop checks (``poles.realized``, ``hinf.realized``) wire to the plant."""
    try:
        c = stored_controller(data, {k: v.shape for k, v in expected_controller(data).items()})
    except np.linalg.LinAlgError:
        return None
    return None if isinstance(c, str) else c


def stored_controller(data: ResultData, shapes: dict[str, tuple]) -> dict[str, np.ndarray] | str:
    """Stored controller matrices reshaped, or a reason string if they do not fit."""
    out = {}
    for name, shape in shapes.items():
        raw = data.controller.get(name)
        try:
            arr = np.array(raw if raw is not None else [], dtype=float)
        except (TypeError, ValueError):
            return f"controller.{name} is not numeric"
        if 0 in shape:
            # an empty matrix must be stored empty: entries stored there would be implemented (and
            # exported to controller.mat) although no check reads them
            if arr.size:
                return (f"controller.{name} has {arr.size} entries although the controller has no "
                        f"state to give it (expected shape {shape})")
            arr = np.zeros(shape)
        if arr.shape != shape:
            return f"controller.{name} has shape {arr.shape}, expected {shape}"
        out[name] = arr
    return out


def _measurement_maps(data: ResultData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``y_m = Px x + Po omega + Pw w`` for the kind of feedback."""
    n, q, p = data.n, data.q, data.p
    k = p if _uses_w(data) else 0
    if data.feedback == "state":
        return np.eye(n), np.zeros((n, 0)), np.zeros((n, p))
    Px = np.zeros((q + k, n))
    Px[:q, :q] = np.eye(q) if data.feedback == "position" else 0.0
    Px[:q, q:] = np.eye(q) if data.feedback == "velocity" else 0.0
    Po = np.vstack([np.zeros((q, k)), np.eye(k)]) if data.feedback == "position" else np.zeros((q + k, 0))
    Pw = np.vstack([np.zeros((q, p)), np.eye(k, p)]) if data.feedback == "velocity" and k else \
        np.zeros((q + k, p))
    return Px, Po, Pw


def realized_loop(data: ResultData, v: Vertex, c: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """``(A, H, C, G)`` of plant + stored controller, state ``[x; xi; omega]``."""
    Px, Po, Pw = _measurement_maps(data)
    n, nc, k = data.n, c["Ac"].shape[0], Po.shape[1]
    F = np.hstack([c["Dc"] @ Px, c["Cc"], c["Dc"] @ Po])  # u = F [x; xi; omega] + Fw w
    Fw = c["Dc"] @ Pw
    A = np.block([[v.A, np.zeros((n, nc + k))], [c["Bc"] @ Px, c["Ac"], c["Bc"] @ Po],
                  [np.zeros((k, n + nc + k))]])
    Bu = np.vstack([v.B, np.zeros((nc + k, data.m))])
    H = np.vstack([v.H, c["Bc"] @ Pw, np.eye(k, data.p)])
    return A + Bu @ F, H + Bu @ Fw, np.hstack([v.C, np.zeros((data.ny, nc + k))]) + v.D @ F, \
        v.G + v.D @ Fw


def design_loop(data: ResultData, v: Vertex) -> tuple[np.ndarray, ...]:
    """Design closed loop (Eq. (6)), extended by ``omega' = w`` when the realization needs it."""
    cl = closed_loop(data.feedback, v, data.K)
    k = data.p if data.feedback == "position" and _uses_w(data) else 0
    na = cl.A.shape[0]
    A = np.block([[cl.A, np.zeros((na, k))], [np.zeros((k, na + k))]])
    return A, np.vstack([cl.H, np.eye(k, data.p)]), np.hstack([cl.C, np.zeros((data.ny, k))]), cl.G


def similarity(data: ResultData) -> np.ndarray:
    """``T``: position ``z = u + L (d - E omega)``, velocity ``g = z - K1 d``, state identity."""
    n, q, m = data.n, data.q, data.m
    if data.feedback == "state":
        return np.eye(n)
    K1, K2, _ = gain_blocks(data)
    k = data.p if data.feedback == "position" and _uses_w(data) else 0
    T = np.eye(n + m + k)
    if data.feedback == "position":
        L = np.linalg.solve(data.S.T, K2.T).T
        T[n:n + m, :q] = L
        T[n:n + m, n + m:] = -L @ data.E if k else 0.0
    else:
        T[n:, :q] = -K1
    return T


def _solve_condition(data: ResultData) -> float:
    """Condition of the solve of the change of variables, on the equilibrated matrix: ``S``
    (position, ``L = K2 S^-1``), ``K3`` (velocity, ``K1, K2 = K3^-1 ...``); 1 for state feedback."""
    if data.feedback == "state":
        return 1.0
    M = data.S if data.feedback == "position" else data.K[:, data.n:]
    D = np.asarray(M, dtype=float)
    for _ in range(4):
        r = np.max(np.abs(D), axis=1)
        D = D / np.exp2(np.round(np.log2(np.where(r > 0, r, 1.0))))[:, None]
        c = np.max(np.abs(D), axis=0)
        D = D / np.exp2(np.round(np.log2(np.where(c > 0, c, 1.0))))[None, :]
    return float(np.linalg.cond(D))


def _factor_scales(data: ResultData) -> dict[str, float]:
    """``|| sum |factors| ||`` of each controller matrix (the scale of its rounding error)."""
    K1, K2, K3 = (np.abs(b) if b is not None else None for b in gain_blocks(data))
    S, E = np.abs(data.S), np.abs(data.E)
    if data.feedback == "state":
        return {"Ac": 0.0, "Bc": 0.0, "Cc": 0.0, "Dc": _norm(np.abs(data.K))}
    assert K1 is not None and K2 is not None and K3 is not None  # None only for state feedback
    if data.feedback == "position":
        L = np.abs(np.linalg.solve(data.S.T, gain_blocks(data)[1].T).T)
        out = {"Ac": _norm(K3), "Cc": 1.0, "Bc": _norm(K1 + K3 @ L), "Dc": _norm(L)}
        if _uses_w(data):
            out["Bc"] = max(out["Bc"], _norm(K3 @ L @ E))
            out["Dc"] = max(out["Dc"], _norm(L @ E))
        return out
    out = {"Ac": _norm(K3), "Cc": _norm(K3), "Bc": _norm(K3 @ K2 + K1 @ S), "Dc": _norm(K3 @ K2)}
    if _uses_w(data):
        out["Bc"] = max(out["Bc"], _norm(K1 @ E))
    return out


def controller_thresholds(data: ResultData) -> dict[str, float]:
    """Absolute error bounds ``2 c N u kappa || sum |factors| ||`` of each controller matrix."""
    size = data.n_aug + data.p
    unit = 2 * SAFETY * size * UNIT_ROUNDOFF * _solve_condition(data)
    return {k: unit * v for k, v in _factor_scales(data).items()}


#: The controller matrices whose change of variables involves no rounding: copies, negations and
#: slices of K, the identity (state: Dc = -K; position: Ac = -K3, Cc = I; velocity: Ac = -K3 and
#: Cc = K3 with K3 = -K[:, n:]). They must be stored exactly; a threshold there would only admit
#: forgeries (a huge gain lets a perturbation inside c N u ||K|| move a pole across the boundary).
EXACT_MATRICES = {"state": ("Ac", "Bc", "Cc", "Dc"), "position": ("Ac", "Cc"),
                  "velocity": ("Ac", "Cc")}


def _controller_check(data: ResultData, mine: dict, stored: dict) -> Check:
    """Differences relative to the factor scale of each matrix (not to ``||Y||``, which can vanish
    by cancellation); threshold ``2 c N u kappa``; the matrices of :data:`EXACT_MATRICES` must be
    equal bit for bit (relative difference 0, or infinite)."""
    scales = _factor_scales(data)
    threshold = 2 * SAFETY * (data.n_aug + data.p) * UNIT_ROUNDOFF * _solve_condition(data)
    exact = EXACT_MATRICES.get(data.feedback, ())
    rels = {k: (0.0 if np.array_equal(stored[k], mine[k]) else math.inf) if k in exact else
            _rel(stored[k], mine[k], max(scales[k], float(np.linalg.norm(mine[k])), 1e-300))
            for k in mine}
    return _gap_check("equivalence.controller", "stored controller equals the change of variables of K",
                      max(rels.values(), default=0.0), threshold,
                      {"per_matrix": rels, "exact_matrices": list(exact),
                       "solve_condition": _solve_condition(data)})


def _similarity_threshold(data: ResultData, v: Vertex, T: np.ndarray, d: tuple, r: tuple,
                          stored: dict) -> float:
    """``c N u (g_d + g_r) + tau_c a`` (module docstring)."""
    a = augment(data.feedback, v)
    nA_d, nA_r = _norm(d[0]), _norm(r[0])
    size = d[0].shape[0]
    g_d = (_norm(a.A) + _norm(a.B) * _norm(data.K)) / max(nA_d, 1e-300)
    bu = _norm(v.B)
    ctrl = sum(_norm(stored[k]) for k in ("Ac", "Bc", "Cc", "Dc"))
    g_r = (_norm(v.A) + bu * ctrl + ctrl) / max(nA_r, 1e-300)
    dev = controller_thresholds(data)
    amp = (bu * (dev["Dc"] + dev["Cc"]) + dev["Bc"] + dev["Ac"]) / max(nA_d + nA_r, 1e-300)
    return SAFETY * size * UNIT_ROUNDOFF * (g_d + g_r) + amp


def _similarity_check(i: int, T: np.ndarray, d: tuple, r: tuple, threshold: float) -> Check:
    nT = float(np.linalg.norm(T))
    gaps = {"A": _rel(T @ d[0], r[0] @ T, float(nT * (np.linalg.norm(d[0]) + np.linalg.norm(r[0])) + 1e-300)),
            "H": _rel(T @ d[1], r[1], float(nT * np.linalg.norm(d[1]) + np.linalg.norm(r[1]) + 1e-300)),
            "C": _rel(d[2], r[2] @ T, float(np.linalg.norm(d[2]) + nT * np.linalg.norm(r[2]) + 1e-300)),
            "G": _rel(d[3], r[3], float(np.linalg.norm(d[3]) + 1e-300))}
    return _gap_check(f"equivalence.similarity.v{i}", f"vertex {i}: T A_d = A_r T, T H_d = H_r, "
                      "C_d = C_r T, G_d = G_r", max(gaps.values()), threshold, {"per_matrix": gaps})


def _initialization_check(data: ResultData, d: tuple, r: tuple, nc: int) -> Check:
    """Wrong controller initialization: the difference ``e(t) = exp(A_r t) e0`` decays at the loop rate."""
    A_design = closed_loop(data.feedback, data.vertices[0], data.K).A
    A_bal = balanced_system((A_design, np.zeros((A_design.shape[0], 0)), np.zeros((0, A_design.shape[0])),
                             np.zeros((0, 0))))[0][0]     # exact similarity: same eigenvalues
    w, V = np.linalg.eig(A_bal)
    abscissa = float(np.max(w.real))
    tol = float(np.linalg.cond(V)) * 4 * A_bal.shape[0] * EPS * float(np.linalg.norm(A_bal))
    e0 = np.zeros(r[0].shape[0])
    e0[data.n:data.n + nc] = np.random.default_rng(3).standard_normal(nc)
    horizon = 10.0 / max(abs(abscissa), 1e-3)
    times = np.linspace(horizon / 2, horizon, 5)
    norms = np.array([np.linalg.norm(expm(r[0] * t) @ e0) for t in times])
    with np.errstate(divide="ignore"):
        rate = float(np.polyfit(times, np.log(np.maximum(norms, 1e-300)), 1)[0])
    rule = ("g(0) = 0 instead of z(0) - K1 d(0)" if data.feedback == "velocity"
            else "z(0) = 0 although u(0) != -K2 S^-1 (d(0) - E omega(0))")
    return Check.from_margin("equivalence.initialization", "equivalence",
                             f"wrong initialization ({rule}) decays: design loop is Hurwitz",
                             -abscissa, tol, {"estimated_decay_rate": rate, "spectral_abscissa": abscissa,
                                              "initial_error": float(np.linalg.norm(e0))})


def _failure(reason: str) -> list[Check]:
    return [Check.from_margin("equivalence.realization", "equivalence",
                              "the realized controller exists for the stored gain", -math.inf, 0.0,
                              {"reason": reason})]


def check_equivalence(data: ResultData) -> list[Check]:
    """Family ``equivalence``: controller, similarity, transfer functions, trajectory, initialization."""
    try:
        mine = expected_controller(data)
        T = similarity(data)
    except np.linalg.LinAlgError as exc:
        return _failure(f"{data.feedback} feedback: {exc}; the realization does not exist"
                        if data.feedback == "velocity" else f"S is singular: {exc}")
    stored = stored_controller(data, {k: v.shape for k, v in mine.items()})
    if isinstance(stored, str):
        return _failure(stored)
    checks = [_controller_check(data, mine, stored)]
    loops = [(design_loop(data, v), realized_loop(data, v, stored)) for v in data.vertices]
    for i, (v, (d, r)) in enumerate(zip(data.vertices, loops, strict=True), start=1):
        sim = _similarity_check(i, T, d, r, _similarity_threshold(data, v, T, d, r, stored))
        checks.append(sim)
        # the comparisons below assume the claim (similar up to rounding): the residual they allow for
        # is the measured one, never more than the similarity threshold
        rho = min(float(sim.evidence["relative_difference"]), float(sim.evidence["threshold"]))
        checks.append(_tf_check(data, i, d, r, T, rho))
    checks.append(_trajectory_check(data, T, *loops[0], float(checks[1].evidence["threshold"])))
    if mine["Ac"].shape[0]:
        checks.append(_initialization_check(data, *loops[0], mine["Ac"].shape[0]))
    return checks


def check_gain_blocks(data: ResultData) -> list[Check]:
    """Family ``consistency``: stored ``gain.K1, K2, K3`` equal the blocks derived from ``K``."""
    gain = data.raw.get("gain") or {}
    try:
        blocks = dict(zip(("K1", "K2", "K3"), gain_blocks(data), strict=True))
    except np.linalg.LinAlgError:
        blocks = {"K1": None, "K2": None, "K3": None}
    # slices of K (and K3 = -K[:, n:]) are exact; velocity feedback's K1, K2 = K3^-1 K[:, ...] are
    # solves, compared within the rounding bound of the controller check (2 c N u kappa)
    solved = ("K1", "K2") if data.feedback == "velocity" else ()
    threshold = 2 * SAFETY * (data.n_aug + data.p) * UNIT_ROUNDOFF * _solve_condition(data)
    worst = 0.0
    for name, mine in blocks.items():
        raw = gain.get(name)
        if mine is None or raw is None:
            worst = max(worst, 0.0 if (mine is None) == (raw is None) or name == "K3" else math.inf)
            continue
        try:
            got = np.array(raw, dtype=float).reshape(mine.shape)
        except (TypeError, ValueError):
            worst = math.inf
            continue
        if name not in solved:
            worst = max(worst, 0.0 if np.array_equal(got, mine) else math.inf)
            continue
        worst = max(worst, _rel(got, mine, max(float(np.linalg.norm(mine)), 1e-300)) / threshold)
    return [Check.from_margin("consistency.gain-blocks", "consistency",
                              "stored K1, K2, K3 equal the blocks of K (Eq. (21) / Eq. (41))",
                              1.0 - worst, 0.0, {"relative_difference_to_threshold": worst,
                                                 "threshold": threshold, "exact_blocks": [
                                                     k for k in ("K1", "K2", "K3") if k not in solved]})]
