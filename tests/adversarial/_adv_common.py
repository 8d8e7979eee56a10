"""Shared builders for the adversarial tests (independent of the code under test).

The plants are written out here; the documents are assembled with ``tests/proofs_check/_fixtures.py``
(LMIs solved with cvxpy directly). The *truth* of every claim is computed here too, with numpy
eigenvalues, ``fractions.Fraction`` / ``mpmath`` for the exact value of an entry, and a dense frequency
sweep for H-infinity norms -- never by calling ``lmifb`` or ``proofs_check`` a second way.

The only use of the checker in a builder is :func:`scoped_document`, which asks ``proofs_check`` for
its own corner plants so that a forged document is *consistent* with what the checker derives (that
is the point of the attack: the checker must then judge the claim on its merits).
"""

from __future__ import annotations

import ast
import copy
import math

import numpy as np
from _fixtures import make_result

from proofs_check._data import parse_result
from proofs_check.scope import derive_scope

KEYS = ("A", "B", "H", "C", "D", "G")


def one_mass(k: float, c: float, b: float = 1.0, h: float = 1.0, s: float = 1.0, cy: float = 1.0,
             dy: float = 0.1) -> dict:
    """x = [d, v], d' = s v, v' = -k d - c v + b u + h w; output z = cy d + dy u."""
    return {"A": np.array([[0.0, s], [-k, -c]]), "B": np.array([[0.0], [b]]),
            "H": np.array([[0.0], [h]]), "C": np.array([[cy, 0.0]]), "D": np.array([[dy]]),
            "G": np.array([[0.0]]), "S": np.array([[s]]), "E": np.array([[0.0]])}


def parametric(parameters: dict, k: str, c: str, b: str = "1", h: str = "1", s: str = "1",
               cexpr: str = "1", dexpr: str = "0.1") -> dict:
    """``plant.parametric`` of :func:`one_mass` with expression entries."""
    return {"parameters": parameters,
            "interval_parameters": [p for p, v in parameters.items() if "min" in v],
            "expressions": {"A": [["0", s], [f"-({k})", f"-({c})"]], "B": [["0"], [b]],
                            "H": [["0"], [h]], "C": [[cexpr, "0"]], "D": [[dexpr]], "G": [["0"]]}}


def checker_vertices(par: dict) -> list[dict]:
    """The corner plants the checker derives for ``par`` (mid values), as plain matrices."""
    stub = make_result([one_mass(2.0, 0.5)], "position", K=np.ones((1, 3)), parametric=par)
    scope = derive_scope(parse_result(stub))
    out = []
    for v in scope.vertices:
        d = {k: np.array(getattr(v, k)) for k in KEYS}
        d["S"], d["E"] = d["A"][:1, 1:], d["H"][:1]
        out.append(d)
    return out


def scoped_document(par: dict, kind: str = "position", **kw) -> dict:
    """A results document whose stored vertices are the checker's own and whose LMIs are solved there
    (what a correct designer would write if it shared the checker's enclosure)."""
    return make_result(checker_vertices(par), kind, parametric=par, **kw)


# ---------------------------------------------------------------- the truth, computed independently
_OPS = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
        ast.Pow: np.power}
_FNS = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "exp": np.exp}


def evaluate(text: str, env: dict) -> np.ndarray:
    """numpy value of an expression (names looked up verbatim: no identifier normalization)."""
    def ev(n):
        if isinstance(n, ast.Constant):
            return np.float64(n.value)
        if isinstance(n, ast.Name):
            return np.float64(math.pi) if n.id == "pi" else np.asarray(env[n.id], dtype=float)
        if isinstance(n, ast.UnaryOp):
            return -ev(n.operand) if isinstance(n.op, ast.USub) else ev(n.operand)
        if isinstance(n, ast.BinOp):
            return _OPS[type(n.op)](ev(n.left), ev(n.right))
        return _FNS[n.func.id](ev(n.args[0]))
    with np.errstate(all="ignore"):
        return ev(ast.parse(text, mode="eval").body)


def augmented_position(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (18)-(21) written out: A_tp = [[A, B], [0, 0]], B_tp = [0; I]."""
    n, m = B.shape
    Aa = np.block([[A, B], [np.zeros((m, n + m))]])
    Ba = np.vstack([np.zeros((n, m)), np.eye(m)])
    return Aa, Ba


def position_loop_abscissa(K: np.ndarray, A: np.ndarray, B: np.ndarray) -> float:
    """Largest real part of the design closed loop of position feedback."""
    Aa, Ba = augmented_position(A, B)
    return float(np.max(np.linalg.eigvals(Aa - Ba @ K).real))


def hinf_sweep(Acl: np.ndarray, H: np.ndarray, C: np.ndarray, G: np.ndarray,
               count: int = 1500) -> float:
    """Largest singular value of C (jwI - Acl)^-1 H + G on a dense logarithmic grid (and w = 0)."""
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        return math.inf
    eye = np.eye(Acl.shape[0])
    worst = 0.0
    for w in np.concatenate([[0.0], np.logspace(-3, 3, count)]):
        resp = C @ np.linalg.solve(1j * w * eye - Acl, H.astype(complex)) + G
        worst = max(worst, float(np.linalg.norm(resp, 2)))
    return worst


def position_hinf(K: np.ndarray, v: dict, count: int = 1500) -> float:
    """H-infinity norm w -> z of the position-feedback design loop of the plant ``v`` (sampled)."""
    Aa, Ba = augmented_position(v["A"], v["B"])
    m = v["B"].shape[1]
    H = np.vstack([v["H"], np.zeros((m, v["H"].shape[1]))])
    C = np.hstack([v["C"], v["D"]])
    return hinf_sweep(Aa - Ba @ K, H, C, v["G"], count)


def with_expression(doc: dict, key: str, i: int, j: int, text: str) -> dict:
    out = copy.deepcopy(doc)
    out["plant"]["parametric"]["expressions"][key][i][j] = text
    return out
