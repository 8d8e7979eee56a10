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
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ._check import Check
from ._data import ResultData, Vertex
from .augment import closed_loop

THRESHOLD = 1e-10
EPS = np.finfo(float).eps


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


def stored_controller(data: ResultData, shapes: dict[str, tuple]) -> dict[str, np.ndarray] | str:
    """Stored controller matrices reshaped, or a reason string if they do not fit."""
    out = {}
    for name, shape in shapes.items():
        raw = data.controller.get(name)
        try:
            arr = np.zeros(shape) if 0 in shape else np.array(raw, dtype=float)
        except (TypeError, ValueError):
            return f"controller.{name} is not numeric"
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


def _rel(a: np.ndarray, b: np.ndarray, scale: float) -> float:
    gap = float(np.linalg.norm(a - b)) if a.size else 0.0
    return gap / scale if scale > 0 else gap


def _gap_check(cid: str, title: str, rel: float, threshold: float, evidence: dict) -> Check:
    return Check.from_margin(cid, "equivalence", title, threshold - rel, 0.0,
                             {**evidence, "relative_difference": rel, "threshold": threshold})


def _controller_check(data: ResultData, mine: dict, stored: dict) -> Check:
    rels = {k: _rel(stored[k], mine[k], max(float(np.linalg.norm(mine[k])), 1e-300)) for k in mine}
    return _gap_check("equivalence.controller", "stored controller equals the change of variables of K",
                      max(rels.values(), default=0.0), THRESHOLD, {"per_matrix": rels})


def _similarity_check(i: int, T: np.ndarray, d: tuple, r: tuple) -> Check:
    nT = float(np.linalg.norm(T))
    gaps = {"A": _rel(T @ d[0], r[0] @ T, nT * (np.linalg.norm(d[0]) + np.linalg.norm(r[0])) + 1e-300),
            "H": _rel(T @ d[1], r[1], nT * np.linalg.norm(d[1]) + np.linalg.norm(r[1]) + 1e-300),
            "C": _rel(d[2], r[2] @ T, np.linalg.norm(d[2]) + nT * np.linalg.norm(r[2]) + 1e-300),
            "G": _rel(d[3], r[3], np.linalg.norm(d[3]) + 1e-300)}
    return _gap_check(f"equivalence.similarity.v{i}", f"vertex {i}: T A_d = A_r T, T H_d = H_r, "
                      "C_d = C_r T, G_d = G_r", max(gaps.values()), THRESHOLD, {"per_matrix": gaps})


def _frequencies(A: np.ndarray, count: int = 20) -> np.ndarray:
    mags = np.abs(np.linalg.eigvals(A))
    mags = mags[mags > 1e-9]
    lo, hi = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(np.log10(lo) - 1.5, np.log10(hi) + 1.5, count) * (1 + 1e-3 * np.pi)


def _response(sys: tuple, s: complex) -> tuple[np.ndarray, float]:
    A, H, C, G = sys
    R = s * np.eye(A.shape[0]) - A
    return C @ np.linalg.solve(R, H) + G, float(np.linalg.cond(R))


def _channels(data: ResultData, sys: tuple) -> list[tuple]:
    """w -> y, and a force on the velocity equations -> plant state (always available)."""
    A, H, C, G = sys
    size = A.shape[0]
    inject = np.zeros((size, data.q))
    inject[data.q:data.n] = np.eye(data.q)
    read = np.eye(data.n, size)
    out = [(A, inject, read, np.zeros((data.n, data.q)))]
    if data.p and data.ny:
        out.append(sys)
    return out


def _tf_check(data: ResultData, i: int, d: tuple, r: tuple) -> Check:
    worst, cond_worst = 0.0, 1.0
    for cd, cr in zip(_channels(data, d), _channels(data, r), strict=True):
        for w in _frequencies(d[0]):
            Gd, cond = _response(cd, 1j * w)
            Gr, _ = _response(cr, 1j * w)
            rel = _rel(Gr, Gd, float(np.linalg.norm(Gd)) + 1e-300)
            if rel > worst:
                worst, cond_worst = rel, cond
    threshold = 1e-8 + 1e3 * EPS * cond_worst
    return _gap_check(f"equivalence.tf.v{i}", f"vertex {i}: transfer functions agree at 20 frequencies",
                      worst, threshold, {"condition_of_sI_minus_A": cond_worst})


def _simulate(sys: tuple, x0: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Exact zero-order-hold discretization (expm) with a piecewise-constant disturbance."""
    A, H = sys[0], sys[1]
    k, p = A.shape[0], H.shape[1]
    Phi = expm(np.block([[A, H], [np.zeros((p, k + p))]]) * dt)
    x, out = x0.copy(), [x0.copy()]
    for j in range(steps):
        w = np.sin(0.37 * j + np.arange(p)) * 0.1
        x = Phi[:k, :k] @ x + Phi[:k, k:] @ w
        out.append(x)
    return np.array(out)


def _time_step(A: np.ndarray) -> float:
    rho = float(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0))
    return 0.05 / max(rho, 1e-3)


def _trajectory_check(data: ResultData, T: np.ndarray, d: tuple, r: tuple) -> Check:
    rng = np.random.default_rng(7)
    x0 = rng.standard_normal(d[0].shape[0])
    dt, steps = _time_step(d[0]), 400
    xd = _simulate(d, x0, dt, steps)
    xr = _simulate(r, T @ x0, dt, steps)
    n = data.n
    plant_rel = float(np.max(np.abs(xr[:, :n] - xd[:, :n]))) / float(np.max(np.abs(xd[:, :n])))
    state_rel = float(np.max(np.abs(xr - xd @ T.T))) / float(np.max(np.abs(xd @ T.T)))
    rel = max(plant_rel, state_rel)
    return _gap_check("equivalence.trajectory.v1", "vertex 1: simulated trajectories (same initial "
                      "state, same disturbance) agree", rel, 1e-7,
                      {"dt": dt, "steps": steps, "plant_state_difference": plant_rel})


def _initialization_check(data: ResultData, d: tuple, r: tuple, nc: int) -> Check:
    """Wrong controller initialization: the difference ``e(t) = exp(A_r t) e0`` decays at the loop rate."""
    A_design = closed_loop(data.feedback, data.vertices[0], data.K).A
    w, V = np.linalg.eig(A_design)
    abscissa = float(np.max(w.real))
    tol = float(np.linalg.cond(V)) * 4 * A_design.shape[0] * EPS * float(np.linalg.norm(A_design))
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
    for i, (d, r) in enumerate(loops, start=1):
        checks.append(_similarity_check(i, T, d, r))
        checks.append(_tf_check(data, i, d, r))
    checks.append(_trajectory_check(data, T, *loops[0]))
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
        worst = max(worst, _rel(got, mine, max(float(np.linalg.norm(mine)), 1e-300)))
    return [Check.from_margin("consistency.gain-blocks", "consistency",
                              "stored K1, K2, K3 equal the blocks of K (Eq. (21) / Eq. (41))",
                              1e-9 - worst, 0.0, {"relative_difference": worst, "threshold": 1e-9})]
