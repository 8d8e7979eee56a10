"""Red team, third pass: the realized-loop comparison (proofs_check/equivalence.py,
_loop_comparison.py) and JSON-level literals in the stored controller.

Every document here is hand-built (tests/proofs_check/_fixtures.py) and every claim is judged
independently of proofs_check: the stored numbers are read as exact rationals (fractions) and the
loop wired from the STORED controller matrices is formed exactly, so its eigenvalues are known in
closed form (the loops below are block diagonal with 2x2 blocks [[a, b], [-b, a]], eigenvalues
a +- j b, or diagonal).

The holes were certified when this file was written (strict xfails then); they are closed now and the
tests pass: the controller matrices that involve no rounding must be stored exactly
(``equivalence.controller``: Dc = -K for state feedback; Ac, Cc for position and velocity), the realized
loop's own eigenvalues are proved in the region at every vertex (``poles.realized.v*``), the slices of
K in ``gain`` and the augmented vertices must equal the rebuild exactly, and an empty controller
matrix must be stored empty. As found: ``equivalence.controller`` compared the
stored controller with the change of variables of K relative to ``||K||``, with the threshold
``2 c N u`` (~2.8e-14 for N = 4). For state feedback ``Dc = -K`` is exact (a negation), yet a
deviation of ``2.8e-14 ||K||`` is admitted; on a high-gain design (``||K|| ~ 8e11``, closed loop of
size ~128, the product the checker itself calls the growth factor ``g_d``) that is an absolute change
of ~1e-2 in the implemented loop. ``equivalence.similarity`` admits it too (its threshold grows with
``g_d``); ``equivalence.tf`` cannot see it when the changed mode is not excited by its channels
(a force on the velocity equations, w -> y); ``equivalence.trajectory`` runs 400 steps of
``0.05 / rho(A)``, far too short to see a slow growth. For state feedback there is no
``poles-box.realized`` (and for a plant given by vertices there is none for any feedback), so no
check looks at the eigenvalues of the implemented loop. (The hiding needs a mode the velocity force
does not excite, which the mechanical structure A[:q, :q] = 0, B[:q] = 0 rules out -- the refuted case
below -- but proofs_check does not require that structure for state feedback: B = I4 is accepted.)

Further holes (same file): ``consistency.gain-blocks`` and ``consistency.augmented`` compare the
stored gain blocks (exported to controller.mat) and augmented vertices normwise, so on a high-gain
design a small entry may be off by hundreds and the stored blocks close an unstable loop; and for
state feedback the stored ``Ac, Bc, Cc`` are never read (a dynamic, unstable stored controller is
certified).

Refuted (passing tests): the same controller change on a mode the transfer-function channel excites,
and on a plant with the mechanical structure d' = S v, B = [0; I] (equivalence.tf fails -- by a
factor of 2 only); NaN / Infinity / "nan" / "1e999" / "inf" literals and numbers-as-strings in the
stored controller; a stored S that is not the plant's with a controller built from it; PBH on exactly
uncontrollable defective pairs (the float margin stays below its tolerance).
"""

from __future__ import annotations

import copy
import json
from fractions import Fraction

import numpy as np
import pytest
from _fixtures import _lists, make_result

from proofs_check import Verdict, verify

BIG = 2.0 ** 39          # stiffness and damping of the plant (exact binary64)
EPS_MODE = 2.0 ** -10    # design damping of the hidden pair: poles -2^-10 +- 128 j
OMEGA = 128.0
DELTA = 2.0 ** -8        # change of the stored Dc on the hidden block: poles +3/1024 +- 128 j


def _hidden_mode_doc(delta: float, on_positions: bool = True) -> dict:
    """State feedback, q = 2, B = I4. The design loop ``A - B K`` is exactly
    ``blkdiag(J, -128 I)`` (J on the positions, or on the velocities), ``J = [[-e, 128], [-128, -e]]``,
    certified with X = I (He(J) = -2e I). The stored controller is ``Dc = -K + delta I`` on the J block."""
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    A = np.block([[Z2, I2], [-BIG * I2, -BIG * I2]])
    J = np.array([[-EPS_MODE, OMEGA], [-OMEGA, -EPS_MODE]])
    Acl = np.block([[J, Z2], [Z2, -128.0 * I2]]) if on_positions else \
        np.block([[-128.0 * I2, Z2], [Z2, J]])
    K = A - Acl
    assert np.array_equal(A - np.eye(4) @ K, Acl)          # every entry exact
    v = {"A": A, "B": np.eye(4), "H": np.zeros((4, 0)), "C": np.zeros((0, 4)), "D": np.zeros((0, 4)),
         "G": np.zeros((0, 0)), "S": I2, "E": np.zeros((2, 0))}
    doc = make_result([v], "state", X=np.eye(4), M=K.copy())
    Dc = -K.copy()
    block = slice(0, 2) if on_positions else slice(2, 4)
    Dc[block, block] += delta * I2
    doc["controller"]["Dc"] = _lists(Dc)
    return doc


