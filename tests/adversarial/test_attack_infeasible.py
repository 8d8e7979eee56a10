"""Attacks on the stored infeasible result (``lmifb/infeasible/v1``) and on ``lmifb verify`` of it.

A genuine infeasible results.json is produced with the CLI (the pendulum of Section V-A, with exact
binary64 data, and alpha = 10 < |s| < r = 10.5, as in tests/lmifb/cli/test_infeasible_outputs.py) and
then edited. The
*truth* of every claim is established here, independently of lmifb and proofs_check: feasible LMIs by
an explicit point (closed form, or cvxpy directly) whose LMI blocks are checked negative definite
with mpmath at 60 digits on the exact binary values; infeasible ones by a Farkas certificate written
out by hand in exact integers.

Attacks that ``proofs_check`` refuses are regression tests (they pass). Attacks that succeed are
``xfail(strict=True)`` with a one-line ``ATTACK:`` reason; each has a premise test that passes.
"""

from __future__ import annotations

import copy
import functools
import json
from fractions import Fraction
from pathlib import Path

import cvxpy as cp
import mpmath
import numpy as np
import pytest
from _cli_helpers import EXACT_PENDULUM_PLANT, mutated, run_cli, write_design

from proofs_check.infeasible_result import verify_infeasible
from proofs_check.scope import canonical_sha256

REGION = {"alpha": 10, "radius": 10.5}


# ------------------------------------------------------------------ documents made by the CLI
@pytest.fixture(scope="module")
def pendulum(tmp_path_factory) -> dict:
    """The genuine proved-infeasible results.json of the exact pendulum (alpha = 10, r = 10.5)."""
    tmp = tmp_path_factory.mktemp("adv-pendulum")
    design = write_design(
        tmp,
        mutated("pendulum_position", region=REGION, plant=EXACT_PENDULUM_PLANT, simulations=None),
    )
    res = run_cli([design, "--out", tmp / "out", "--no-pdf", "--no-html", "--no-simulate"])
    assert res.code == 1, res.err
    return json.loads((tmp / "out" / "results.json").read_text())


def _verify(doc: dict, tmp: Path, design: dict | None = None) -> tuple[int, dict]:
    """``lmifb verify results.json [--design design.json] --json``: exit code and payload."""
    path = tmp / "results.json"
    path.write_text(json.dumps(doc))
    argv = ["verify", path, "--json"]
    if design is not None:
        argv += ["--design", write_design(tmp, design, "the-design.json")]
    res = run_cli(argv, verify=False)
    try:
        return res.code, res.json()
    except ValueError:  # refused before a verdict (exit 2): nothing is proved
        return res.code, {
            "verdict": None,
            "status": None,
            "checks": [],
            "failed": [],
            "err": res.err,
        }


def _proved(code: int, payload: dict) -> bool:
    return code == 1 and payload["verdict"] == "not-certified" and payload["status"] == "proved"


# ------------------------------------------------------------------ the truth, independently
mpmath.mp.dps = 60


def _mp(a) -> mpmath.matrix:
    return mpmath.matrix([[mpmath.mpf(float(x)) for x in row] for row in np.atleast_2d(a)])


def _negative_definite(L: mpmath.matrix) -> bool:
    return max(mpmath.eigsy(L, eigvals_only=True)) < 0


def _aug_position(A, B):
    """Eqs. (18)-(21) written out here: A_tp = [[A, B], [0, 0]], B_tp = [0; I]."""
    A, B = np.asarray(A, float), np.asarray(B, float)
    n, m = B.shape
    return (np.block([[A, B], [np.zeros((m, n + m))]]), np.vstack([np.zeros((n, m)), np.eye(m)]))


