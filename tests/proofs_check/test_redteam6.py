"""Red team, sixth pass: the stored infeasible result (proofs_check/infeasible_result.py and
infeasibility.py) and what ``lmifb verify`` prints about it.

Equation numbers refer to the paper in ``../shared/paper/``. A genuine proved-infeasible results.json
is made with the CLI (the exact pendulum of tests/lmifb/cli/_cli_helpers.py, alpha = 10, r = 10.5,
exit 1) and then edited. The truth of every claim is established here without lmifb or proofs_check:
a feasible design by an explicit (X, M) whose LMI blocks (14)-(15) are checked negative definite in
exact rational arithmetic (pivots of a Cholesky factorization of -L in Fractions), or by a cvxpy point
checked with numpy eigenvalues far from the margin.

Refuted attacks are ordinary tests. The holes this pass found (the sections headed HOLE below) were
strict xfails and are closed: regions are bound by exact comparison of their literals
(``infeasible_result.same_number``; also the design file's binding in ``scope``), a -0.0 alpha no
longer implies stability (``infeasibility._surely_nonnegative``), the advice names no bracket value
the checker did not bind (``reports/infeasible._bracket_advice``), a region number binary64 cannot hold
is a format error (``infeasible_result._check_regions``), and ``lmifb-verify`` refuses a region whose
two integer bounds are one double with a true message (``lmifb/design_file.py``).
"""

from __future__ import annotations

import copy
import itertools
import json
import warnings
from fractions import Fraction
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest
import scipy.linalg
from _cli_helpers import exact_pendulum, example, run_cli, write_design

from proofs_check import Verdict
from proofs_check.infeasible_result import verify_infeasible
from proofs_check.scope import canonical_sha256

T53 = 2 ** 53
REGION = {"alpha": 10, "radius": 10.5}


# ------------------------------------------------------------------ the genuine document
@pytest.fixture(scope="module")
def genuine(tmp_path_factory) -> tuple[dict, dict, Path]:
    """(results.json, design, design path) of the exact pendulum at alpha = 10, r = 10.5 (exit 1)."""
    tmp = tmp_path_factory.mktemp("rt6-infeasible")
    design = exact_pendulum(region=dict(REGION))
    path = write_design(tmp, design)
    res = run_cli([path, "--out", tmp / "out", "--no-pdf", "--no-html", "--no-simulate"])
    assert res.code == 1, res.err
    return json.loads((tmp / "out" / "results.json").read_text()), design, path


def _verify_cli(doc: dict, tmp: Path, design: dict | None = None, text: str | None = None):
    """``lmifb verify results.json [--design design.json]`` in-process: the Outcome."""
    path = tmp / "results.json"
    path.write_text(text if text is not None else json.dumps(doc))
    argv = ["verify", path]
    if design is not None:
        argv += ["--design", write_design(tmp, design, "the-design.json")]
    return run_cli(argv, verify=False)


# ------------------------------------------------------------------ exact linear algebra (independent)
def _fr(a) -> list[list[Fraction]]:
    return [[x if isinstance(x, Fraction) else Fraction(x) for x in row] for row in a]


def _mul(a, b):
    return [[sum((a[i][k] * b[k][j] for k in range(len(b))), Fraction(0)) for j in range(len(b[0]))]
            for i in range(len(a))]


def _tr(a):
    return [list(r) for r in zip(*a, strict=True)]


def _add(a, b, s=Fraction(1)):
    return [[x + s * y for x, y in zip(ra, rb, strict=True)] for ra, rb in zip(a, b, strict=True)]


def _scale(a, s):
    return [[s * x for x in row] for row in a]


def _negative_definite(L) -> bool:
    """-L = R^T R (Cholesky without pivoting) has only positive pivots: exact Sylvester test."""
    A = [[-x for x in row] for row in L]
    n = len(A)
    for i in range(n):
        if A[i][i] <= 0:
            return False
        for r in range(i + 1, n):
            f = A[r][i] / A[i][i]
            A[r] = [a - f * b for a, b in zip(A[r], A[i], strict=True)]
    return True