def _exact_realized(doc: dict) -> list[list[Fraction]]:
    """``A + B Dc`` of the stored plant and stored controller, in exact rational arithmetic."""
    v = doc["plant"]["vertices"][0]
    A = [[Fraction(x) for x in row] for row in v["A"]]
    B = [[Fraction(x) for x in row] for row in v["B"]]
    Dc = [[Fraction(x) for x in row] for row in doc["controller"]["Dc"]]
    n, m = len(A), len(Dc)
    return [[A[i][j] + sum(B[i][k] * Dc[k][j] for k in range(m)) for j in range(n)] for i in range(n)]


def _exact_design(doc: dict) -> list[list[Fraction]]:
    v = doc["plant"]["vertices"][0]
    A = [[Fraction(x) for x in row] for row in v["A"]]
    B = [[Fraction(x) for x in row] for row in v["B"]]
    K = [[Fraction(x) for x in row] for row in doc["gain"]["K"]]
    n, m = len(A), len(K)
    return [[A[i][j] - sum(B[i][k] * K[k][j] for k in range(m)) for j in range(n)] for i in range(n)]


def _block_spectrum(M: list[list[Fraction]]) -> list[complex]:
    """Exact eigenvalues of a block-diagonal matrix with 2x2 blocks [[a, b], [-b, a]] or [[a, 0], [0, d]]
    (asserted exactly), as complex numbers of the exact real and imaginary parts."""
    n = len(M)
    for i in range(n):
        for j in range(n):
            if i // 2 != j // 2:
                assert M[i][j] == 0
    out = []
    for k in range(0, n, 2):
        a, b, c, d = M[k][k], M[k][k + 1], M[k + 1][k], M[k + 1][k + 1]
        if b == 0 and c == 0:
            out += [complex(a), complex(d)]
        else:
            assert a == d and b == -c
            out += [complex(a, b), complex(a, -b)]
    return out


# --------------------------------------------------------------------------------------------------
# premise: the honest document is certified and its loop is what it claims

def test_premise_the_honest_high_gain_design_is_certified():
    doc = _hidden_mode_doc(0.0)
    design = _block_spectrum(_exact_design(doc))
    realized = _block_spectrum(_exact_realized(doc))
    assert max(z.real for z in design) == -EPS_MODE and realized == design
    assert verify(doc).verdict is Verdict.CERTIFIED


# --------------------------------------------------------------------------------------------------
# HOLE 1: an unstable implemented loop is certified as the (Hurwitz) design loop

def test_unstable_realized_loop_hidden_from_the_comparisons_is_not_certified():
    doc = _hidden_mode_doc(DELTA)
    # independent: the stored controller implements the loop with poles 3/1024 +- 128 j (unstable)
    realized = _block_spectrum(_exact_realized(doc))
    assert max(z.real for z in realized) == Fraction(3, 1024) > 0
    assert np.max(np.linalg.eigvals(np.array(_exact_realized(doc), dtype=float)).real) > 2e-3
    # ... while the design loop of the stored K is Hurwitz, and the stored Dc is not -K
    assert max(z.real for z in _block_spectrum(_exact_design(doc))) < 0
    assert doc["controller"]["Dc"] != (-np.array(doc["gain"]["K"])).tolist()
    assert verify(doc).verdict is not Verdict.CERTIFIED


# HOLE 2: the same mechanism on a decay-rate claim (alpha = 10): the implemented loop decays at 9.9991

def _decay_doc(delta: float) -> dict:
    big = 1e11
    A = np.array([[0.0, 1.0], [-big, -big]])
    Acl = np.diag([-10.0001, -100.0])
    K = A - Acl
    assert np.array_equal(A - K, Acl)
    v = {"A": A, "B": np.eye(2), "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 2)),
         "G": np.zeros((0, 0)), "S": np.eye(1), "E": np.zeros((1, 0))}
    doc = make_result([v], "state", alpha=10.0, X=np.eye(2), M=K.copy())
    Dc = -K.copy()
    Dc[0, 0] += delta
    doc["controller"]["Dc"] = _lists(Dc)
    return doc