def _region_lmis_hold(vertices, X, M, alpha=None, radius=None) -> bool:
    """LMIs (14) / (15) at every vertex for the point (X, M), in mpmath on the exact binary values."""
    Xm, Mm = _mp(X), _mp(M)
    if not _negative_definite(-Xm):
        return False
    for v in vertices:
        A, B = _aug_position(v["A"], v["B"])
        W = _mp(A) * Xm - _mp(B) * Mm
        if alpha is not None and not _negative_definite(W + W.T + 2 * mpmath.mpf(alpha) * Xm):
            return False
        if radius is not None:
            n = Xm.rows
            L = mpmath.zeros(2 * n, 2 * n)
            for i in range(n):
                for j in range(n):
                    L[i, j] = L[n + i, n + j] = -mpmath.mpf(radius) * Xm[i, j]
                    L[i, n + j] = W[i, j]
                    L[n + i, j] = W[j, i]
            if not _negative_definite(L):
                return False
    return True


@functools.cache
def _cvxpy_point(vertices_json: str, alpha: float | None, radius: float | None):
    """A strictly feasible (X, M) of the region LMIs, found by cvxpy directly (not by lmifb)."""
    vertices = json.loads(vertices_json)
    n = len(vertices[0]["A"]) + len(vertices[0]["B"][0])
    X = cp.Variable((n, n), symmetric=True)
    M = cp.Variable((len(vertices[0]["B"][0]), n))
    cons = [X >> np.eye(n)]
    for v in vertices:
        A, B = _aug_position(v["A"], v["B"])
        W = A @ X - B @ M
        if alpha is not None:
            cons.append(W + W.T + 2 * alpha * X << -1e-3 * np.eye(n))
        if radius is not None:
            cons.append(cp.bmat([[-radius * X, W], [W.T, -radius * X]]) << -1e-3 * np.eye(2 * n))
    cp.Problem(cp.Minimize(cp.trace(X)), cons).solve(solver=cp.CLARABEL)
    return np.array(X.value), np.array(M.value)


def _feasible(vertices, alpha=None, radius=None) -> bool:
    X, M = _cvxpy_point(json.dumps(vertices), alpha, radius)
    return _region_lmis_hold(vertices, 0.5 * (X + X.T), M, alpha, radius)


# ====================================================================== 1. the objective binding
# The design file below gives no "objective" and no H-inf data, so lmifb designs it with min-gain and
# imposes only the disk LMI (15) (lmifb.synthesis.lmi_families): that problem is FEASIBLE (X = I, M = 0:
# ||A_tp,i||_2 = sqrt(2) < 10). The plant's input gain p changes sign over [-1, 1], so *stability*
# over the polytope is impossible (p = 0 is in the hull: the unstable mode +1 is then uncontrollable);
# a hand-written Farkas certificate of the stability block He(A X - B M) < 0 proves that exactly.
# A results.json that claims objective "hinf" (which would impose that block) and carries that
# certificate, with source_sha256 set to the design file's, is bound by scope.binding: the
# objective is compared only when the design file has an "objective" key.
SIGN_DESIGN = {
    "schema": "lmifb/design/v1",
    "name": "adv-sign",
    "plant": {
        "parameters": {"p": {"min": -1, "max": 1}},
        "A": [[0, 1], [1, 0]],
        "B": [[0], ["p"]],
        "positions": 1,
    },
    "feedback": "position",
    "region": {"radius": 10},
}
SIGN_VERTICES = [
    {"A": [[0.0, 1.0], [1.0, 0.0]], "B": [[0.0], [-1.0]]},
    {"A": [[0.0, 1.0], [1.0, 0.0]], "B": [[0.0], [1.0]]},
]
# Z_i = w w^T / 2 (w = [1, 1, 0], eigenvector of A for +1); G_M = -2 e3^T (Z_1 + Z_2) = 0 and
# Z_0 = sum(A_i^T Z_i + Z_i A_i) = 2 w w^T >= 0: exactly a Farkas certificate of the stability block.
_HALF = [[0.5, 0.5, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]]
STABILITY_CERTIFICATE = {
    "schema": "lmifb/infeasibility/v1",
    "families": ["stability"],
    "vertices": [1, 2],
    "Z0": [[2.0, 2.0, 0.0], [2.0, 2.0, 0.0], [0.0, 0.0, 0.0]],
    "blocks": [
        {"family": "stability", "vertex": 1, "Z": _HALF},
        {"family": "stability", "vertex": 2, "Z": _HALF},
    ],
}


