"""Hand-built ``results.json`` documents for the checker tests (independent of ``lmifb``).

The plants are written out from first principles, the LMIs of the paper (Theorems 1-2; equation numbers
refer to the paper in ``../shared/paper/``) are solved here with cvxpy directly, and the realized
controller is written from the formulas of docs/results-format.md.
"""

from __future__ import annotations

import copy
import warnings

import cvxpy as cp
import numpy as np


def _lists(a: np.ndarray) -> list:
    a = np.asarray(a, dtype=float)
    return [list(map(float, row)) for row in a] if a.shape[0] else []


def spring_chain(masses, k=2.0, c=0.3, *, p=1, ny=1):
    """Canonical chain of q masses on springs (S = I, E = 0); force input on the first mass."""
    q = len(masses)
    Kmat = k * (2 * np.eye(q) - np.eye(q, k=1) - np.eye(q, k=-1))
    Minv = np.diag(1.0 / np.asarray(masses, dtype=float))
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-Minv @ Kmat, -c * Minv]])
    B = np.vstack([np.zeros((q, 1)), Minv[:, :1]])
    H = np.vstack([np.zeros((q, p)), Minv[:, -1:] @ np.ones((1, p))]) if p else np.zeros((2 * q, 0))
    C = np.zeros((ny, 2 * q))
    if ny:
        C[0, 0] = 1.0
    return {"A": A, "B": B, "H": H, "C": C, "D": np.zeros((ny, 1)) + (0.1 if ny else 0),
            "G": np.zeros((ny, p)), "S": np.eye(q), "E": np.zeros((q, p))}


def quarter_car(ms, mus=1.0, ks=9.0, kus=25.0, cs=0.5):
    """Non-canonical quarter car: d = [zs - zus, zus - zr], v = [zs', zus'], w = zr' (S != I, E != 0)."""
    S = np.array([[1.0, -1.0], [0.0, 1.0]])
    E = np.array([[0.0], [-1.0]])
    a21 = np.array([[-ks / ms, 0.0], [ks / mus, -kus / mus]])
    a22 = np.array([[-cs / ms, cs / ms], [cs / mus, -cs / mus]])
    A = np.block([[np.zeros((2, 2)), S], [a21, a22]])
    B = np.array([[0.0], [0.0], [1.0 / ms], [-1.0 / mus]])
    H = np.vstack([E, np.zeros((2, 1))])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return {"A": A, "B": B, "H": H, "C": C, "D": np.array([[0.05]]), "G": np.zeros((1, 1)),
            "S": S, "E": E}


def augment(kind, v):
    """Eqs. (18)-(21) / (37)-(38), written out again for the tests."""
    n, m = v["B"].shape
    if kind == "state":
        return v["A"], v["B"], v["H"], v["C"], v["D"]
    Z = np.zeros
    if kind == "position":
        A = np.block([[v["A"], v["B"]], [Z((m, n + m))]])
        return A, np.vstack([Z((n, m)), np.eye(m)]), np.vstack([v["H"], Z((m, v["H"].shape[1]))]), \
            np.hstack([v["C"], v["D"]]), Z((v["C"].shape[0], m))
    A = np.block([[v["A"], Z((n, m))], [Z((m, n + m))]])
    return A, np.vstack([v["B"], -np.eye(m)]), np.vstack([v["H"], Z((m, v["H"].shape[1]))]), \
        np.hstack([v["C"], Z((v["C"].shape[0], m))]), v["D"]