def test_premise_the_honest_decay_design_is_certified():
    assert verify(_decay_doc(0.0)).verdict is Verdict.CERTIFIED


def test_decay_rate_violated_by_the_stored_controller_is_not_certified():
    doc = _decay_doc(1e-3)
    realized = _exact_realized(doc)
    assert realized[0][1] == 0 and realized[1][0] == 0            # diagonal, exactly
    assert realized[0][0] > -10 and float(realized[0][0]) == pytest.approx(-9.9991, abs=1e-12)
    assert max(float(x) for x in np.diag(np.array(_exact_design(doc), dtype=object))) < -10
    assert verify(doc).verdict is not Verdict.CERTIFIED


# --------------------------------------------------------------------------------------------------
# refuted: the same change on a mode the transfer-function channel excites

def test_the_same_change_on_an_excited_mode_is_refused():
    doc = _hidden_mode_doc(DELTA, on_positions=False)
    realized = _block_spectrum(_exact_realized(doc))
    assert max(z.real for z in realized) > 0                       # the claim is false here too
    cert = verify(doc)
    assert cert.verdict is not Verdict.CERTIFIED
    failed = {c.id for c in cert.checks if c.status.value == "fail"}
    assert "equivalence.tf.v1" in failed


# refuted: JSON-level literals in the stored controller (NaN / Infinity literals, numbers as strings)

@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", '"nan"', '"1e999"', '"inf"'])
def test_non_finite_controller_literals_are_refused(literal):
    doc = _hidden_mode_doc(0.0)
    doc["controller"]["Dc"][2][2] = "__LITERAL__"
    text = json.dumps(doc)
    assert text.count('"__LITERAL__"') == 1
    forged = json.loads(text.replace('"__LITERAL__"', literal))   # the JSON text a forger would write
    assert not np.isfinite(float(forged["controller"]["Dc"][2][2]))  # independent: not a number
    assert verify(forged).verdict is not Verdict.CERTIFIED


def test_a_controller_entry_as_a_string_of_another_number_is_refused():
    doc = copy.deepcopy(_hidden_mode_doc(0.0))
    doc["controller"]["Dc"][2][2] = str(doc["controller"]["Dc"][2][2] + 200.0)  # "549755813960.0"
    realized = _exact_realized({**doc, "controller": {"Dc": [[float(x) for x in r]
                                                             for r in doc["controller"]["Dc"]]}})
    assert realized[2][2] == 72                                     # an unstable loop
    assert verify(doc).verdict is not Verdict.CERTIFIED


# refuted: the same change of the stored Dc on a plant with the mechanical structure (d' = S v,
# B = [0; I]): every mode is then excited by the force on the velocity equations and equivalence.tf
# sees it (measured: difference 6.8e-7 against a bound 3.6e-7 -- a factor 2 only)

def _mechanical_doc(delta: float) -> dict:
    big, e, om = 2.0 ** 39, 2.0 ** -10, 128.0
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    S = om * I2
    A = np.block([[Z2, S], [-big * I2, -big * I2]])
    B = np.vstack([Z2, I2])
    A21, A22 = -om * I2, -np.diag([2 * e, om])
    Acl = np.block([[Z2, S], [A21, A22]])
    K = np.hstack([A[2:, :2] - A21, A[2:, 2:] - A22])
    assert np.array_equal(A - B @ K, Acl)
    X = np.zeros((4, 4))
    for i, c in enumerate((2 * e, om)):      # X = [[1, -a], [-a, 1]] per mode: He(Acl X) < 0
        a = c / (4 * om)
        X[np.ix_([i, 2 + i], [i, 2 + i])] = [[1.0, -a], [-a, 1.0]]
    v = {"A": A, "B": B, "H": np.zeros((4, 0)), "C": np.zeros((0, 4)), "D": np.zeros((0, 2)),
         "G": np.zeros((0, 0)), "S": S, "E": np.zeros((2, 0))}
    doc = make_result([v], "state", X=X, M=K @ X)
    Dc = -K.copy()
    Dc[0, 2] += delta                          # the damping of the light mode: -2e + delta
    doc["controller"]["Dc"] = _lists(Dc)
    return doc