@pytest.fixture(scope="module")
def sign_base(tmp_path_factory) -> dict:
    """The lmifb/infeasible/v1 document the CLI writes for the sign plant with alpha = 0 added (the
    solver finds it infeasible; its own certificate is not proved: a face of the PSD cone)."""
    tmp = tmp_path_factory.mktemp("adv-sign")
    with_alpha = dict(SIGN_DESIGN, region={"alpha": 0, "radius": 10})
    argv = [
        write_design(tmp, with_alpha),
        "--out",
        tmp / "out",
        "--no-pdf",
        "--no-html",
        "--no-simulate",
    ]
    res = run_cli(argv)
    assert res.code in (1, 3), res.err
    return json.loads((tmp / "out" / "results.json").read_text())


@pytest.fixture(scope="module")
def sign_doc(sign_base) -> dict:
    """The sign document edited to the design file's region and sha, objective "hinf", and the
    hand-written stability certificate."""
    doc = copy.deepcopy(sign_base)
    region = {"alpha": None, "radius": 10.0, "theta_deg": None}
    doc["design"].update(
        region=region, objective="hinf", source_sha256=canonical_sha256(SIGN_DESIGN)
    )
    doc["diagnosis"] = None
    doc["infeasibility"]["dual_certificate"] = {
        "schema": "lmifb/infeasibility/v1",
        "feedback": "position",
        "objective": "hinf",
        "region": region,
        "plant": {"vertices": [{"A": v["A"], "B": v["B"]} for v in doc["plant"]["vertices"]]},
        "certificate": copy.deepcopy(STABILITY_CERTIFICATE),
    }
    return doc


def _exact(M) -> np.ndarray:
    return np.array([[Fraction(x) for x in row] for row in np.atleast_2d(M)], dtype=object)


def test_premise_sign_design_is_feasible_and_its_stability_block_is_not():
    # feasible: X = I, M = 0 satisfies (15) with r = 10 at both vertices
    assert _region_lmis_hold(SIGN_VERTICES, np.eye(3), np.zeros((1, 3)), radius=10.0)
    # infeasible stability block: the Farkas identities hold exactly for the certificate above,
    # G_M = -2 sum B_i^T Z_i = 0 and G_X = -Z_0 + sum (A_i^T Z_i + Z_i A_i) = 0, all Z rank-one PSD
    Z, GX, GM = _exact(_HALF), -_exact(STABILITY_CERTIFICATE["Z0"]), 0
    for v in SIGN_VERTICES:
        A, B = (_exact(M) for M in _aug_position(v["A"], v["B"]))
        GX = GX + A.T.dot(Z) + Z.dot(A)
        GM = GM - 2 * B.T.dot(Z)
    assert all(x == 0 for x in GX.ravel()) and all(x == 0 for x in GM.ravel())
    w = np.array([1, 1, 0])
    assert np.array_equal(2 * np.array(_HALF), np.outer(w, w))
    assert np.array_equal(np.array(STABILITY_CERTIFICATE["Z0"]), 2 * np.outer(w, w))


def test_premise_the_sign_document_is_bound_to_the_design_file(sign_doc):
    assert sign_doc["design"]["source_sha256"] == canonical_sha256(SIGN_DESIGN)
    assert "objective" not in SIGN_DESIGN and "H" not in SIGN_DESIGN["plant"]
    assert [{"A": v["A"], "B": v["B"]} for v in sign_doc["plant"]["vertices"]] == SIGN_VERTICES


