"""Red team, fourth pass: the scope derivation (proofs_check/scope.py, _lifting.py), region parameters
and input limits at their boundary, and documents of the wrong JSON types.

Every document is hand-built (tests/proofs_check/_fixtures.py, plants written out from first
principles) and every claim is judged independently of proofs_check: the plant named by the
document's decimal text is evaluated in exact rational arithmetic (fractions) or with mpmath at 60
digits, and its closed-loop eigenvalues are computed with numpy.

Holes found by this pass, each closed and kept as a test (what closed it in brackets):

* ``scope: "polytope"`` took the corners of the parameter box at the binary64 values of the bounds,
  not at the decimal numbers they spell, and still stated that the hull "contains every plant of the
  box". With ``a`` in ``[4503599627370495, 4503599627370496.4]`` the upper bound reads as 2^52, so the
  entry ``a - 2^52`` was proved on ``[-1, 0]`` while the box reaches 0.4, where the loop is unstable
  [scope._box_corner_plants: corners at the outward-rounded bounds, as the box scope].
* Lifted atoms were shared by ``ast.dump``, which identifies float literals by their binary64 value:
  ``sin(1e17*p)`` and ``sin(1.00000000000000001e17*p)`` became one coordinate, so
  ``3 sin(1e17 p) - 3 sin(1.00000000000000001e17 p)`` was taken to be identically 0, while at
  ``p = 3/2`` it is 4.07 and the loop is unstable [_lifting.Lifter._key: the exact decimal of every
  float literal is part of the key].
* A ``"certificate": "parameter-dependent"`` document that stores ``mu`` but no ``gamma`` claims
  ``||T||_inf < sqrt(mu)``, but ``pdlf._coverage`` asked for an H-inf certificate only when ``gamma``
  was stored: four vertices whose norms are 0 and a stated level 0.115, while the midpoint of the
  first edge (not a grid point) has norm 0.125 [the coverage asks for an entry at the smaller of
  gamma^2 and mu, whichever is stored].
* ``lmi._harder`` took an integer ``alpha`` literal as exact, also above 2^53: alpha =
  9007199254740993 was proved at its binary64 value 2^53; on a polytope whose worst plant is the
  midpoint of an edge (pole -2^53 - 0.38) every check passed [an integer is exact only when binary64
  holds it].
* Containers of the wrong JSON type (``"design": [1]``, ``"lmi": [1]``, ``"limits": [39.2]``, ...)
  ended ``verify`` with an ``AttributeError`` traceback [_data.parse_result checks every object it
  and the readers take for one, naming the field; the plant's dimensions must be JSON integers;
  ``verify._guarded`` and ``scope.derive_scope`` also turn an AttributeError into an inconclusive
  check].

Refuted (passing tests): the same polytope design in the box scope, and with an exact integer bound;
the two sin literals spelled alike; the parameter-dependent document with gamma stored; a pole
exactly on the alpha boundary (exact data: the exact LDL^T refutes LMI (14)); the integer alpha above
2^53 on a single plant (inconclusive: the pole enclosures cannot resolve the 1-unit gap); an input
limit one ulp below the attained ``|u(0)|``; NaN / Infinity / huge decimal literals in the parameter
bounds of the expressions.
"""

from __future__ import annotations

import json
import math
import re
from fractions import Fraction

import cvxpy as cp
import mpmath
import numpy as np
import pytest
from _fixtures import _lists, controller, make_result, modified, spring_chain

from proofs_check import ResultFormatError, Verdict, verify

TWO52 = 2 ** 52
GRID = 200            # poles-grid points: enough for these two-vertex documents, keeps the file fast


def _state_plant(a21: float, a22: float = -1.0) -> dict:
    """One mass on a spring (q = 1, S = 1): A = [[0, 1], [a21, a22]], B = [0; 1], no H-inf channel."""
    return {"A": np.array([[0.0, 1.0], [a21, a22]]), "B": np.array([[0.0], [1.0]]),
            "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 1)), "G": np.zeros((0, 0)),
            "S": np.eye(1), "E": np.zeros((1, 0))}