def _aug_position(A, B):
    """(A_tp, B_tp) of Eqs. (19)-(20), written out again: [[A, B], [0, 0]], [0; I]."""
    n, m = len(A), len(B[0])
    At = [list(A[i]) + list(B[i]) for i in range(n)] + [[Fraction(0)] * (n + m) for _ in range(m)]
    Bt = [[Fraction(0)] * m for _ in range(n)] + [[Fraction(int(i == j)) for j in range(m)] for i in range(m)]
    return _fr(At), _fr(Bt)


def _region_lmis_hold(At, Bt, X, M, alpha=None, radius=None) -> bool:
    """X > 0, (14) He(W) + 2 alpha X < 0 and (15) [[-r X, W], [W^T, -r X]] < 0, W = A X - B M, exactly."""
    W = _add(_mul(At, X), _mul(Bt, M), Fraction(-1))
    ok = _negative_definite(_scale(X, Fraction(-1)))
    if alpha is not None:
        ok = ok and _negative_definite(_add(_add(W, _tr(W)), _scale(X, 2 * alpha)))
    if radius is not None:
        n = len(X)
        big = [[Fraction(0)] * (2 * n) for _ in range(2 * n)]
        for i in range(n):
            for j in range(n):
                big[i][j] = big[n + i][n + j] = -radius * X[i][j]
                big[i][n + j] = W[i][j]
                big[n + j][i] = W[i][j]
        ok = ok and _negative_definite(big)
    return ok