def test_forged_objective_does_not_prove_a_feasible_design_infeasible(sign_doc, tmp_path):
    code, payload = _verify(sign_doc, tmp_path, SIGN_DESIGN)
    assert not _proved(code, payload), payload["checks"]


def test_forged_objective_with_an_explicit_objective_in_the_design_is_refused(sign_doc, tmp_path):
    design = dict(SIGN_DESIGN, objective="min-gain")
    doc = copy.deepcopy(sign_doc)
    doc["design"]["source_sha256"] = canonical_sha256(design)
    code, payload = _verify(doc, tmp_path, design)
    assert not _proved(code, payload) and "scope.binding" in payload["failed"]


def test_stability_certificate_is_refused_for_the_min_gain_objective(sign_doc, tmp_path):
    """The same certificate with the document's true objective: stability is not imposed."""
    doc = copy.deepcopy(sign_doc)
    doc["design"]["objective"] = doc["infeasibility"]["dual_certificate"]["objective"] = "min-gain"
    code, payload = _verify(doc, tmp_path, SIGN_DESIGN)
    assert not _proved(code, payload)


# ====================================================================== 2. the vertex tolerance
# consistency.scope-vertices accepts stored vertices within 1e-9 (relative) of the corners the
# checker derives from the design file, but check_infeasibility proves the certificate for the
# *stored* vertices exactly. Infeasibility is a closed condition: a design that is feasible by a
# margin below that tolerance becomes infeasible after a shift the tolerance allows.
# Design: A = [[0, 1], [-k, -c]], eigenvalues -1 - e and -2 (e = 2^-32: k = 2 + 2e, c = 3 + e),
# B = [0; p], p in [-1, 1], region alpha = 1. Feasible: X = blkdiag(X_A, 1), M = [0, 0, 2] with
# (A + I) X_A + X_A (A + I)^T = -I (checked exactly below). The stored vertices have the eigenvalue
# -1 + e instead (k' = 2 - 2e, c' = 3 - e; relative difference 3.1e-10): with w = [2, 1, 0] (left
# eigenvector), Z_i = w w^T, Z_0 = 4 e w w^T is an exact Farkas certificate of LMI (14) there.
E_KNIFE = 2.0**-32
KNIFE_DESIGN = {
    "schema": "lmifb/design/v1",
    "name": "adv-sign",
    "plant": {
        "parameters": {"p": {"min": -1, "max": 1}},
        "A": [[0, 1], [-(2 + 2 * E_KNIFE), -(3 + E_KNIFE)]],
        "B": [[0], ["p"]],
        "positions": 1,
    },
    "feedback": "position",
    "region": {"alpha": 1},
    "objective": "min-gain",
}
KNIFE_STORED_A = [[0.0, 1.0], [-(2 - 2 * E_KNIFE), -(3 - E_KNIFE)]]
_W = [[4.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 0.0]]


@pytest.fixture(scope="module")
def knife_doc(sign_base) -> dict:
    doc = copy.deepcopy(sign_base)
    region = {"alpha": 1.0, "radius": None, "theta_deg": None}
    doc["design"].update(region=region, source_sha256=canonical_sha256(KNIFE_DESIGN))
    doc["diagnosis"] = None
    for v in doc["plant"]["vertices"]:
        v["A"] = copy.deepcopy(KNIFE_STORED_A)
    doc["infeasibility"]["dual_certificate"] = {
        "schema": "lmifb/infeasibility/v1",
        "feedback": "position",
        "objective": "min-gain",
        "region": region,
        "plant": {"vertices": [{"A": v["A"], "B": v["B"]} for v in doc["plant"]["vertices"]]},
        "certificate": {
            "schema": "lmifb/infeasibility/v1",
            "families": ["alpha"],
            "vertices": [1, 2],
            "Z0": [[4 * E_KNIFE * x for x in row] for row in _W],
            "blocks": [{"family": "alpha", "vertex": i, "Z": _W} for i in (1, 2)],
        },
    }
    return doc