def _constraints(aug, vertices, X, M, t, alpha, radius, theta, mu):
    na = X.shape[0]
    cons = [X >> t * np.eye(na)]
    for (A, B, H, C, D), v in zip(aug, vertices, strict=True):
        W = A @ X - B @ M
        He = W + W.T
        cons.append(He + 2 * (alpha or 0.0) * X << -t * np.eye(na))
        if radius is not None:
            cons.append(cp.bmat([[-radius * X, W], [W.T, -radius * X]]) << -t * np.eye(2 * na))
        if theta is not None:
            s, c = np.sin(np.radians(theta)), np.cos(np.radians(theta))
            cons.append(cp.bmat([[s * He, c * (W - W.T)], [c * (W.T - W), s * He]]) << -t * np.eye(2 * na))
        if mu is not None:
            p, ny = H.shape[1], C.shape[0]
            Zc = C @ X - D @ M
            cons.append(cp.bmat([[He, H, Zc.T], [H.T, -mu * np.eye(p), v["G"].T],
                                 [Zc, v["G"], -np.eye(ny)]]) << -t * np.eye(na + p + ny))
    return cons


def solve_lmis(vertices, kind, alpha=None, radius=None, theta=None, hinf=False):
    """Solve Theorems 1-2 with cvxpy for a well-centred (X, M): returns X, M, mu (None unless hinf).

    Without hinf: maximize the common margin t with trace X = n_aug. With hinf: minimize mu, then fix
    mu to 1.05 mu* and maximize the margin t <= 1.
    """
    aug = [augment(kind, v) for v in vertices]
    na, m = aug[0][1].shape
    X, M, t = cp.Variable((na, na), symmetric=True), cp.Variable((m, na)), cp.Variable()
    box = [cp.norm(M, "fro") <= 1e3 * na]
    mu_value = None
    if hinf:
        mu = cp.Variable()
        cons = _constraints(aug, vertices, X, M, 1e-7, alpha, radius, theta, mu)
        with warnings.catch_warnings():  # the checker under test judges the result
            warnings.simplefilter("ignore")
            cp.Problem(cp.Minimize(mu), cons + box).solve(solver=cp.CLARABEL)
        mu_value = 1.05 * float(mu.value)
        cons = _constraints(aug, vertices, X, M, t, alpha, radius, theta, mu_value) + [t <= 1.0]
    else:
        cons = _constraints(aug, vertices, X, M, t, alpha, radius, theta, None) + [cp.trace(X) == na]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp.Problem(cp.Maximize(t), cons + box).solve(solver=cp.CLARABEL)
    X_val = (X.value + X.value.T) / 2
    return X_val, M.value, mu_value


def controller(kind, K, S, E, q, n):
    """Realized controller and gain blocks of docs/results-format.md."""
    m = K.shape[0]
    p = E.shape[1]
    with_w = bool(np.any(E != 0))
    if kind == "state":
        return {"Ac": np.zeros((0, 0)), "Bc": np.zeros((0, n)), "Cc": np.zeros((m, 0)), "Dc": -K}, \
            {"K1": K[:, :q], "K2": K[:, q:], "K3": None}
    if kind == "position":
        K1, K2, K3 = K[:, :q], K[:, q:n], K[:, n:]
        L = K2 @ np.linalg.inv(S)
        Bc, Dc = -K1 + K3 @ L, -L
        if with_w:
            Bc, Dc = np.hstack([Bc, -K3 @ L @ E]), np.hstack([Dc, L @ E])
        return {"Ac": -K3, "Bc": Bc, "Cc": np.eye(m), "Dc": Dc}, {"K1": K1, "K2": K2, "K3": K3}
    K3 = -K[:, n:]
    K1, K2 = np.linalg.solve(K3, K[:, :q]), np.linalg.solve(K3, K[:, q:n])
    Bc, Dc = K3 @ K2 - K1 @ S, -K3 @ K2
    if with_w:
        Bc, Dc = np.hstack([Bc, -K1 @ E]), np.hstack([Dc, np.zeros((m, p))])
    return {"Ac": -K3, "Bc": Bc, "Cc": K3, "Dc": Dc}, {"K1": K1, "K2": K2, "K3": K3}