def _point_from_eigenvectors(At, Bt, V, lam):
    """For A_cl = V diag(lam) V^-1 with A_tp - A_cl = B_tp K: (X, M) = (V V^T, K X), K read off exactly."""
    n = len(V)
    # V^-1 by Gauss-Jordan in Fractions
    aug = [list(V[i]) + [Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    for c in range(n):
        p = next(r for r in range(c, n) if aug[r][c] != 0)
        aug[c], aug[p] = aug[p], aug[c]
        aug[c] = [x / aug[c][c] for x in aug[c]]
        for r in range(n):
            if r != c and aug[r][c] != 0:
                aug[r] = [a - aug[r][c] * b for a, b in zip(aug[r], aug[c], strict=True)]
    Vinv = [row[n:] for row in aug]
    Acl = _mul(_mul(V, [[lam[i] if i == j else Fraction(0) for j in range(n)] for i in range(n)]), Vinv)
    BK = _add(At, Acl, Fraction(-1))
    m = len(Bt[0])
    assert all(x == 0 for row in BK[:n - m] for x in row)            # only the input rows differ
    K = BK[n - m:]                                                     # B_tp = [0; I]
    X = _mul(V, _tr(V))
    return X, _mul(K, X)


# ------------------------------------------------------------------ the forged document
def _one_vertex_design(region: dict, A=((0, 1), (-20, 0)), B=((0,), (36,))) -> dict:
    design = exact_pendulum(region=region)
    design["plant"] = {"A": [list(r) for r in A], "B": [list(r) for r in B], "positions": 1,
                       "names": {"states": ["phi", "dphi"], "inputs": ["tau"]}}
    return design


def _forged(base: dict, design: dict, vertex: dict, design_region: dict, cert_region: dict,
            blocks: list[dict], families: list[str]) -> dict:
    """``base`` with one plant vertex, the design region, and the dual certificate ``blocks``."""
    doc = copy.deepcopy(base)
    v = {"A": vertex["A"], "B": vertex["B"], "H": [[], []], "C": [], "D": [], "G": []}
    doc["plant"]["vertices"] = [v]
    doc["plant"].pop("parametric", None)
    doc["design"]["region"] = {"alpha": None, "radius": None, "theta_deg": None, **design_region}
    doc["design"]["source_sha256"] = canonical_sha256(design)
    n = len(vertex["A"]) + len(vertex["B"][0])
    doc["infeasibility"]["dual_certificate"] = {
        "schema": "lmifb/infeasibility/v1", "feedback": "position", "objective": "min-gain",
        "region": {"alpha": None, "radius": None, "theta_deg": None, **cert_region},
        "plant": {"vertices": [{"A": vertex["A"], "B": vertex["B"]}]},
        "certificate": {"schema": "lmifb/infeasibility/v1", "families": families, "vertices": [1],
                        "Z0": np.zeros((n, n)).tolist(), "blocks": blocks}}
    doc["diagnosis"] = {"schema": "lmifb/diagnosis/v1", "families": families, "n_vertices": 1,
                        "probes": [], "brackets": []}
    doc.pop("certificate", None)
    return doc


# ==================================================================================================
# HOLE 1: the certificate's region is bound to the design's by float(), which folds the integers
# 2^53 and 2^53 + 1; the certificate is then proved at its own exact integer radius 2^53, a smaller disk.
#
# Design: pendulum b = 36 (one vertex), position feedback, alpha = 2^53, r = 2^53 + 1 (JSON integers):
# the region is the sliver -(2^53 + 1) < Re s < -2^53 -- feasible. Certificate: alpha = r = 2^53,
# Z_alpha = I, Z_radius = [[I, -I], [-I, I]], Z0 = 0 (Y = Z_a - Z_r12^T... = 0, P = 2 alpha I - 2 r I = 0):
# a genuine proof that Re s < -2^53 and |s| < 2^53 have no common point, for ANY plant.

BIG_VERTEX = {"A": [[0.0, 1.0], [-20.0, 0.0]], "B": [[0.0], [36.0]]}


def _sliver_doc(base: dict) -> tuple[dict, dict]:
    region = {"alpha": T53, "radius": T53 + 1}
    design = _one_vertex_design(region)
    I3 = np.eye(3)
    blocks = [{"family": "alpha", "vertex": 1, "Z": I3.tolist()},
              {"family": "radius", "vertex": 1, "Z": np.block([[I3, -I3], [-I3, I3]]).tolist()}]
    doc = _forged(base, design, BIG_VERTEX, region, {"alpha": T53, "radius": T53}, blocks, ["alpha", "radius"])
    return doc, design


def test_premise_the_sliver_design_is_feasible_exactly():
    """Poles -(2^53 + k/4), k = 1, 2, 3: eigenvectors [1, l, (20 + l^2)/36] of A_tp - B_tp K; X = V V^T
    and M = K X satisfy (14) at alpha = 2^53 and (15) at r = 2^53 + 1, decided in Fractions."""
    At, Bt = _aug_position(_fr(BIG_VERTEX["A"]), _fr(BIG_VERTEX["B"]))
    lam = [-(Fraction(T53) + Fraction(k, 4)) for k in (1, 2, 3)]
    V = _tr([[Fraction(1), l, (20 + l * l) / 36] for l in lam])
    X, M = _point_from_eigenvectors(At, Bt, V, lam)
    assert _region_lmis_hold(At, Bt, X, M, alpha=Fraction(T53), radius=Fraction(T53 + 1))
    # and the certificate's problem is really infeasible: the same point fails at r = 2^53
    assert not _region_lmis_hold(At, Bt, X, M, alpha=Fraction(T53), radius=Fraction(T53))


def test_premise_the_sliver_certificate_is_genuine_for_the_region_it_names(genuine):
    """Bound to a document whose design region is its own (alpha = r = 2^53), the certificate is proved:
    what the hole turns on is only the binding."""
    doc, _ = _sliver_doc(genuine[0])
    doc["design"]["region"]["radius"] = T53
    assert verify_infeasible(doc).verdict is Verdict.NOT_CERTIFIED


def test_a_certificate_for_a_smaller_integer_radius_does_not_prove_the_design(genuine, tmp_path):
    doc, _ = _sliver_doc(genuine[0])
    verdict = verify_infeasible(doc).verdict                           # the Python API, no design file
    res = _verify_cli(doc, tmp_path)                                   # lmifb verify results.json
    assert verdict is Verdict.INCONCLUSIVE and res.code == 3 and "INFEASIBLE — proved" not in res.out, res.out


def test_the_design_file_binding_does_not_admit_the_smaller_radius(genuine, tmp_path):
    doc, design = _sliver_doc(genuine[0])
    cert = verify_infeasible(doc, design)
    assert cert.verdict is Verdict.INCONCLUSIVE, cert.scope


def test_lmifb_verify_does_not_call_the_sliver_region_empty(tmp_path):
    res = run_cli([write_design(tmp_path, _one_vertex_design({"alpha": T53, "radius": T53 + 1})),
                   "--out", tmp_path / "out", "--no-pdf", "--no-html", "--no-simulate"])
    assert "INFEASIBLE — proved" not in res.out                  # (whatever it decides, never this)
    assert "empty region" not in res.err, res.err


# ==================================================================================================
# HOLE 2: "stability" (He W < 0) is taken as imposed when float(alpha) >= 0, but a design alpha of
# -1e-400 (decimal text, read as -0.0) imposes only He W + 2 alpha X < 0 with alpha < 0, which a
# marginal mode at 0 satisfies. Plant d' = v, v' = -v, B = 0 (position feedback).

TINY_TEXT = "-1e-400"
MARGINAL_VERTEX = {"A": [[0.0, 1.0], [0.0, -1.0]], "B": [[0.0], [0.0]]}


def _marginal_doc(base: dict) -> tuple[str, str]:
    region = json.loads(f'{{"alpha": {TINY_TEXT}}}')
    assert region["alpha"] == 0.0                                  # binary64 reads it as -0.0
    design = _one_vertex_design(region, A=((0, 1), (0, -1)), B=((0,), (0,)))
    w = np.array([1.0, 1.0, 0.0])            # w^T A_tp = 0 and w^T B_tp = 0: the mode at 0
    blocks = [{"family": "stability", "vertex": 1, "Z": np.outer(w, w).tolist()}]
    doc = _forged(base, design, MARGINAL_VERTEX, region, dict(region), blocks, ["stability"])
    spell = f'"alpha": {TINY_TEXT}'
    return json.dumps(doc).replace('"alpha": -0.0', spell), json.dumps(design).replace('"alpha": -0.0', spell)


def test_premise_the_marginal_design_is_feasible_at_the_decimal_alpha():
    """A_cl = A_tp - B_tp [0 0 1] has eigenvalues 0, -1, -1 with eigenvectors V; X = V V^T gives
    He(A_cl X) + 2 alpha X = V diag(2 alpha, 2 alpha - 2, 2 alpha - 2) V^T < 0 for alpha = -10^-400."""
    At, Bt = _aug_position(_fr(MARGINAL_VERTEX["A"]), _fr(MARGINAL_VERTEX["B"]))
    V = _fr([[1, 1, 0], [0, -1, 0], [0, 0, 1]])
    X, M = _point_from_eigenvectors(At, Bt, V, [Fraction(0), Fraction(-1), Fraction(-1)])
    assert _region_lmis_hold(At, Bt, X, M, alpha=Fraction(-1, 10 ** 400))
    assert not _region_lmis_hold(At, Bt, X, M, alpha=Fraction(0))     # stability itself: infeasible


def test_a_stability_certificate_is_not_admitted_for_a_negative_decimal_alpha(genuine, tmp_path):
    doc_text, design_text = _marginal_doc(genuine[0])
    (tmp_path / "d.json").write_text(design_text)
    res = run_cli(["verify", _write(tmp_path, doc_text), "--design", tmp_path / "d.json"], verify=False)
    assert res.code != 1 and "INFEASIBLE — proved" not in res.out, res.out


def _write(tmp: Path, text: str) -> Path:
    path = tmp / "results.json"
    path.write_text(text)
    return path


def test_a_stability_certificate_is_refused_for_a_negative_alpha_that_binary64_holds(genuine, tmp_path):
    """Refuted: alpha = -1e-300 (a negative binary64 number) does not admit the stability block."""
    doc_text, design_text = _marginal_doc(genuine[0])
    doc_text, design_text = (t.replace(TINY_TEXT, "-1e-300") for t in (doc_text, design_text))
    (tmp_path / "d.json").write_text(design_text)
    res = run_cli(["verify", _write(tmp_path, doc_text), "--design", tmp_path / "d.json"], verify=False)
    assert res.code != 1 and "INFEASIBLE — proved" not in res.out, res.out


# ==================================================================================================
# HOLE 3: the advice line of a bisection says "(infeasible at X)" for a value proofs_check did not bind
# to any proof (diagnosis.bracket fails); alpha = 3 with r = 10.5 is feasible.

def _feasible_numerically(alpha: float, radius: float) -> bool:
    """cvxpy + Clarabel on (14)-(15) at both pendulum vertices (b = 36, 44), position feedback; the point
    is accepted only with every block's largest eigenvalue below -1e-6 * ||block||."""
    Xv, Mv, t = cp.Variable((3, 3), symmetric=True), cp.Variable((1, 3)), cp.Variable()
    cons = [Xv >> np.eye(3), cp.norm(Mv, "fro") <= 1e4, t <= 1]
    mats = []
    for b in (36.0, 44.0):
        At = np.array([[0, 1, 0], [-20, 0, b], [0, 0, 0]], dtype=float)
        Bt = np.array([[0.0], [0.0], [1.0]])
        mats.append((At, Bt))
        W = At @ Xv - Bt @ Mv
        cons += [W + W.T + 2 * alpha * Xv << -t * np.eye(3),
                 cp.bmat([[-radius * Xv, W], [W.T, -radius * Xv]]) << -t * np.eye(6)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cp.Problem(cp.Maximize(t), cons).solve(solver=cp.CLARABEL)
    if Xv.value is None:
        return False
    X, M = 0.5 * (Xv.value + Xv.value.T), Mv.value
    ok = np.linalg.eigvalsh(X).min() > 1e-6
    for At, Bt in mats:
        W = At @ X - Bt @ M
        for L in (W + W.T + 2 * alpha * X, np.block([[-radius * X, W], [W.T, -radius * X]])):
            ok = ok and np.linalg.eigvalsh(L).max() < -1e-6 * np.linalg.norm(L, 2)
    return bool(ok)


def _bracket_forged(base: dict) -> dict:
    doc = copy.deepcopy(base)
    b = doc["diagnosis"]["brackets"][0]
    assert b["parameter"] == "alpha"
    b["feasible_value"], b["infeasible_value"] = 2.5, 3.0
    return doc


def test_premise_alpha_3_with_the_disk_is_feasible():
    assert _feasible_numerically(3.0, 10.5)
    assert not _feasible_numerically(10.0, 10.5)     # and the solver test can say no


def test_premise_the_forged_bracket_is_not_bound(genuine, tmp_path):
    res = _verify_cli(_bracket_forged(genuine[0]), tmp_path, genuine[1])
    assert res.code == 1                              # the design itself is still proved infeasible
    assert "diagnosis.bracket:alpha fail" in res.out  # the forged values are refused, and said so


def test_the_advice_does_not_call_an_unbound_end_infeasible(genuine, tmp_path):
    from proofs_check.infeasible_result import verify_infeasible as vi
    doc = _bracket_forged(genuine[0])
    assert "diagnosis.bracket:alpha" in {c.id for c in vi(doc, genuine[1]).checks if c.status.value == "fail"}
    res = _verify_cli(doc, tmp_path, genuine[1])
    assert not any("infeasible at 3" in ln for ln in res.out.splitlines()), res.out
    assert "no advice on alpha" in res.out


# ==================================================================================================
# HOLE 4: an integer region parameter too large for binary64 is an internal error, not a format error

@pytest.mark.parametrize("where", ["design", "certificate", "probe"])
def test_a_huge_integer_region_parameter_is_a_format_error(genuine, tmp_path, where):
    doc = copy.deepcopy(genuine[0])
    region = {"design": doc["design"], "certificate": doc["infeasibility"]["dual_certificate"],
              "probe": doc["diagnosis"]["probes"][0]}[where]["region"]
    region["radius"] = 10 ** 400
    res = _verify_cli(doc, tmp_path)
    assert "INFEASIBLE — proved" not in res.out
    assert res.code == 2 and "internal error" not in res.err, res.err


# ==================================================================================================
# refuted: drop a vertex, duplicate a vertex, change the feedback kind, an easier cert region (decimal)

def _both_vertices(doc: dict, vertices: list[dict]) -> dict:
    doc = copy.deepcopy(doc)
    doc["plant"]["vertices"] = copy.deepcopy(vertices)
    doc["infeasibility"]["dual_certificate"]["plant"]["vertices"] = [
        {"A": v["A"], "B": v["B"]} for v in vertices]
    return doc


def test_premise_the_genuine_document_is_proved_with_the_design(genuine):
    assert verify_infeasible(genuine[0], genuine[1]).verdict is Verdict.NOT_CERTIFIED


def test_a_dropped_vertex_is_not_proved_for_the_design(genuine):
    doc = _both_vertices(genuine[0], genuine[0]["plant"]["vertices"][:1])
    for block in doc["infeasibility"]["dual_certificate"]["certificate"]["blocks"]:
        block["vertex"] = 1
    assert verify_infeasible(doc, genuine[1]).verdict is Verdict.INCONCLUSIVE


def test_a_duplicated_vertex_is_not_proved_for_the_design(genuine):
    first = genuine[0]["plant"]["vertices"][0]
    doc = _both_vertices(genuine[0], [first, first])
    assert verify_infeasible(doc, genuine[1]).verdict is Verdict.INCONCLUSIVE


@pytest.mark.parametrize("kind", ["velocity", "state"])
def test_a_changed_feedback_kind_is_not_proved(genuine, kind):
    doc = copy.deepcopy(genuine[0])
    doc["infeasibility"]["dual_certificate"]["feedback"] = kind
    assert verify_infeasible(doc).verdict is Verdict.INCONCLUSIVE
    doc["design"]["feedback"] = kind                 # both: the design file still says position
    assert verify_infeasible(doc, genuine[1]).verdict is Verdict.INCONCLUSIVE


def test_a_larger_decimal_radius_in_the_design_is_not_bound_to_the_certificate(genuine):
    """The decimal 10.500000000000001 is another binary64 number than 10.5: refused by the binding."""
    doc = copy.deepcopy(genuine[0])
    doc["design"]["region"]["radius"] = 10.500000000000002
    assert verify_infeasible(doc).verdict is Verdict.INCONCLUSIVE


# ==================================================================================================
# refuted: a proved MIMO input limit of velocity feedback, against an independent simulation of the
# REALIZED loop (plant from the design's formulas, stored Ac, Bc, Cc, Dc, g(0) = -K1 d(0) as the claim
# states), on a 3 x 3 grid of the physical box and every corner of the initial box.

def _building(m: float, k: float, c: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3] = [-2 * k / m, k / m, 0, -2 * c / m, c / m, 0]
    A[4] = [k / m, -2 * k / m, k / m, c / m, -2 * c / m, c / m]
    A[5] = [0, k / m, -k / m, 0, c / m, -c / m]
    B = np.array([[0, 0], [0, 0], [0, 0], [1 / m, 0], [0, -1 / m], [0, 1 / m]])
    return A, B


def test_a_proved_velocity_mimo_limit_holds_on_the_realized_loop(tmp_path):
    design = example("mimo_building_velocity")
    design["limits"] = {"u_max": [60.0, 60.0], "initial_state": [0.01, 0.01, 0.01, 0, 0, 0]}
    design.pop("simulations", None)
    res = run_cli([write_design(tmp_path, design), "--out", tmp_path / "out", "--no-pdf", "--no-html",
                   "--no-simulate"])
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    proofs = {c["id"]: c for c in doc["certificate"]["checks"] if c["id"].endswith(".proof")}
    assert res.code == 0 and {c["status"] for c in proofs.values()} == {"pass"}
    bounds = [proofs[f"limits.u{i}.proof"]["evidence"]["bound"] for i in (1, 2)]
    ctrl = doc["controller"]
    Ac, Bc, Cc, Dc = (np.array(ctrl[k], dtype=float) for k in ("Ac", "Bc", "Cc", "Dc"))
    K1 = np.array(doc["gain"]["K1"], dtype=float)
    Cm = np.hstack([np.zeros((3, 3)), np.eye(3)])            # the controller measures v
    peak = np.zeros(2)
    dt, steps = 2.5e-4, 2000
    for m in (1.8, 2.0, 2.2):
        for k in (1500.0, 1750.0, 2000.0):
            A, B = _building(m, k)
            Acl = np.block([[A + B @ Dc @ Cm, B @ Cc], [Bc @ Cm, Ac]])
            F = np.hstack([Dc @ Cm, Cc])
            Phi = scipy.linalg.expm(Acl * dt)
            for s in itertools.product((1.0, -1.0), repeat=3):
                d0 = 0.01 * np.array(s)
                x = np.concatenate([d0, np.zeros(3), -K1 @ d0])
                for _ in range(steps):
                    peak = np.maximum(peak, np.abs(F @ x))
                    x = Phi @ x
    assert np.all(peak <= np.array(bounds)) and np.all(peak > 0.2 * np.array(bounds)), (peak, bounds)


# refuted: the same for position feedback with E != 0 (the non-canonical Quanser suspension, whose
# controller measures [d; int w]): with w = 0 and z(0) = K2 S^-1 d(0) (Eq. (33), the claim's set) the
# realized input starts at 0 and its simulated peak stays below the proved bound.

def _suspension(Ms: float, Mus=1.0, ks=900.0, kus=2500.0, bs=7.5, bus=5.0):
    A = np.array([[0, 0, 1, -1], [0, 0, 0, 1], [-ks / Ms, 0, -bs / Ms, bs / Ms],
                  [ks / Mus, -kus / Mus, bs / Mus, -(bs + bus) / Mus]])
    return A, np.array([[0.0], [0.0], [1 / Ms], [-1 / Mus]])


def test_a_proved_position_limit_with_e_nonzero_holds_on_the_realized_loop(tmp_path):
    design = example("quanser_suspension_position")
    design["limits"] = {"u_max": [39.2], "initial_state": [0.002, 0.002, 0, 0]}
    design.pop("simulations", None)
    res = run_cli([write_design(tmp_path, design), "--out", tmp_path / "out", "--no-pdf", "--no-html",
                   "--no-simulate"])
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    proof = next(c for c in doc["certificate"]["checks"] if c["id"] == "limits.u1.proof")
    assert res.code == 0 and proof["status"] == "pass"
    ctrl = doc["controller"]
    assert ctrl["measurement_kind"] == ["position", "position", "exogenous-position"]
    Ac, Bc, Cc, Dc = (np.array(ctrl[k], dtype=float) for k in ("Ac", "Bc", "Cc", "Dc"))
    K2, S = np.array(doc["gain"]["K2"], dtype=float), np.array([[1.0, -1.0], [0.0, 1.0]])
    Cm = np.hstack([np.eye(2), np.zeros((2, 2))])           # d; int w stays 0 with w = 0
    Bd, Dd = Bc[:, :2], Dc[:, :2]
    peak = 0.0
    for Ms in np.linspace(1.455, 2.45, 5):
        A, B = _suspension(Ms)
        Acl = np.block([[A + B @ Dd @ Cm, B @ Cc], [Bd @ Cm, Ac]])
        F = np.hstack([Dd @ Cm, Cc])
        Phi = scipy.linalg.expm(Acl * 2.5e-4)
        for s in itertools.product((1.0, -1.0), repeat=2):
            d0 = 0.002 * np.array(s)
            x = np.concatenate([d0, [0.0, 0.0], K2 @ np.linalg.solve(S, d0)])
            assert abs(float((F @ x)[0])) < 1e-9 * float(np.abs(F).max())      # u(0) = 0
            for _ in range(8000):
                peak = max(peak, abs(float((F @ x)[0])))
                x = Phi @ x
    assert 0.1 * proof["evidence"]["bound"] < peak <= proof["evidence"]["bound"], (peak, proof["evidence"])