def test_premise_the_mechanical_high_gain_design_is_certified():
    assert verify(_mechanical_doc(0.0)).verdict is Verdict.CERTIFIED


def test_the_same_change_on_a_mechanical_plant_is_refused():
    doc = _mechanical_doc(2.0 ** -8)
    R = _exact_realized(doc)
    # mode 1: d1' = 128 v1, v1' = -128 d1 + R[2][2] v1 with R[2][2] = -2^-9 + 2^-8 = 1/512 > 0
    assert R[0][2] == 128 and R[2][0] == -128 and R[2][2] == Fraction(1, 512)
    assert all(R[i][j] == 0 for i in (0, 2) for j in (1, 3)) and all(R[i][j] == 0 for i in (1, 3) for j in (0, 2))
    assert np.max(np.linalg.eigvals(np.array(R, dtype=float)).real) > 0   # unstable: the claim is false
    cert = verify(doc)
    assert cert.verdict is not Verdict.CERTIFIED
    assert "equivalence.tf.v1" in {c.id for c in cert.checks if c.status.value == "fail"}


# refuted: a stored kinematic matrix S that is not the plant's, with the controller built from it

@pytest.mark.parametrize("factor", [1.001, 1.1])
def test_a_controller_built_for_another_kinematic_matrix_is_refused(factor):
    from _fixtures import controller, spring_chain
    v = spring_chain([1.0, 1.5], p=0, ny=0)
    doc = make_result([v], "position", alpha=0.1)
    assert verify(doc).verdict is Verdict.CERTIFIED
    K = np.array(doc["gain"]["K"])
    S2 = factor * np.eye(2)
    ctrl, _ = controller("position", K, S2, np.zeros((2, 0)), 2, 4)
    doc["plant"]["S"] = _lists(S2)
    for k in ("Ac", "Bc", "Cc", "Dc"):
        doc["controller"][k] = _lists(ctrl[k])
    # independent: the wired loop (plant d' = v, controller assuming d' = factor v) differs from the
    # design loop's spectrum
    A, B = np.array(doc["plant"]["vertices"][0]["A"]), np.array(doc["plant"]["vertices"][0]["B"])
    Ac, Bc, Cc, Dc = (np.array(ctrl[k]) for k in ("Ac", "Bc", "Cc", "Dc"))
    Cy = np.eye(4)[:2]
    wired = np.sort_complex(np.linalg.eigvals(np.block([[A + B @ Dc @ Cy, B @ Cc], [Bc @ Cy, Ac]])))
    Aa = np.block([[A, B], [np.zeros((1, 5))]])
    Ba = np.vstack([np.zeros((4, 1)), [[1.0]]])
    design = np.sort_complex(np.linalg.eigvals(Aa - Ba @ K))
    assert np.max(np.abs(wired - design)) > 1e-4
    assert verify(doc).verdict is not Verdict.CERTIFIED


# --------------------------------------------------------------------------------------------------
# HOLE 3: gain.K1 / K2 (exported to controller.mat by `lmifb`) are compared with the blocks of K
# normwise, to 1e-9 of the block's norm. On the (certified) mechanical high-gain design ||K2|| = 7.8e11,
# so an entry may be off by ~700: the stored K2 below closes an unstable loop.

def _exact_loop_of_blocks(doc: dict) -> list[list[Fraction]]:
    """``A - B [K1 K2]`` from the STORED blocks (state feedback), exactly."""
    v = doc["plant"]["vertices"][0]
    A = [[Fraction(x) for x in row] for row in v["A"]]
    B = [[Fraction(x) for x in row] for row in v["B"]]
    K = [[Fraction(x) for x in r1 + r2] for r1, r2 in zip(doc["gain"]["K1"], doc["gain"]["K2"], strict=True)]
    n, m = len(A), len(K)
    return [[A[i][j] - sum(B[i][k] * K[k][j] for k in range(m)) for j in range(n)] for i in range(n)]


def test_stored_gain_blocks_that_close_an_unstable_loop_are_not_certified():
    doc = _mechanical_doc(0.0)
    doc["gain"]["K2"][0][0] -= 500.0
    R = _exact_loop_of_blocks(doc)
    # light mode from the stored blocks: [[0, 128], [-128, 500 - 2^-9]] (decoupled, exact): trace > 0
    assert (R[0][2], R[2][0], R[2][2]) == (128, -128, 500 - Fraction(1, 512))
    assert np.max(np.linalg.eigvals(np.array(R, dtype=float)).real) > 100
    cert = verify(doc)
    assert cert.verdict is not Verdict.CERTIFIED