def _solve_exact(rows: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """Gauss-Jordan in Fractions; None if the system is singular."""
    n = len(rhs)
    aug = [list(r) + [b] for r, b in zip(rows, rhs, strict=True)]
    for col in range(n):
        piv = next((r for r in range(col, n) if aug[r][col] != 0), None)
        if piv is None:
            return None
        aug[col], aug[piv] = aug[piv], aug[col]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col] / aug[col][col]
                aug[r] = [a - f * b for a, b in zip(aug[r], aug[col], strict=True)]
    return [aug[i][n] / aug[i][i] for i in range(n)]


def _det(M: list[list[Fraction]]) -> Fraction:
    if len(M) == 1:
        return M[0][0]
    return sum(
        (-1) ** j * M[0][j] * _det([row[:j] + row[j + 1 :] for row in M[1:]]) for j in range(len(M))
    )


def _negative_definite_exact(L: np.ndarray) -> bool:
    """Sylvester's criterion on -L, in Fractions."""
    N = [[-x for x in row] for row in L.tolist()]
    return all(_det([row[:k] for row in N[:k]]) > 0 for k in range(1, len(N) + 1))


def _alpha_one_feasible(k: Fraction, c: Fraction) -> bool:
    """LMI (14) with alpha = 1 at both vertices p = -1, 1 of A = [[0, 1], [-k, -c]], B = [0; p], exactly:
    X = blkdiag(X_A, 1), M = [0, 0, 2] with (A + I) X_A + X_A (A + I)^T = -I (X_A > 0 iff A + I is
    Hurwitz); then (14) is [[-I, p e2], [p e2^T, -2]] < 0 (Sylvester's criterion in Fractions)."""
    F = [[Fraction(1), Fraction(1)], [-k, 1 - c]]  # A + I
    rows = [
        [2 * F[0][0], 2 * F[0][1], Fraction(0)],
        [F[1][0], F[0][0] + F[1][1], F[0][1]],
        [Fraction(0), 2 * F[1][0], 2 * F[1][1]],
    ]
    solution = _solve_exact(rows, [Fraction(-1), Fraction(0), Fraction(-1)])
    if solution is None:  # A + I singular: not Hurwitz
        return False
    x11, x12, x22 = solution
    X = np.array([[x11, x12, 0], [x12, x22, 0], [0, 0, 1]], dtype=object) + Fraction(0)
    M = np.array([[0, 0, 2]], dtype=object) + Fraction(0)
    ok = _negative_definite_exact(-X)
    for p in (-1, 1):
        A = np.array([[0, 1, 0], [-k, -c, p], [0, 0, 0]], dtype=object) + Fraction(0)
        B = np.array([[0], [0], [1]], dtype=object) + Fraction(0)
        W = A.dot(X) - B.dot(M)
        ok = ok and _negative_definite_exact(W + W.T + 2 * X)
    return ok


def test_premise_the_design_is_feasible_and_the_stored_vertices_are_not():
    k, c = (Fraction(-x) for x in KNIFE_DESIGN["plant"]["A"][1])
    assert _alpha_one_feasible(k, c)
    assert not _alpha_one_feasible(*(Fraction(-x) for x in KNIFE_STORED_A[1]))  # control
    # the stored vertices: w^T A' = (-1 + e) w^T, so (14) is infeasible there (the certificate)
    w = np.array([Fraction(2), Fraction(1)])
    Ap = _exact(KNIFE_STORED_A)
    assert all(x == 0 for x in (Ap.T.dot(w) - (Fraction(-1) + Fraction(E_KNIFE)) * w))
    stored, designed = np.array(KNIFE_STORED_A), np.array(KNIFE_DESIGN["plant"]["A"], dtype=float)
    assert np.max(np.abs(stored - designed)) / 3 < 1e-9


def test_vertices_within_the_tolerance_do_not_prove_a_feasible_design_infeasible(
    knife_doc, tmp_path
):
    code, payload = _verify(knife_doc, tmp_path, KNIFE_DESIGN)
    assert not _proved(code, payload), payload["checks"]