def make_result(vertices, kind, *, alpha=None, radius=None, theta=None, hinf=False, K=None,
                X=None, M=None, mu=None, parametric=None):
    """Assemble a results document; solves the LMIs unless ``K`` (audit) or ``X, M`` are given."""
    v0 = vertices[0]
    n, m = v0["B"].shape
    q, p, ny = n // 2, v0["H"].shape[1], v0["C"].shape[0]
    audit = K is not None and X is None
    if not audit and X is None:
        X, M, mu = solve_lmis(vertices, kind, alpha, radius, theta, hinf)
    if not audit:
        K = np.linalg.solve(X.T, M.T).T
    ctrl, blocks = controller(kind, K, v0["S"], v0["E"], q, n)
    families = (["hinf"] if hinf else []) + (["alpha"] if alpha is not None else []) + \
        (["radius"] if radius is not None else []) + (["theta"] if theta is not None else [])
    keys = ("A", "B", "H", "C", "D", "G")
    aug_vertices = []
    for v in vertices:
        A, B, H, C, D = augment(kind, v)
        aug_vertices.append({"A": _lists(A), "B": _lists(B), "H": _lists(H), "C": _lists(C),
                             "D": _lists(D), "G": _lists(v["G"])})
    nc = ctrl["Ac"].shape[0]
    return {
        "schema": "lmifb/result/v1", "name": "fixture",
        "design": {"feedback": kind, "objective": "hinf" if hinf else "feasible",
                   "region": {"alpha": alpha, "radius": radius, "theta_deg": theta},
                   "limits": None, "mode": "audit" if audit else "synthesis"},
        "plant": {"n": n, "q": q, "m": m, "p": p, "ny": ny, "names": {},
                  "vertices": [{k: _lists(v[k]) for k in keys} for v in vertices],
                  "S": _lists(v0["S"]), "E": _lists(v0["E"]),
                  "canonical": bool(np.allclose(v0["S"], np.eye(q)) and not np.any(v0["E"])),
                  "parametric": parametric},
        "augmented": {"kind": kind, "n": K.shape[1], "state_names": [], "vertices": aug_vertices},
        "gain": {"K": _lists(K), **{k: (None if b is None else _lists(b)) for k, b in blocks.items()},
                 "source": "audit" if audit else "synthesized"},
        "lmi": None if audit else {"X": _lists(X), "M": _lists(M), "mu": mu,
                                   "gamma": None if mu is None else float(np.sqrt(mu)),
                                   "epsilon": 1e-6, "families": families, "scaling": None},
        "controller": {"kind": kind, "nc": nc, **{k: _lists(ctrl[k]) for k in ("Ac", "Bc", "Cc", "Dc")},
                       "measurements": [], "measurement_kind": [], "state_names": [],
                       "initialization": {}},
        "solver": None, "certificate": None, "simulations": None, "versions": {},
    }


def modified(doc, path, value):
    """Deep copy of ``doc`` with ``doc[path[0]][path[1]]... = value``."""
    out = copy.deepcopy(doc)
    target = out
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return out


def quarter_car_parametric(ms_range=(1.5, 2.5), mus=1.0, ks=9.0, kus=25.0, cs=0.5):
    """``plant.parametric`` of :func:`quarter_car` with interval parameter ``Ms`` (entries 1/Ms)."""
    f = repr
    A = [["0", "0", "1", "-1"], ["0", "0", "0", "1"],
         [f"-{f(ks)}/Ms", "0", f"-{f(cs)}/Ms", f"{f(cs)}/Ms"],
         [f"{f(ks)}/Mus", f"-{f(kus)}/Mus", f"{f(cs)}/Mus", f"-{f(cs)}/Mus"]]
    return {"parameters": {"Ms": {"min": ms_range[0], "max": ms_range[1]}, "Mus": {"value": mus}},
            "interval_parameters": ["Ms"],
            "vertex_parameters": [{"Ms": ms_range[0]}, {"Ms": ms_range[1]}],
            "expressions": {"A": A, "B": [["0"], ["0"], ["1/Ms"], ["-1/Mus"]],
                            "H": [["0"], ["-1"], ["0"], ["0"]], "C": [["1", "0", "0", "0"]],
                            "D": [["0.05"]], "G": [["0"]]},
            "affine": {"Ms": False}}