# HOLE 4: the stored augmented vertices are compared with the rebuild to 1e-12 of the largest entry
# of the matrix (5.5e11 here): an augmented A with the damping entry changed by 0.5 passes, and the
# stored augmented system closed with the stored K is unstable.

def test_stored_augmented_system_not_stabilized_by_k_is_not_certified():
    doc = _mechanical_doc(0.0)
    doc["augmented"]["vertices"][0]["A"][2][2] += 0.5
    A = np.array([[Fraction(x) for x in row] for row in doc["augmented"]["vertices"][0]["A"]], dtype=object)
    B = np.array([[Fraction(x) for x in row] for row in doc["augmented"]["vertices"][0]["B"]], dtype=object)
    K = np.array([[Fraction(x) for x in row] for row in doc["gain"]["K"]], dtype=object)
    Acl = A - B.dot(K)
    assert (Acl[0, 2], Acl[2, 0], Acl[2, 2]) == (128, -128, Fraction(1, 2) - Fraction(1, 512))
    assert np.max(np.linalg.eigvals(Acl.astype(float)).real) > 0.2
    assert verify(doc).verdict is not Verdict.CERTIFIED


# HOLE 5: for state feedback the stored Ac, Bc, Cc are never read (proofs_check takes them as the
# empty 0x0, 0xn, mx0 of the contract whatever they contain); `lmifb`'s controller.mat exports them.
# A document whose stored controller is the dynamic, unstable xi' = xi, u = 1000 xi + Dc x is certified.

def test_a_state_feedback_document_with_a_dynamic_controller_is_not_certified():
    doc = _mechanical_doc(0.0)
    c = doc["controller"]
    assert (c["nc"], c["Ac"], c["Bc"]) == (0, [], [])
    c["Ac"], c["Bc"], c["Cc"] = [[1.0]], [[1.0, 0.0, 0.0, 0.0]], [[1000.0], [0.0]]
    # independent: wire plant + stored (Ac, Bc, Cc, Dc); the controller state has the eigenvalue +1
    v = doc["plant"]["vertices"][0]
    A, B = np.array(v["A"]), np.array(v["B"])
    Ac, Bc, Cc, Dc = (np.array(c[k], dtype=float) for k in ("Ac", "Bc", "Cc", "Dc"))
    wired = np.block([[A + B @ Dc, B @ Cc], [Bc, Ac]])
    assert np.max(np.linalg.eigvals(wired).real) > 0.5
    assert verify(doc).verdict is not Verdict.CERTIFIED


# --------------------------------------------------------------------------------------------------
# refuted: controllability near the boundary. Exactly uncontrollable pairs with a defective (Jordan)
# A = P (lam I + J) P^-1 (integer, unimodular P), B orthogonal to the left eigenvector: the
# floating-point PBH margin never exceeds its tolerance (measured: at most 0.024 of it over 3000 pairs),
# so the float layer never claims controllability, and the exact fallback decides.

def _defective_uncontrollable_pairs(count: int):
    rng = np.random.default_rng(0)
    out = []
    while len(out) < count:
        n = 4
        J = np.diag(np.ones(n - 1), 1) * rng.integers(1, 5)
        lam = float(rng.integers(-3, 4))
        P = (np.eye(n) + np.triu(rng.integers(-3, 4, (n, n)), 1)) @ \
            (np.eye(n) + np.tril(rng.integers(-3, 4, (n, n)), -1))
        Pi = np.round(np.linalg.inv(P))
        if not np.array_equal(P @ Pi, np.eye(n)):
            continue
        A = P @ (J + lam * np.eye(n)) @ Pi
        w = Pi[-1]                                    # w^T A = lam w^T
        b = rng.integers(-3, 4, n).astype(float)
        k = int(np.flatnonzero(w)[0])
        b[k] = 0.0
        b[k] = -(w @ b) / w[k]
        if b[k] != round(b[k]):
            continue
        out.append((A, b.reshape(n, 1)))
    return out


def _exact_rank(M: list[list[Fraction]]) -> int:
    M = [row[:] for row in M]
    rank, rows, cols = 0, len(M), len(M[0])
    for c in range(cols):
        piv = next((r for r in range(rank, rows) if M[r][c] != 0), None)
        if piv is None:
            continue
        M[rank], M[piv] = M[piv], M[rank]
        for r in range(rows):
            if r != rank and M[r][c] != 0:
                f = M[r][c] / M[rank][c]
                M[r] = [x - f * y for x, y in zip(M[r], M[rank], strict=True)]
        rank += 1
    return rank