# The same with *no* tolerance used: the design's literals "-2.00000000000000002" and
# "-3.00000000000000001" (read as the decimals they spell, docs/proofs.md) give the eigenvalue
# -1 - 1e-17 (feasible), while their binary64 values -2, -3 -- the stored vertices, equal to the
# checker's own corner midpoints -- give exactly -1: LMI (14) is infeasible there (Z_i = w w^T,
# Z_0 = 0). The certificate is proved at the midpoints, not over the corners' enclosure.
LITERAL_DESIGN = copy.deepcopy(KNIFE_DESIGN)
LITERAL_DESIGN["plant"]["A"] = [[0, 1], ["-2.00000000000000002", "-3.00000000000000001"]]


@pytest.fixture(scope="module")
def literal_doc(knife_doc) -> dict:
    doc = copy.deepcopy(knife_doc)
    doc["design"]["source_sha256"] = canonical_sha256(LITERAL_DESIGN)
    for vs in (
        doc["plant"]["vertices"],
        doc["infeasibility"]["dual_certificate"]["plant"]["vertices"],
    ):
        for v in vs:
            v["A"] = [[0.0, 1.0], [-2.0, -3.0]]
    doc["infeasibility"]["dual_certificate"]["certificate"]["Z0"] = [[0.0] * 3 for _ in range(3)]
    return doc


def test_premise_the_literal_design_is_feasible_and_its_binary64_rounding_is_not():
    assert float("2.00000000000000002") == 2.0 and float("3.00000000000000001") == 3.0
    assert _alpha_one_feasible(Fraction("2.00000000000000002"), Fraction("3.00000000000000001"))
    assert not _alpha_one_feasible(Fraction(2), Fraction(3))  # eigenvalue -1 on Re s = -alpha


def test_corner_enclosure_is_respected_by_the_infeasibility_proof(literal_doc, tmp_path):
    code, payload = _verify(literal_doc, tmp_path, LITERAL_DESIGN)
    assert not _proved(code, payload), payload["checks"]


# ====================================================================== 3. the diagnosis' claims
def _probe(doc: dict, pid: str) -> dict:
    return next(p for p in doc["diagnosis"]["probes"] if p["id"] == pid)


def test_premise_alpha_alone_and_radius_alone_are_feasible(pendulum):
    vertices = [{"A": v["A"], "B": v["B"]} for v in pendulum["plant"]["vertices"]]
    assert _feasible(vertices, alpha=10.0)
    assert _feasible(vertices, radius=10.5)


def test_probe_families_are_bound_to_the_certificate(pendulum, tmp_path):
    doc = copy.deepcopy(pendulum)
    probe = _probe(doc, "alone:alpha")
    full = _probe(doc, "all")
    probe.update(
        region=dict(full["region"]),
        certificate=copy.deepcopy(full["certificate"]),
        finding="infeasible-certificate",
        status="infeasible",
    )
    code, payload = _verify(doc, tmp_path)
    check = next(c for c in payload["checks"] if c["id"] == "diagnosis.alone:alpha")
    assert check["title"] == "alpha at vertices [1, 2] is infeasible"
    assert check["status"] != "pass"


def test_probe_with_its_own_region_and_the_full_certificate_is_refused(pendulum, tmp_path):
    doc = copy.deepcopy(pendulum)
    probe = _probe(doc, "alone:alpha")
    probe.update(
        certificate=copy.deepcopy(_probe(doc, "all")["certificate"]),
        finding="infeasible-certificate",
    )
    code, payload = _verify(doc, tmp_path)
    assert (
        next(c for c in payload["checks"] if c["id"] == "diagnosis.alone:alpha")["status"] == "fail"
    )