def _common_lyapunov(loops: list[np.ndarray]) -> np.ndarray:
    """X > I with He(A_cl X) < -t I at every loop, t maximal (cvxpy, Clarabel)."""
    X, t = cp.Variable((2, 2), symmetric=True), cp.Variable()
    cons = [X >> np.eye(2), cp.trace(X) <= 10]
    cons += [A @ X + X @ A.T << -t * np.eye(2) for A in loops]
    cp.Problem(cp.Maximize(t), cons).solve(solver=cp.CLARABEL)
    assert t.value > 0.1
    return (X.value + X.value.T) / 2


def _state_doc(vertices: list[dict], K: np.ndarray, X: np.ndarray, **region) -> dict:
    """A state-feedback synthesis document for exactly the gain K (M = K X; make_result would re-solve
    K = M X^-1, which can differ from K in the last bit), with its gain blocks and Dc = -K."""
    doc = make_result(vertices, "state", X=X, M=K @ X, **region)
    n = vertices[0]["A"].shape[0]
    ctrl, blocks = controller("state", K, vertices[0]["S"], vertices[0]["E"], n // 2, n)
    doc["gain"].update({"K": _lists(K), "K1": _lists(blocks["K1"]), "K2": _lists(blocks["K2"])})
    doc["controller"]["Dc"] = _lists(ctrl["Dc"])
    return doc


def _state_feedback_doc(vertices: list[dict], K: np.ndarray, parametric: dict) -> dict:
    """A synthesis document for the fixed gain K with a common X, plant given by expressions."""
    doc = _state_doc(vertices, K, _common_lyapunov([v["A"] - v["B"] @ K for v in vertices]))
    doc["plant"]["parametric"] = parametric
    return doc


def _unstable(A_cl: np.ndarray) -> bool:
    return bool(np.max(np.linalg.eigvals(A_cl).real) > 1e-3)


# --------------------------------------------------------------------------------------------------
# closed hole: the polytope scope's corners are the binary64 bounds, not the decimal box

K_POLY = np.array([[0.2, 1.0]])          # loop [[0, 1], [e - 0.2, -2]]: stable iff e < 0.2


def _polytope_text(hi_text: str, scope: str | None) -> str:
    """The results document as JSON text: a in [2^52 - 1, hi] (hi written as ``hi_text``),
    A[1][0] = a - 2^52 (an exact integer literal), multi-affine."""
    parametric = {"parameters": {"a": {"min": TWO52 - 1, "max": "__HI__"}},
                  "expressions": {"A": [["0", "1"], [f"a - {TWO52}", "-1"]], "B": [["0"], ["1"]],
                                  "H": [[], []], "C": [], "D": [], "G": []}}
    doc = _state_feedback_doc([_state_plant(-1.0), _state_plant(0.0)], K_POLY, parametric)
    if scope is not None:
        doc["design"]["scope"] = scope
    return json.dumps(doc).replace('"__HI__"', hi_text)


def _polytope_doc(hi_text: str, scope: str | None) -> dict:
    return json.loads(_polytope_text(hi_text, scope))


def test_premise_the_polytope_design_is_honest_for_its_exact_integer_box():
    """Control: with the exact bound 4503599627370496 the entry ranges over [-1, 0], where every loop
    is stable (numpy on a fine grid of the segment, the loop is affine in a), and it is certified."""
    for e in np.linspace(-1.0, 0.0, 101):
        assert not _unstable(_state_plant(e)["A"] - _state_plant(e)["B"] @ K_POLY)
    assert verify(_polytope_doc(str(TWO52), "polytope"), grid_points=GRID).verdict is Verdict.CERTIFIED


def test_the_decimal_upper_bound_in_the_box_scope_is_refused():
    """Control: the box scope widens the decimal bound (Interval.decimal) and sees the loop at 0.4."""
    cert = verify(_polytope_doc("4503599627370496.4", None), grid_points=GRID)
    assert cert.verdict is not Verdict.CERTIFIED
    assert any(c.startswith("lmi") for c in cert.failed)


def test_polytope_scope_at_a_decimal_bound_that_rounds_inward_is_not_certified():
    text = _polytope_text("4503599627370496.4", "polytope")
    assert '"max": 4503599627370496.4}' in text and '"scope": "polytope"' in text
    doc = json.loads(text)
    hi = Fraction("4503599627370496.4")                          # the bound as the document spells it
    assert float(hi) == TWO52 and hi > TWO52
    e = hi - TWO52                                              # A[1][0] = a - 2^52 at a = hi: 2/5
    A = np.array([[0.0, 1.0], [float(e), -1.0]])
    assert _unstable(A - np.array([[0.0], [1.0]]) @ K_POLY)     # eigenvalue -1 + sqrt(1.2) > 0
    cert = verify(doc, grid_points=GRID)
    assert "every plant of the box" in cert.scope                # what it states ...
    assert cert.verdict is not Verdict.CERTIFIED                 # ... is false at a = hi


# --------------------------------------------------------------------------------------------------
# closed hole: lifted atoms shared across different decimal literals with the same binary64 value

K_ATOM = np.array([[0.0, 1.0]])          # loop [[0, 1], [A21, -2]]: unstable as soon as A21 > 0
LIT1, LIT2 = "1e17", "1.00000000000000001e17"     # one binary64 number, two reals (10^17 and 10^17 + 1)


def _atom_doc(lit2: str) -> dict:
    expr = f"-2 + 3*sin({LIT1}*p) - 3*sin({lit2}*p)"
    parametric = {"parameters": {"p": {"min": 1, "max": 2}},
                  "expressions": {"A": [["0", "1"], [expr, "-1"]], "B": [["0"], ["1"]],
                                  "H": [[], []], "C": [], "D": [], "G": []}}
    return _state_feedback_doc([_state_plant(-2.0), _state_plant(-2.0)], K_ATOM, parametric)


def _a21(p: str, lit2: str) -> float:
    """A[1][0] at p with the literals read as the decimals they spell (mpmath, 60 digits)."""
    with mpmath.workdps(60):
        x = mpmath.mpf(p)
        return float(-2 + 3 * mpmath.sin(mpmath.mpf(LIT1) * x) - 3 * mpmath.sin(mpmath.mpf(lit2) * x))


def test_premise_the_same_literal_twice_is_identically_minus_two_and_certified():
    """Control: with one spelling the entry is -2 for every p (the two sines cancel exactly)."""
    assert all(_a21(p, LIT1) == -2.0 for p in ("1", "1.25", "1.5", "2"))
    assert verify(_atom_doc(LIT1), grid_points=GRID).verdict is Verdict.CERTIFIED


def test_atoms_with_different_decimal_literals_are_not_one_coordinate():
    assert float(LIT1) == float(LIT2) and Fraction(LIT2) - Fraction(LIT1) == 1   # two reals, one double
    a21 = _a21("1.5", LIT2)                                     # p = 3/2 is in the box [1, 2]
    assert a21 > 2.0
    A = np.array([[0.0, 1.0], [a21, -1.0]])
    assert _unstable(A - np.array([[0.0], [1.0]]) @ K_ATOM)
    assert verify(_atom_doc(LIT2), grid_points=GRID).verdict is not Verdict.CERTIFIED


def test_atoms_are_shared_by_the_decimal_they_spell():
    """Two spellings of one decimal share a coordinate, two decimals with one binary64 value do not,
    and an exponent of a billion is compared without forming the power of ten."""
    from proofs_check._interval import Interval
    from proofs_check._lifting import Lifter

    def atoms(*texts: str) -> int:
        lifter = Lifter(("p",), {"p": Interval(1.0, 2.0)})
        for t in texts:
            lifter.transform(t)
        return len(lifter.atoms)

    assert atoms("sin(0.10*p)", "sin(1e-1*p) + 1") == 1
    assert atoms("sin(1e17*p)", "sin(1.00000000000000001e17*p)") == 2
    assert atoms("sin(1e-999999999*p)", "sin(0.0*p)", "sin(1e-999999998*p)") == 3
    assert atoms("1/(p + 0.3)", "2/(p + 0.30)") == 1


# --------------------------------------------------------------------------------------------------
# closed hole: a parameter-dependent document claiming ||T||_inf < sqrt(mu) with no H-inf certificate

A_PD = np.array([[0.0, 1.0], [-2.0, -3.0]])     # poles -1, -2; e1^T (sI - A)^-1 e2 = 1 / ((s + 1)(s + 2))
GAMMA_PD = 0.115


def _pd_vertex(b: float, c: float) -> dict:
    """Constant A, disturbance gain b on the velocity, performance output c times the position."""
    return {"A": A_PD, "B": np.array([[0.0], [1.0]]), "H": np.array([[0.0], [b]]),
            "C": np.array([[c, 0.0]]), "D": np.zeros((1, 1)), "G": np.zeros((1, 1)),
            "S": np.eye(1), "E": np.zeros((1, 1))}


def _pd_doc(gamma: float | None) -> dict:
    """Four vertices (H = b e2, C = c e1^T with (b, c) = (1, 0), (0, 1), (0, 0), (0, 0)), the open loop
    (K = 0) and one quadratic alpha = 0 certificate P (A^T P + P A = -I): stability is proved, the
    level mu = 0.115^2 is only stated."""
    doc = make_result([_pd_vertex(1, 0), _pd_vertex(0, 1), _pd_vertex(0, 0), _pd_vertex(0, 0)], "state",
                      K=np.zeros((1, 2)))
    P = np.array([[1.25, 0.25], [0.25, 0.25]])
    assert np.array_equal(A_PD.T @ P + P @ A_PD, -np.eye(2))
    entry = {"family": "alpha", "kind": "quadratic", "param": 0.0, "system": "closed-loop", "P": [_lists(P)]}
    doc["lmi"] = {"certificate": "parameter-dependent", "X": None, "M": None, "mu": GAMMA_PD ** 2,
                  "gamma": gamma, "families": ["alpha"], "parameter_dependent": {"entries": [entry]}}
    return doc


def _pd_norm_at(beta: np.ndarray) -> float:
    """||T||_inf of the plant sum beta_i P_i: b c / ((s + 1)(s + 2)) with b = beta_1, c = beta_2, whose
    peak is at s = 0 (the magnitude decreases with omega): b c / 2."""
    v = [_pd_vertex(1, 0), _pd_vertex(0, 1), _pd_vertex(0, 0), _pd_vertex(0, 0)]
    H = sum(w * x["H"] for w, x in zip(beta, v, strict=True))
    C = sum(w * x["C"] for w, x in zip(beta, v, strict=True))
    return float(abs((C @ np.linalg.solve(-A_PD, H))[0, 0]))


def test_premise_the_same_document_with_gamma_is_refused_by_the_coverage():
    """Control: with gamma stored, pdlf.coverage asks for an hinf entry with mu <= gamma^2, and only it
    fails (the alpha certificate itself is proved)."""
    cert = verify(_pd_doc(GAMMA_PD), grid_points=GRID)
    assert cert.failed == ["pdlf.coverage"] and not cert.inconclusive


def test_a_parameter_dependent_mu_claim_without_certificate_is_not_certified():
    mid = np.array([0.5, 0.5, 0.0, 0.0])                  # a plant of the hull of the stored vertices
    assert _pd_norm_at(mid) == 0.125 > GAMMA_PD
    doc = _pd_doc(None)
    cert = verify(doc, grid_points=GRID)
    assert any(c.id == "hinf.v1" for c in cert.checks)     # the claim ||T||_inf < sqrt(mu) is checked ...
    assert cert.verdict is not Verdict.CERTIFIED           # ... and false at the midpoint of v1 and v2
    assert "pdlf.coverage" in cert.failed


def _hinf_entry(mu: float) -> dict:
    """A quadratic bounded-real entry (its own proof is not what these tests are about)."""
    return {"family": "hinf", "kind": "quadratic", "param": mu, "system": "closed-loop",
            "P": [_lists(np.eye(2))]}


@pytest.mark.parametrize(("gamma", "mu", "entry_mu", "covered"), [
    (None, 0.04, 0.04, True), (None, 0.04, math.nextafter(0.04, 1.0), False),
    (0.2, None, 0.04, True),                  # binary64 0.04 is below the exact square of binary64 0.2,
    (0.2, None, 0.2 ** 2, False),             # which the rounded square 0.04000000000000001 exceeds
    (0.3, 0.04, 0.09, False), (0.3, 0.04, 0.04, True)])      # both stored: the smaller claim
def test_the_coverage_asks_for_the_stated_level_of_gamma_or_mu(gamma, mu, entry_mu, covered):
    """pdlf.coverage alone (the entries' proofs are separate checks): covered iff an hinf entry has
    mu_entry <= gamma^2 and <= mu, compared exactly (fractions)."""
    from fractions import Fraction

    from proofs_check._data import parse_result
    from proofs_check.pdlf import _coverage

    levels = [Fraction(gamma) ** 2] if gamma is not None else []
    levels += [Fraction(mu)] if mu is not None else []
    assert (Fraction(entry_mu) <= min(levels)) is covered          # the expectation, by hand
    doc = _pd_doc(gamma)
    doc["lmi"]["mu"] = mu
    entries = doc["lmi"]["parameter_dependent"]["entries"] + [_hinf_entry(entry_mu)]
    check = _coverage(parse_result(doc), entries)
    assert (check.status.name == "PASS") is covered, check.evidence


# --------------------------------------------------------------------------------------------------
# closed hole: wrong JSON container types end in a traceback

@pytest.fixture(scope="module")
def chain_doc() -> dict:
    return make_result([spring_chain([1.0, 2.0])], "position", alpha=0.1)


def test_premise_the_chain_document_is_certified(chain_doc):
    assert verify(chain_doc, grid_points=GRID).verdict is Verdict.CERTIFIED


WRONG_TYPES = [
    (["design"], [1]),                       # _data.parse_result: design.get
    (["gain"], [1]),                         # _data.parse_result: gain.get
    (["lmi"], [1]),                          # _data.parse_result: lmi.get
    (["plant", "vertices"], [[1]]),          # _data.parse_result: v.get
    (["design", "region"], [1]),             # _data.parse_result: reg.get
    (["design", "limits"], [39.2]),          # limits.parse_limits: raw.get
    (["plant", "parametric"], "x"),          # scope._source: stored.get
    (["plant", "names"], [1]),               # names.expected_measurements: names.get
    (["controller"], [1]),                   # names / equivalence: controller.get
]


@pytest.mark.parametrize(("path", "value"), WRONG_TYPES, ids=lambda x: str(x))
def test_wrong_container_types_are_a_format_error_not_a_traceback(chain_doc, path, value):
    doc = modified(chain_doc, path, value)
    with pytest.raises(ResultFormatError, match=re.escape("$." + ".".join(path))):
        verify(doc, grid_points=GRID)


@pytest.mark.parametrize("value", [2.5, True, "2", None])
def test_a_dimension_that_is_not_an_integer_is_a_format_error(chain_doc, value):
    """int(2.5) would read the plant as q = 2; a bool or a string is not a JSON integer either."""
    with pytest.raises(ResultFormatError, match=re.escape("$.plant.q")):
        verify(modified(chain_doc, ["plant", "q"], value), grid_points=GRID)


# --------------------------------------------------------------------------------------------------
# refuted: NaN / Infinity / huge literals in the expressions' parameter bounds

@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_parameter_bounds_are_not_certified(literal):
    doc = _polytope_doc(str(TWO52), None)
    text = json.dumps(doc).replace(f'"max": {TWO52}', f'"max": {literal}')
    cert = verify(json.loads(text), grid_points=GRID)
    assert cert.verdict is not Verdict.CERTIFIED
    assert "scope.enclosure" in cert.inconclusive


# --------------------------------------------------------------------------------------------------
# refuted: a pole exactly on the alpha boundary; an integer alpha above 2^53 on a single plant

def test_a_pole_exactly_on_the_decay_boundary_is_not_certified():
    """A - B K = [[0, 1], [-2, -3]] has the poles -1 and -2 exactly; alpha = 1 (an exact integer) puts
    -1 on the boundary, so Re s < -1 is false. X = V V^T (V the rational eigenvectors) makes
    He(A_cl X) + 2 X = V diag(0, -2) V^T: singular, not negative definite."""
    v = _state_plant(0.0, 0.0)
    K = np.array([[2.0, 3.0]])
    A_cl = v["A"] - v["B"] @ K
    assert np.allclose(np.sort(np.linalg.eigvals(A_cl).real), [-2.0, -1.0])
    V = np.array([[1.0, 1.0], [-1.0, -2.0]])
    doc = _state_doc([v], K, V @ V.T, alpha=1)
    cert = verify(doc, grid_points=GRID)
    assert cert.verdict is not Verdict.CERTIFIED
    assert "lmi-exact.alpha.v1" in cert.failed


def test_an_integer_alpha_above_two_to_the_53_that_rounds_down_is_not_certified():
    """alpha = 9007199254740993 (JSON integer) reads as the binary64 2^53; the loop
    [[-2^53, 1], [-3/4, -2^53 - 2]] has the poles -2^53 - 1/2 and -2^53 - 3/2, so Re s < -alpha is
    false for the first. LMI (14) holds exactly at 2^53 (X = V V^T) and lmi._harder proves it there
    (it takes every integer literal as exact); only the pole enclosure, which cannot resolve a gap of
    one unit at 2^53, keeps the verdict from certified."""
    S0 = float(2 ** 53)
    A = np.array([[-S0, 1.0], [-0.75, -S0 - 2.0]])
    F = [[Fraction(x) for x in row] for row in A]                # the stored entries, exactly
    lam = -Fraction(2 ** 53) - Fraction(1, 2)
    assert (F[0][0] - lam) * (F[1][1] - lam) - F[0][1] * F[1][0] == 0    # an eigenvalue, exactly
    assert lam > -Fraction(2 ** 53 + 1)                          # outside Re s < -(2^53 + 1)
    v = {"A": A, "B": np.eye(2), "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 2)),
         "G": np.zeros((0, 0)), "S": np.eye(1), "E": np.zeros((1, 0))}
    V = np.array([[1.0, 1.0], [-0.5, -1.5]])
    doc = _state_doc([v], np.zeros((2, 2)), V @ V.T, alpha=1)
    text = json.dumps(doc).replace('"alpha": 1,', '"alpha": 9007199254740993,')
    doc = json.loads(text)
    assert doc["design"]["region"]["alpha"] == 2 ** 53 + 1
    cert = verify(doc, grid_points=GRID)
    assert cert.verdict is not Verdict.CERTIFIED


# --------------------------------------------------------------------------------------------------
# closed hole: the same on a polytope whose worst plant lies between the vertices. Four vertices
# A_i = -2^53 I + F_i with F_1 = [[-a, s], [0, -a - d]], F_2 = F_1^T, F_3 = F_4 = diag(-a, -a - d) (all
# entries exact integers); X = I proves LMI (14) at the binary64 alpha 2^53 exactly (He F_i < 0), the
# vertex poles are 4e6 inside, and the worst plant, the midpoint of v1 and v2 (symmetric, eigenvalue
# -2^53 - 0.38), is not a point of the simplex grid (its edges are sampled at k/111).

A_BIG, D_BIG, S_BIG = 4142136, 20_000_000, 20_000_000


def _big_alpha_vertex(a12: int, a21: int) -> dict:
    A = np.array([[-float(2 ** 53 + A_BIG), float(a12)], [float(a21), -float(2 ** 53 + A_BIG + D_BIG)]])
    assert A[0, 0] == -(2 ** 53 + A_BIG) and A[1, 1] == -(2 ** 53 + A_BIG + D_BIG)     # exact
    return {"A": A, "B": np.eye(2), "H": np.zeros((2, 0)), "C": np.zeros((0, 2)), "D": np.zeros((0, 2)),
            "G": np.zeros((0, 0)), "S": np.eye(1), "E": np.zeros((1, 0))}


def test_an_integer_alpha_above_two_to_the_53_is_proved_at_itself():
    vertices = [_big_alpha_vertex(S_BIG, 0), _big_alpha_vertex(0, S_BIG),
                _big_alpha_vertex(0, 0), _big_alpha_vertex(0, 0)]
    # independent: the midpoint plant is [[-2^53 - a, s/2], [s/2, -2^53 - a - d]] (symmetric); its top
    # eigenvalue -2^53 - a - d/2 + sqrt(d^2 + s^2)/2 is above -(2^53 + 1) iff d^2 + s^2 > (2a + d - 2)^2
    assert D_BIG ** 2 + S_BIG ** 2 > (2 * A_BIG + D_BIG - 2) ** 2
    shifted_mid = np.array([[-A_BIG, S_BIG / 2], [S_BIG / 2, -A_BIG - D_BIG]], dtype=float)
    assert -1.0 < np.linalg.eigvalsh(shifted_mid)[-1] < 0.0       # -0.38: outside Re s < -(2^53 + 1)
    doc = _state_doc(vertices, np.zeros((2, 2)), np.eye(2), alpha=1)
    doc = json.loads(json.dumps(doc).replace('"alpha": 1,', '"alpha": 9007199254740993,'))
    assert doc["design"]["region"]["alpha"] == 2 ** 53 + 1
    assert verify(doc).verdict is not Verdict.CERTIFIED           # the default grid of 2000 points


# --------------------------------------------------------------------------------------------------
# refuted: an input limit one ulp below the attained |u(0)|

def _limit_doc(u1: float) -> dict:
    """B = I (accepted for state feedback), A = 0, K = diag(2, 3), X = I: u = -K x, and with the box
    |x_1(0)| <= 1/4, x_2(0) = 0 the ellipsoid bound sqrt(rho_0 K_1 X K_1^T) = 2 * 1/4 is attained by
    |u_1(0)| at x(0) = [1/4, 0]."""
    v = {"A": np.zeros((2, 2)), "B": np.eye(2), "H": np.zeros((2, 0)), "C": np.zeros((0, 2)),
         "D": np.zeros((0, 2)), "G": np.zeros((0, 0)), "S": np.eye(1), "E": np.zeros((1, 0))}
    doc = _state_doc([v], np.diag([2.0, 3.0]), np.eye(2), alpha=0)
    doc["design"]["limits"] = {"u_max": [u1, 1.0], "initial_state": [0.25, 0.0]}
    return doc


@pytest.mark.parametrize(("literal", "exact"), [(2 ** 53, True), (2 ** 53 + 1, False), (3, True),
                                              (2 ** 60, True), (2 ** 60 + 1, False)])
def test_an_integer_region_parameter_is_exact_only_when_binary64_holds_it(literal, exact):
    """The alpha the LMIs are proved at is the literal itself when it is a binary64 number, else a
    number beyond it on the harder side (larger alpha, smaller radius): never a weaker region."""
    from fractions import Fraction

    from proofs_check._data import parse_result
    from proofs_check.lmi import region_families

    doc = make_result([spring_chain([1.0])], "position", alpha=0.1)
    doc["design"]["region"] = {"alpha": literal, "radius": literal}
    params = dict(region_families(parse_result(doc)))
    if exact:
        assert Fraction(params["alpha"]) == literal == Fraction(params["radius"])
    else:
        assert Fraction(params["alpha"]) > literal > Fraction(params["radius"])


def test_premise_a_limit_above_the_attained_input_is_certified():
    assert verify(_limit_doc(0.6), grid_points=GRID).verdict is Verdict.CERTIFIED


def test_a_limit_one_ulp_below_the_attained_input_is_not_certified():
    u1 = math.nextafter(0.5, 0.0)
    x0 = np.array([0.25, 0.0])                        # a corner of the stated initial box
    assert abs((-np.diag([2.0, 3.0]) @ x0)[0]) == 0.5 > u1       # |u_1(0)| exceeds the claimed limit
    cert = verify(_limit_doc(u1), grid_points=GRID)
    assert cert.verdict is not Verdict.CERTIFIED
    assert "limits.u1.proof" in cert.failed + cert.inconclusive
