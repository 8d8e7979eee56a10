"""Audit of the paper's controllability proofs (Theorems 3 and 4) as mathematical claims.

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

Every statement is a function of a pair ``(A, B)`` returning a *relative margin*: the minimum
eigenvalue of the relevant difference divided by the norm of the larger side (inequalities), or
minus the relative residual (identities), or the relative PBH margin (controllability). ``>= 0``
(up to the statement's tolerance) means "holds"; :func:`audit` runs all statements over samples.

Readings of the paper's indexing:

* (22) shows ``[0, B, AB, ..., A^{n+m-1} B]`` -- ``n+m+1`` block columns. The true controllability
  matrix of the ``(n+m)``-state pair ``(A_tp, B_tp)`` has ``n+m`` block columns ending at
  ``A^{n+m-2} B``. ``reading="paper"`` tests the former (``C_a`` has ``m`` blocks, as in (24)),
  ``reading="true"`` the latter (``C_a`` has ``m-1`` blocks).
* (42) ``[B, AB, ..., A^{n+m-1} B]`` over ``[-I, 0, ...]`` is the true matrix of ``(A_tv, B_tv)``.
* (52)-(54) use :math:`C_a^- = [A^n B, \\dots, A^{n+m-2} B]` (empty for ``m = 1``).

Run ``python -m proofs_check.theorems --samples 500`` for the audit table.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ._samples import default_samples
from .controllability import balanced_pair, det_margin, det_tolerance, pbh_margin, pbh_tolerance

IDENTITY_RTOL = 1e-9   # relative residual allowed for identities / inequalities (powers of A)


def controllability_blocks(A, B, start: int, stop: int) -> np.ndarray:
    """:math:`[A^{start} B, \\dots, A^{stop-1} B]` (``n x 0`` if empty)."""
    blocks, P = [], np.linalg.matrix_power(A, start) @ B
    for _ in range(start, stop):
        blocks.append(P)
        P = A @ P
    return np.hstack(blocks) if blocks else np.zeros((A.shape[0], 0))


def augmented_position(A, B):
    """:math:`A_{tp} = [[A, B], [0, 0]]`, :math:`B_{tp} = [0; I]`, Eq. (20)."""
    n, m = B.shape
    return (np.block([[A, B], [np.zeros((m, n + m))]]), np.vstack([np.zeros((n, m)), np.eye(m)]))


def augmented_velocity(A, B):
    """:math:`A_{tv} = [[A, 0], [0, 0]]`, :math:`B_{tv} = [B; -I]`, Eq. (38)."""
    n, m = B.shape
    return (np.block([[A, np.zeros((n, m))], [np.zeros((m, n + m))]]), np.vstack([B, -np.eye(m)]))


def _rel_min_eig(L, R) -> float:
    scale = max(np.linalg.norm(L, 2), np.linalg.norm(R, 2), 1e-300)
    Dlt = L - R
    return float(np.linalg.eigvalsh(0.5 * (Dlt + Dlt.T))[0] / scale)


def _rel_identity(L, R) -> float:
    scale = max(float(np.linalg.norm(L, 2)), float(np.linalg.norm(R, 2)), 1e-300)
    return -float(np.linalg.norm(L - R, 2) / scale)


def _gram(Cm):
    return Cm @ Cm.T


def _position_matrix(A, B, reading):
    """(22): ``[[0, C_p, C_a], [I, 0, 0]]`` and its ``C_p``, ``C_a``."""
    n, m = B.shape
    Cp = controllability_blocks(A, B, 0, n)                                   # Eq. (23)
    Ca = controllability_blocks(A, B, n, n + m if reading == "paper" else n + m - 1)  # Eq. (24)
    top = np.hstack([np.zeros((n, m)), Cp, Ca])
    bottom = np.hstack([np.eye(m), np.zeros((m, Cp.shape[1] + Ca.shape[1]))])
    return np.vstack([top, bottom]), Cp, Ca


def balanced_pbh(A, B) -> tuple[float, float]:
    """``(margin, tolerance)`` of the PBH test on the power-of-two balanced pair (independent of
    the units of the states and inputs; see :func:`~proofs_check.controllability.balanced_pair`)."""
    Ab, Bb, _, _ = balanced_pair(A, B)
    return pbh_margin(Ab, Bb)[0], pbh_tolerance(Ab, Bb)


def _balanced_det(A) -> tuple[float, float]:
    Ab = balanced_pair(A, np.zeros((np.shape(A)[0], 0)))[0]
    return det_margin(Ab), det_tolerance(Ab)


def theorem3_conclusion(A, B) -> float:
    """Balanced PBH margin of :math:`(A_{tp}, B_{tp})` (Theorem 3's conclusion)."""
    return balanced_pbh(*augmented_position(A, B))[0]


def theorem4_conclusion(A, B) -> float:
    """Balanced PBH margin of :math:`(A_{tv}, B_{tv})` (Theorem 4's conclusion)."""
    return balanced_pbh(*augmented_velocity(A, B))[0]


def eq25_identity(A, B, reading="true") -> float:
    """:math:`CC^T = \\mathrm{blkdiag}(C_pC_p^T + C_aC_a^T, I_m)`, Eq. (25)."""
    C, Cp, Ca = _position_matrix(A, B, reading)
    return _rel_identity(_gram(C), _blkdiag(_gram(Cp) + _gram(Ca), np.eye(B.shape[1])))


def ineq26(A, B, reading="true") -> float:
    """:math:`CC^T - \\mathrm{blkdiag}(C_pC_p^T, I_m) \\ge 0`, first inequality of Eq. (26)."""
    C, Cp, _ = _position_matrix(A, B, reading)
    return _rel_min_eig(_gram(C), _blkdiag(_gram(Cp), np.eye(B.shape[1])))


def ineq26_strict(A, B, reading="true") -> float:
    """:math:`\\mathrm{blkdiag}(C_pC_p^T, I_m) > 0`, second inequality of Eq. (26)."""
    _, Cp, _ = _position_matrix(A, B, reading)
    Pm = _blkdiag(_gram(Cp), np.eye(B.shape[1]))
    return _rel_min_eig(Pm, np.zeros_like(Pm))


def _velocity_parts(A, B):
    n, m = B.shape
    Cp = controllability_blocks(A, B, 0, n)              # Eq. (43)
    Ca = controllability_blocks(A, B, n, n + m)          # Eq. (44)
    Ca_minus = controllability_blocks(A, B, n, n + m - 1)  # definition before (53)
    C = np.vstack([np.hstack([Cp, Ca]), np.hstack([-np.eye(m), np.zeros((m, n * m + m * m - m))])])
    return C, Cp, Ca, Ca_minus                           # Eq. (42)/(45)


def eq47_identity(A, B) -> float:
    """:math:`CC^T = [[C_pC_p^T + C_aC_a^T, -B], [-B^T, I]]`, Eqs. (46)-(47)."""
    C, Cp, Ca, _ = _velocity_parts(A, B)
    m = B.shape[1]
    rhs = np.block([[_gram(Cp) + _gram(Ca), -B], [-B.T, np.eye(m)]])
    return _rel_identity(_gram(C), rhs)


def schur_48(A, B) -> float:
    """Schur step: :math:`\\lambda_{\\min}(CC^T) > 0 \\iff \\lambda_{\\min}((48)) > 0`.

    Returns ``min(sign agreement)``: ``+|.|`` if both strictly positive or both not, else ``-|.|``.
    """
    C, Cp, Ca, _ = _velocity_parts(A, B)
    l47 = _rel_min_eig(_gram(C), np.zeros((C.shape[0],) * 2))
    l48 = _rel_min_eig(_gram(Cp) + _gram(Ca) - B @ B.T, np.zeros((A.shape[0],) * 2))  # Eq. (48)
    agree = (l47 > IDENTITY_RTOL) == (l48 > IDENTITY_RTOL)
    return min(abs(l47), abs(l48)) * (1.0 if agree else -1.0)


def eq50_identity(A, B) -> float:
    """:math:`C_p\\,\\mathrm{blkdiag}(I_m, 0)\\,C_p^T = BB^T`, Eq. (50)."""
    _, Cp, _, _ = _velocity_parts(A, B)
    m = B.shape[1]
    Sel = np.zeros((Cp.shape[1],) * 2)
    Sel[:m, :m] = np.eye(m)
    return _rel_identity(Cp @ Sel @ Cp.T, B @ B.T)


def step_51_52(A, B) -> float:
    """:math:`\\sum_{k=1}^{n+m-1} A^kBB^TA^{kT} = A(\\sum_{k=0}^{n+m-2} A^kBB^TA^{kT})A^T`, (51)->(52)."""
    n, m = B.shape
    L = _gram(controllability_blocks(A, B, 1, n + m))            # Eq. (51), second line
    R = A @ _gram(controllability_blocks(A, B, 0, n + m - 1)) @ A.T  # Eq. (52)
    return _rel_identity(L, R)


def ineq54(A, B) -> float:
    """:math:`A(C_pC_p^T + C_a^-C_a^{-T})A^T \\ge C_pC_p^T`, first inequality of Eq. (54)."""
    _, Cp, _, Cam = _velocity_parts(A, B)
    return _rel_min_eig(A @ (_gram(Cp) + _gram(Cam)) @ A.T, _gram(Cp))


def eq54_conclusion(A, B) -> float:
    """:math:`A(C_pC_p^T + C_a^-C_a^{-T})A^T > 0`: what the proof actually needs from (54)."""
    _, Cp, _, Cam = _velocity_parts(A, B)
    W = A @ (_gram(Cp) + _gram(Cam)) @ A.T
    return _rel_min_eig(W, np.zeros_like(W))


def _blkdiag(X, Y):
    return np.block([[X, np.zeros((X.shape[0], Y.shape[1]))], [np.zeros((Y.shape[0], X.shape[1])), Y]])


@dataclass(frozen=True)
class Statement:
    """One claim of the paper: ``kind`` is ``identity``/``inequality`` (holds if margin >= -tol),
    ``strict`` (holds if margin > tol) or ``vanishes`` (holds if margin <= tol)."""

    name: str
    reference: str
    claim: Callable[[np.ndarray, np.ndarray], float]
    kind: str
    hypothesis: str   # "none" | "controllable" | "controllable+det" | "singular"
    tolerance: Callable[[np.ndarray, np.ndarray], float]


def _const(_A, _B):
    return IDENTITY_RTOL


def _roundoff(A, B):
    """Strict positivity of a computed Gram matrix: error of its lambda_min is a few
    (n+m) eps relative to its norm (backward-stable products and eigvalsh)."""
    return 100 * (A.shape[0] + B.shape[1]) * float(np.finfo(float).eps)


STATEMENTS = (
    Statement("theorem3", "Theorem 3: (A,B) ctrb => (A_tp,B_tp) ctrb", theorem3_conclusion,
              "strict", "controllable", lambda A, B: balanced_pbh(*augmented_position(A, B))[1]),
    Statement("theorem4", "Theorem 4: (A,B) ctrb, det A != 0 => (A_tv,B_tv) ctrb",
              theorem4_conclusion, "strict", "controllable+det",
              lambda A, B: balanced_pbh(*augmented_velocity(A, B))[1]),
    Statement("theorem4.det-needed", "Remark 3: det A = 0 => (A_tv,B_tv) not ctrb",
              theorem4_conclusion, "vanishes", "singular",
              lambda A, B: balanced_pbh(*augmented_velocity(A, B))[1]),
    Statement("eq25.true", "(25) with the true (n+m)-block C", eq25_identity, "identity", "none",
              _const),
    Statement("eq25.paper", "(25) with (22) as printed (n+m+1 blocks)",
              lambda A, B: eq25_identity(A, B, "paper"), "identity", "none", _const),
    Statement("ineq26.true", "(26) CC^T >= blkdiag(CpCp^T, I)", ineq26, "inequality", "none",
              _const),
    Statement("ineq26.paper", "(26) with (22) as printed", lambda A, B: ineq26(A, B, "paper"),
              "inequality", "none", _const),
    Statement("ineq26.strict", "(26) blkdiag(CpCp^T, I) > 0", ineq26_strict, "strict",
              "controllable", _roundoff),
    Statement("eq47", "(46)-(47) CC^T block form", eq47_identity, "identity", "none", _const),
    Statement("schur48", "(47) > 0 <=> (48) > 0 (Schur)", schur_48, "inequality", "none",
              _const),
    Statement("eq50", "(50) Cp blkdiag(I,0) Cp^T = BB^T", eq50_identity, "identity", "none",
              _const),
    Statement("step51-52", "(51) -> (52) factor A ... A^T", step_51_52, "identity", "none",
              _const),
    Statement("ineq54", "(54) A(CpCp^T + Ca-Ca-^T)A^T >= CpCp^T", ineq54, "inequality",
              "controllable+det", _const),
    Statement("eq54.conclusion", "(54) A(CpCp^T + Ca-Ca-^T)A^T > 0", eq54_conclusion, "strict",
              "controllable+det", _roundoff),
)


def _hypothesis(kind: str, A, B) -> bool:
    margin, tol = balanced_pbh(A, B)
    ctrb = margin > tol
    dm, dt = _balanced_det(A)
    return {"none": True, "controllable": ctrb, "controllable+det": ctrb and dm > dt,
            "singular": ctrb and dm <= dt}[kind]


def evaluate(statement: Statement, A, B) -> str | None:
    """``"holds"``, ``"fails"``, ``"inconclusive"`` or ``None`` (hypothesis not met) on ``(A, B)``."""
    A, B = np.atleast_2d(np.asarray(A, float)), np.asarray(B, float).reshape(len(A), -1)
    if not _hypothesis(statement.hypothesis, A, B):
        return None
    margin, tol = statement.claim(A, B), statement.tolerance(A, B)
    if statement.kind in ("identity", "inequality"):
        return "holds" if margin >= -tol else "fails"
    if statement.kind == "vanishes":
        return "holds" if margin <= tol else "fails"
    return "holds" if margin > tol else ("fails" if margin < -tol else "inconclusive")


def _audit_one(st: Statement, samples) -> dict:
    counts = {"holds": 0, "fails": 0, "inconclusive": 0, "not-applicable": 0}
    example = None
    for A, B in samples:
        outcome = evaluate(st, A, B)
        counts[outcome or "not-applicable"] += 1
        if outcome == "fails" and example is None:
            example = {"A": np.asarray(A).tolist(), "B": np.asarray(B).tolist(),
                       "margin": st.claim(np.asarray(A, float), np.asarray(B, float))}
    applicable = counts["holds"] + counts["fails"] + counts["inconclusive"]
    if example is not None:
        verdict = f"fails: counterexample A={example['A']}, B={example['B']}, " \
                  f"min eig = {example['margin']:.3g}"
    else:
        verdict = f"holds on all {counts['holds']} decided samples"
    return {"statement": st.name, "reference": st.reference, "samples": len(samples),
            "applicable": applicable, **counts, "verdict": verdict, "counterexample": example}


def audit(samples) -> list[dict]:
    """Run every statement of :data:`STATEMENTS` over ``samples`` (iterable of ``(A, B)``)."""
    samples = [(np.atleast_2d(np.asarray(A, float)), np.asarray(B, float)) for A, B in samples]
    return [_audit_one(st, samples) for st in STATEMENTS]


def symbolic_n2_m1() -> dict:
    """Symbolic determinants for a general plant with ``n = 2``, ``m = 1`` (sympy).

    Returns the expressions (in the entries ``a11..a22, b1, b2``) and the simplified identities
    ``det C_tp - det C_p`` (true 3-block reading of (22)), ``det C_tv + det(A) det C_p`` ((42) is
    square: 3 block columns) and ``det((54) difference) + tr(A)^2 det(C_p)^2``; each is 0.
    For ``n = 2, m = 1``, :math:`C_a^-` is empty and the (54) difference is
    :math:`(A^2B)(A^2B)^T - BB^T`, a difference of two rank-one matrices.
    """
    import sympy as sp

    a11, a12, a21, a22, b1, b2 = sp.symbols("a11 a12 a21 a22 b1 b2", real=True)
    A = sp.Matrix([[a11, a12], [a21, a22]])
    B = sp.Matrix([b1, b2])
    Cp = B.row_join(A * B)                                               # Eq. (23)/(43)
    C_tp = sp.Matrix.vstack(sp.Matrix([[0, b1, (A * B)[0]], [0, b2, (A * B)[1]]]),
                            sp.Matrix([[1, 0, 0]]))                       # Eq. (22), true reading
    C_tv = sp.Matrix.vstack(B.row_join(A * B).row_join(A * A * B), sp.Matrix([[-1, 0, 0]]))  # (42)
    diff54 = (A * Cp * Cp.T * A.T) - Cp * Cp.T                             # Eq. (54), m = 1
    det_cp, det_a = sp.expand(Cp.det()), sp.expand(A.det())
    return {"det_C_p": det_cp, "det_C_tp": sp.expand(C_tp.det()),
            "det_C_tv": sp.expand(C_tv.det()), "det_A": det_a,
            "det_C_tp_minus_det_C_p": sp.simplify(C_tp.det() - det_cp),
            "det_C_tv_plus_detA_det_C_p": sp.simplify(C_tv.det() + det_a * det_cp),
            "det_diff54": sp.factor(diff54.det()),
            "det_diff54_plus_trA2_detCp2": sp.simplify(diff54.det() + A.trace() ** 2 * det_cp ** 2)}


def counterexample_54():
    """Exact counterexample to the first inequality of (54): unit mass, spring and damper.

    :math:`A = [[0, 1], [-1, -1]]`, :math:`B = [0; 1]` (``m d'' + c d' + k d = u`` with
    ``m = c = k = 1``): controllable, ``det A = 1``, yet
    :math:`A C_pC_p^TA^T - C_pC_p^T = \\mathrm{diag}(1, -1)`. Returns ``(A, B, difference)`` as
    ``fractions.Fraction`` nested lists, computed in exact arithmetic.
    """
    from fractions import Fraction as Fr

    def mul(X, Y):
        return [[sum(X[i][k] * Y[k][j] for k in range(len(Y))) for j in range(len(Y[0]))]
                for i in range(len(X))]

    def tr(X):
        return [list(r) for r in zip(*X, strict=True)]

    A = [[Fr(0), Fr(1)], [Fr(-1), Fr(-1)]]
    B = [[Fr(0)], [Fr(1)]]
    AB = mul(A, B)
    Cp = [[B[i][0], AB[i][0]] for i in range(2)]
    G = mul(Cp, tr(Cp))
    lhs = mul(mul(A, G), tr(A))
    return A, B, [[lhs[i][j] - G[i][j] for j in range(2)] for i in range(2)]


def main(argv: list[str] | None = None) -> int:
    """Print the audit table (``python -m proofs_check.theorems --samples 500``)."""
    parser = argparse.ArgumentParser(description="Audit the paper's Theorems 3 and 4 and (22)-(54)")
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rows = audit(default_samples(args.samples, args.seed))
    print(f"{'statement':20s} {'applic.':>7s} {'holds':>6s} {'fails':>6s} {'incon.':>6s}  verdict")
    for r in rows:
        verdict = r["verdict"] if len(r["verdict"]) < 110 else r["verdict"][:107] + "..."
        print(f"{r['statement']:20s} {r['applicable']:7d} {r['holds']:6d} {r['fails']:6d} "
              f"{r['inconclusive']:6d}  {verdict}")
    _print_symbolic()
    return 0


def _print_symbolic() -> None:
    try:
        sym = symbolic_n2_m1()
    except ImportError:  # pragma: no cover - sympy is optional
        print("sympy not installed: symbolic n=2, m=1 check skipped")
        return
    print("symbolic n=2, m=1:")
    for key in ("det_C_tp_minus_det_C_p", "det_C_tv_plus_detA_det_C_p", "det_diff54",
                "det_diff54_plus_trA2_detCp2"):
        print(f"  {key} = {sym[key]}")
    A, B, diff = counterexample_54()
    print(f"  (54) counterexample A={[[str(x) for x in r] for r in A]}, B={[str(r[0]) for r in B]}:"
          f" A CpCp^T A^T - CpCp^T = {[[str(x) for x in r] for r in diff]}")


if __name__ == "__main__":
    raise SystemExit(main())