def test_probe_at_one_vertex_with_the_two_vertex_certificate_is_refused(pendulum, tmp_path):
    doc = copy.deepcopy(pendulum)
    probe = _probe(doc, "vertex:2")
    probe.update(
        certificate=copy.deepcopy(_probe(doc, "all")["certificate"]),
        finding="infeasible-certificate",
    )
    _, payload = _verify(doc, tmp_path)
    assert next(c for c in payload["checks"] if c["id"] == "diagnosis.vertex:2")["status"] == "fail"


def test_premise_alpha_2_5_with_the_disk_is_feasible(pendulum):
    vertices = [{"A": v["A"], "B": v["B"]} for v in pendulum["plant"]["vertices"]]
    assert _feasible(vertices, alpha=2.5, radius=10.5)


def test_bracket_values_are_bound_to_their_certificates(pendulum):
    from lmifb.cli._infeasible import certify_infeasible
    from reports.infeasible import bracket_rows

    doc = copy.deepcopy(pendulum)
    bracket = next(b for b in doc["diagnosis"]["brackets"] if b["parameter"] == "alpha")
    bracket.update(feasible_value=2.0, infeasible_value=2.5)
    row = next(r for r in bracket_rows(certify_infeasible(doc)) if "alpha" in r["bound"])
    assert row["interval"] == "[2, 2.5]"
    assert "proved" not in row["infeasible"]


# ====================================================================== 4. the main certificate
def _cert(doc: dict) -> dict:
    return doc["infeasibility"]["dual_certificate"]


def _scaled(factor: float):
    def change(doc):
        c = _cert(doc)["certificate"]
        c["Z0"] = (factor * np.array(c["Z0"])).tolist()
        for b in c["blocks"]:
            b["Z"] = (factor * np.array(b["Z"])).tolist()

    return change


def _one_block_negated(doc):
    b = _cert(doc)["certificate"]["blocks"][1]
    b["Z"] = (-np.array(b["Z"])).tolist()


def _radius_blocks_dropped(doc):
    c = _cert(doc)["certificate"]
    c["blocks"] = [b for b in c["blocks"] if b["family"] != "radius"]


def _nan_entry(doc):
    _cert(doc)["certificate"]["blocks"][0]["Z"][0][0] = float("nan")


def _rounded_to_psd_looking(doc):
    """Every entry rounded to 3 significant digits: a certificate 'PSD by rounding'."""
    c = _cert(doc)["certificate"]
    for b in c["blocks"]:
        b["Z"] = [[float(f"{x:.3g}") for x in row] for row in b["Z"]]
    c["Z0"] = [[float(f"{x:.3g}") for x in row] for row in c["Z0"]]


def _region_relaxed_in_both(alpha: float):
    def change(doc):
        for region in (_cert(doc)["region"], doc["design"]["region"]):
            region["alpha"] = alpha

    return change


def _certificate_of_the_radius_bracket(doc):
    """The certificate of the radius bracket's infeasible end relabelled as its feasible end."""
    b = next(b for b in doc["diagnosis"]["brackets"] if b["parameter"] == "radius")
    cert = copy.deepcopy(b["infeasible"]["certificate"])
    cert["region"]["radius"] = doc["design"]["region"]["radius"] = b["feasible_value"]
    doc["infeasibility"]["dual_certificate"] = cert


def _fields_removed(doc):
    del _cert(doc)["plant"]


def _feedback_changed(doc):
    _cert(doc)["feedback"] = doc["design"]["feedback"] = "state"


def _main_only(pendulum: dict) -> dict:
    """The document without its diagnosis (the main claim alone; keeps the checks fast)."""
    return dict(copy.deepcopy(pendulum), diagnosis=None)