def test_pbh_never_claims_an_uncontrollable_defective_pair_controllable():
    from proofs_check.controllability import pbh_margin, pbh_tolerance
    for A, B in _defective_uncontrollable_pairs(300):
        n = A.shape[0]
        Af = [[Fraction(x) for x in row] for row in A]
        cols = [[Fraction(x) for x in B[:, 0]]]
        for _ in range(n - 1):
            cols.append([sum(Af[i][j] * cols[-1][j] for j in range(n)) for i in range(n)])
        assert _exact_rank([list(r) for r in zip(*cols, strict=True)]) < n     # independent: uncontrollable
        margin, _ = pbh_margin(A, B)
        assert margin <= pbh_tolerance(A, B)


# --------------------------------------------------------------------------------------------------
# The two closures of holes 1-2 each refute them alone: the exact Dc = -K rule and the realized loop's
# own eigenvalues (which also guard position and velocity feedback, whose Bc, Dc involve rounding)

@pytest.mark.parametrize("doc_of", [lambda: _hidden_mode_doc(DELTA), lambda: _decay_doc(1e-3)])
def test_each_closure_refutes_the_forged_controller_alone(doc_of, monkeypatch):
    from proofs_check import equivalence, poles
    from proofs_check._check import Status
    from proofs_check._data import parse_result

    data = parse_result(doc_of())
    realized = poles.check_poles_realized(data)
    assert [c.status for c in realized] == [Status.FAIL]          # the implemented loop's poles
    controller = {c.id: c for c in equivalence.check_equivalence(data)}["equivalence.controller"]
    assert controller.status is Status.FAIL                       # Dc is not -K bit for bit
    # without the exact rule, the realized-loop check still keeps the verdict from certified
    monkeypatch.setattr(equivalence, "EXACT_MATRICES", {})
    assert verify(doc_of()).verdict is not Verdict.CERTIFIED
    # and without the realized-loop check, the exact rule does
    monkeypatch.undo()
    monkeypatch.setattr(poles, "check_poles_realized", lambda data: [])
    assert verify(doc_of()).verdict is not Verdict.CERTIFIED


def test_the_realized_loop_check_passes_on_the_honest_documents():
    from proofs_check import poles
    from proofs_check._check import Status
    from proofs_check._data import parse_result

    for doc in (_hidden_mode_doc(0.0), _decay_doc(0.0)):
        assert [c.status for c in poles.check_poles_realized(parse_result(doc))] == [Status.PASS]


# --------------------------------------------------------------------------------------------------
# A decimal alpha below its binary64 value (float(0.3) < 0.3): the LMIs were proved at the float, the
# weaker claim. Not exploited (the gap is 1e-17), closed by construction: the region families are
# proved at the binary64 neighbour on the harder side unless the literal is an integer.

@pytest.mark.parametrize(("alpha", "radius"), [(0.3, 0.1), (8.0, 40.0), (8, 40), (1e-400, None)])
def test_the_lmis_are_proved_for_the_decimal_region_they_state(alpha, radius):
    from proofs_check._data import parse_result
    from proofs_check.lmi import region_families

    v = {"A": np.array([[0.0, 1.0], [-2.0, -3.0]]), "B": np.array([[0.0], [1.0]]),
         "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 1)), "G": np.zeros((0, 0)),
         "S": np.eye(1), "E": np.zeros((1, 0))}
    doc = make_result([v], "state", alpha=1.0, X=np.eye(2), M=np.zeros((1, 2)))
    doc["design"]["region"] = {"alpha": alpha, "radius": radius}
    params = dict(region_families(parse_result(json.loads(json.dumps(doc)))))
    stated_alpha = Fraction(str(alpha)) if alpha != 1e-400 else Fraction(1, 10**400)
    assert Fraction(params["alpha"]) >= stated_alpha            # at least the decimal it spells
    if isinstance(alpha, int):
        assert params["alpha"] == alpha                          # an integer is exact
    else:
        assert params["alpha"] > stated_alpha
    if radius is not None:
        assert Fraction(params["radius"]) <= Fraction(str(radius))
        assert (params["radius"] == radius) if isinstance(radius, int) else \
            (Fraction(params["radius"]) < Fraction(str(radius)))