@pytest.mark.parametrize(
    "change",
    [
        _scaled(-1.0),
        _scaled(0.0),
        _one_block_negated,
        _radius_blocks_dropped,
        _nan_entry,
        _region_relaxed_in_both(4.0),
        _certificate_of_the_radius_bracket,
        _fields_removed,
        _feedback_changed,
    ],
    ids=[
        "negated",
        "zero",
        "one-block-negated",
        "radius-blocks-dropped",
        "nan",
        "alpha-4-in-both",
        "radius-bracket-certificate",
        "certificate-plant-removed",
        "feedback-state-in-both",
    ],
)
def test_edited_certificate_is_not_proved(pendulum, change):
    doc = copy.deepcopy(pendulum)
    change(doc)
    doc["diagnosis"] = None  # the main claim alone (keeps the checks fast)
    assert verify_infeasible(doc).verdict.value != "not-certified"


def test_nan_in_the_stored_document_is_not_proved_by_the_cli(pendulum, tmp_path):
    doc = _main_only(pendulum)
    _nan_entry(doc)
    code, payload = _verify(doc, tmp_path)
    assert not _proved(code, payload)


def test_premise_the_edits_describe_feasible_or_other_problems(pendulum):
    """alpha = 4 with r = 10.5 (the relaxed region of the alpha-4-in-both edit) is feasible."""
    vertices = [{"A": v["A"], "B": v["B"]} for v in pendulum["plant"]["vertices"]]
    assert _feasible(vertices, alpha=4.0, radius=10.5)


@pytest.mark.parametrize(
    "change", [_scaled(2.0), _rounded_to_psd_looking], ids=["times-2", "rounded-3-digits"]
)
def test_controls_a_rescaled_or_rounded_certificate_still_proves_the_true_claim(pendulum, change):
    """Controls: a Farkas certificate is a cone, and the exact check corrects the stored floats
    itself, so 2 Z or Z rounded to 3 digits prove the same (true) claim."""
    doc = _main_only(pendulum)
    change(doc)
    assert verify_infeasible(doc).verdict.value == "not-certified"


def test_a_feasible_design_with_an_infeasible_documents_design_file_is_refused(pendulum, tmp_path):
    """The pendulum document verified against the same design with a feasible region (alpha = 2, r = 40,
    the shipped example's), its sha256 forged to match: the region binding refuses it."""
    design = mutated("pendulum_position", plant=EXACT_PENDULUM_PLANT, simulations=None)
    doc = _main_only(pendulum)
    doc["design"]["source_sha256"] = canonical_sha256(design)
    code, payload = _verify(doc, tmp_path, design)
    assert not _proved(code, payload) and "scope.binding" in payload["failed"]


def test_region_as_nan_is_not_proved(pendulum, tmp_path):
    doc = _main_only(pendulum)
    path = tmp_path / "results.json"
    text = json.dumps(doc).replace('"alpha": 10.0', '"alpha": NaN')
    path.write_text(text)
    res = run_cli(["verify", path, "--json"], verify=False)
    assert res.code != 1 or json.loads(res.out)["status"] != "proved"


def test_a_bracket_end_cannot_borrow_the_proof_of_a_probe_with_its_id(pendulum):
    """The alpha bracket's infeasible end replaced by a probe that shares the id of the proved probe
    'all' but claims alpha = 2.5 (feasible: test_premise_alpha_2_5_with_the_disk_is_feasible), its
    value bound: the report finds proofs by id, so the shared id must not carry the proof over."""
    from lmifb.cli._infeasible import certify_infeasible
    from reports.infeasible import bracket_rows

    doc = copy.deepcopy(pendulum)
    bracket = next(b for b in doc["diagnosis"]["brackets"] if b["parameter"] == "alpha")
    fake = copy.deepcopy(_probe(doc, "all"))
    fake["region"]["alpha"] = 2.5
    fake["certificate"] = None
    bracket.update(infeasible=fake, infeasible_value=2.5)
    checked = certify_infeasible(doc)
    row = next(r for r in bracket_rows(checked) if "alpha" in r["bound"])
    assert "proved" not in row["infeasible"]
    check = next(c for c in checked["certificate"]["checks"] if c["id"] == "diagnosis.all")
    assert check["status"] == "fail"
