"""Red team, fifth pass: the realized loop of an ill-conditioned velocity controller, the H-infinity
bracket at the ends of the binary64 range, and decimal literals in the input-limit set.

Equation numbers refer to the paper in ``../shared/paper/``. Every expectation is computed here,
independently of proofs_check, in closed form, with SLICOT ``AB13DD`` and mpmath (40 digits), or in
exact rational arithmetic (``fractions``):

* ``G(s) = w^2 / ((s + a)^2 + w^2)`` -- the oscillator ``A = [[-a, w], [-w, -a]]``, ``B = [0; w]``,
  ``C = [1, 0]`` -- has ``|G(j omega)|^2 = w^4 / ((a^2 + w^2 - omega^2)^2 + 4 a^2 omega^2)``, whose
  maximum over ``omega^2 = w^2 - a^2`` is ``w^2 / (4 a^2)``: ``||G||_inf = w / (2 a)`` exactly, for the
  binary64 numbers ``a`` and ``w`` themselves (``a < w / sqrt(2)``);
* ``G(s) = b c / (s + 1)`` has ``||G||_inf = |b c|`` (at omega = 0);
* the state-feedback input ``u = -K x`` at ``t = 0`` is ``-K x(0)``, so a box ``|x_1(0)| <= b``
  contains an initial state with ``|u(0)| = b |K_1|``;
* the realized loop is wired here from the STORED controller matrices (docs/results-format.md); an
  attained ``|T(j w)|`` above gamma (mpmath at AB13DD's peak frequency) proves ``||T||_inf > gamma``.

Holes found by this pass, all closed (what closed each is in brackets at its end):

* Verdict level: velocity feedback with two inputs and ``K3 = [[1, 1], [1, 1 + 1e-6]]`` (cond 4e6),
  ``gamma`` 5e-9 above the design loop's norm (LMI (12) proved). The stored ``Bc`` moved by 1.5e-7 ..
  3e-7 of its norm (the solve ``K1, K2 = K3^-1 ...`` makes ``equivalence.controller`` admit
  ``2 c N u cond(K3)`` ~ 2e-7, and ``similarity``, ``tf``, ``trajectory`` scale with it) gives a stable
  realized loop whose ``||T_wz||_inf`` is 2.5e-8 .. 2.5e-7 above gamma, and the document is
  CERTIFIED, for ``S = I``, for the quarter-car ``S = [[1, -1], [0, 1]]``, and with ``E != 0``
  (``y_m = [v; w]``). Only the design loop's norm is proved (``lmi``, ``hinf.v*``); the realized loop
  -- what controller.mat implements -- had its eigenvalues proved (``poles.realized.v*``) but not its
  norm [``hinf.realized.v*``: the implemented loop's own certified norm and its grid twin].
* ``hinf_norm`` returns a bracket ``[value, (1 + rtol) value]`` that does not contain the norm of an
  oscillator at 1e+-140 rad/s (relative error 5e-6 .. 1.2e-3 against rtol = 1e-9), and ``[0, 0]``
  (method "trivial") for ``1e160 / (s + 1)`` and ``1e-180 / (s + 1)``: sigma_max^2 overflows or
  underflows and a first level ``<= 0`` is taken as the zero system (``1e-160 / (s + 1)``, in the
  subnormal range, gets ``[9.99994e-161, 9.99994e-161 (1 + 1e-9)]``). ``check_hinf`` then passes
  ``hinf.v1: ||T_wz||_inf < gamma`` for a gamma below the norm. Its twin ``hinf-grid.v1`` fails on
  every such loop tried, so the family (and the verdict) was not green -- tested below [the bracket
  and the grid twin work on the system scaled exactly by powers of two in frequency and magnitude; a
  first level of 0 certifies 0 only for B = 0 or C = 0 with D = 0].
* ``hinf_norm`` raises (``OverflowError`` / ``ValueError: math domain error``) a little further out
  (an oscillator at 1e+-160 rad/s, ``1 / (s + 1e160)``) instead of returning an uncertified bracket;
  :func:`proofs_check.verify` guards the family into an inconclusive check, other callers
  (``lmifb analyze``'s worst-case search) get the traceback [the scaling, and a float-range failure
  inside the method returns an uncertified bracket: value 0, rtol inf, stability undecided].

Refuted (passing tests): hard systems inside the range (non-minimal realizations with a hidden mode
at the peak, repeated singular values with and without D, a supremum at infinity that is never
attained, poles 1e-11 and 1e-13 from the axis, a sharp resonance with a tiny residue at 1e5 rad/s;
zeta = 1e-15 certifies nothing) are bracketed; ``value`` stays a lower bound even where the upper end
is wrong; each input's limit is compared with that input's bound (two inputs, a zero-width interval
of the box); a decimal box bound that binary64 rounds inward (``0.7`` reads as
``0.69999999999999995559``) on a loop whose limit is attained at t = 0 exactly between the two -- the
proof's final ``4 eps u_max`` of tolerance is wider than any half-ulp rounding of ``b`` or ``u_max``,
so the limit check is inconclusive, never a pass.
"""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.linalg
import slycot
from _fixtures import controller, make_result

from proofs_check import Status, Verdict, verify
from proofs_check.hinf import check_hinf, hinf_norm

# --- H-infinity: the ends of the binary64 range ------------------------------------------------------

def _oscillator(w: float, zeta: float = 0.1):
    A = np.array([[-zeta * w, w], [-w, -zeta * w]])
    return A, np.array([[0.0], [w]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))


def _oscillator_norm(A: np.ndarray) -> Fraction:
    """``w / (2 a)`` of the stored binary64 entries (module docstring)."""
    a, w = Fraction(float(-A[0, 0])), Fraction(float(A[0, 1]))
    assert Fraction(float(-A[1, 0])) == w and Fraction(float(-A[1, 1])) == a and 2 * a * a < w * w
    return w / (2 * a)


def _first_order(b: float, c: float):
    return np.array([[-1.0]]), np.array([[b]]), np.array([[c]]), np.zeros((1, 1))


def _bracket_contains(system, true: Fraction) -> bool:
    h = hinf_norm(*system)
    if not math.isfinite(h.rtol):
        return True                                 # nothing certified: nothing false
    upper = Fraction(h.value) * (1 + Fraction(h.rtol))
    return Fraction(h.value) <= true <= upper


@pytest.mark.parametrize("w", [1e100, 1e-100, 1e130, 1e-130])
def test_premise_the_oscillator_norm_is_bracketed_inside_the_range(w):
    system = _oscillator(w)
    assert _bracket_contains(system, _oscillator_norm(system[0]))


@pytest.mark.parametrize("w", [1e140, 1e150, 1e-140, 1e-150])
def test_the_bracket_of_an_oscillator_at_the_end_of_the_range_contains_its_norm(w):
    system = _oscillator(w)
    true = _oscillator_norm(system[0])
    assert abs(true - 5) < Fraction(1, 10**12)     # premise: zeta = 0.1 gives 1 / (2 zeta) = 5
    assert _bracket_contains(system, true)


@pytest.mark.parametrize("b", [1e70, 1e-70])
def test_premise_a_large_or_small_gain_is_bracketed(b):
    assert _bracket_contains(_first_order(b, b), Fraction(b) * Fraction(b))


@pytest.mark.parametrize("b", [1e80, 1e-80, 1e-90])
def test_a_gain_whose_square_leaves_the_range_is_not_bracketed_at_zero(b):
    assert _bracket_contains(_first_order(b, b), Fraction(b) * Fraction(b))


@pytest.mark.parametrize("b", [1e80, 1e-80, 1e-90])
def test_the_value_stays_a_lower_bound_there(b):
    """Refuted for the lower end of the bracket: ``value`` never exceeds the norm (what ``lmifb
    analyze``'s worst-case search relies on)."""
    assert Fraction(hinf_norm(*_first_order(b, b)).value) <= Fraction(b) * Fraction(b)


_BELOW_TRUE = [(_oscillator(1e140), 4.99999), (_oscillator(1e-150), 4.99999),
               (_first_order(1e80, 1e80), 1.0)]


@pytest.mark.parametrize("system, gamma", _BELOW_TRUE)
def test_hinf_check_never_passes_a_gamma_below_the_norm(system, gamma):
    true = (_oscillator_norm(system[0]) if system[0].shape == (2, 2) else
            abs(Fraction(float(system[1][0, 0])) * Fraction(float(system[2][0, 0]))))
    assert Fraction(gamma) < true                  # premise: the claim ||T|| < gamma is false
    vertex = next(c for c in check_hinf([system], gamma) if c.id == "hinf.v1")
    assert vertex.status is not Status.PASS


@pytest.mark.parametrize("system, gamma", _BELOW_TRUE)
def test_the_family_is_not_green_on_those_loops(system, gamma):
    """Refuted at the family level: the grid twin ``hinf-grid.v1`` fails on each of them, so the
    ``hinf`` checks of the vertex are never all passed (the verdict cannot be certified by them)."""
    checks = check_hinf([system], gamma)
    assert not all(c.status is Status.PASS for c in checks)


@pytest.mark.parametrize("system", [_oscillator(1e160), _oscillator(1e-160),
                                    (np.array([[-1e160]]), np.array([[1.0]]), np.array([[1.0]]),
                                     np.zeros((1, 1)))], ids=["osc-1e160", "osc-1e-160", "pole-1e160"])
def test_hinf_norm_does_not_raise_at_the_end_of_the_range(system):
    h = hinf_norm(*system)
    true = (_oscillator_norm(system[0]) if system[0].shape == (2, 2) else
            Fraction(1) / Fraction(float(-system[0][0, 0])))
    assert _bracket_contains(system, true) or not math.isfinite(h.rtol)


def _hard_systems() -> dict:
    osc = _oscillator
    R = np.array([[0.6, -0.8], [0.8, 0.6]])                       # orthogonal: repeated singular values
    twin = scipy.linalg.block_diag(osc(2.0, 1e-5)[0], osc(2.0, 1e-5)[0])
    B2 = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 0.0], [0.0, 2.0]])
    return {
        # non-minimal: an uncontrollable, an unobservable lightly damped mode at the peak frequency
        "hidden-mode-at-the-peak": (scipy.linalg.block_diag(osc(1.0, 1e-3)[0], osc(1.0, 1e-9)[0]),
                                    [[0], [1], [0], [0]], [[1, 0, 1, 0]], [[0]]),
        "unobservable-twin": (scipy.linalg.block_diag(osc(1.0, 1e-3)[0], osc(1.0 + 1e-9, 1e-3)[0]),
                              [[0], [1], [0], [1]], [[1, 0, 0, 0]], [[0]]),
        "repeated-singular-values": (twin, B2, np.kron(R, [[1.0, 0.0]]), np.zeros((2, 2))),
        "repeated-singular-values-and-D": (twin, B2, np.kron(R, [[1.0, 0.0]]), 1e4 * R),
        # D != 0, |G(j w)| increasing to its supremum |D| at w -> infinity, never attained
        "peak-at-infinity": ([[-1.0]], [[1.0]], [[-1.0]], [[1.0]]),
        "peak-at-infinity-mimo": (np.diag([-1.0, -2.0]), np.eye(2), -np.array([[1, 0.5], [0.5, 2]]),
                                  np.eye(2)),
        "near-axis-1e-11": (*osc(1e3, 1e-11)[:3], [[0]]),
        "near-axis-1e-13": (*osc(1e3, 1e-13)[:3], [[0]]),
        # a sharp resonance with a tiny residue far above two broad ones
        "sharp-tiny-residue-at-1e5": (scipy.linalg.block_diag(osc(1.0, 0.5)[0], osc(1e5, 1e-10)[0],
                                                              osc(1e6, 0.5)[0]),
                                      [[0], [1], [0], [1e-9], [0], [1]], [[1, 0, 1, 0, 1, 0]], [[0]]),
        "near-axis-1e-15": (*osc(1e3, 1e-15)[:3], [[0]]),
    }


@pytest.mark.parametrize("name", list(_hard_systems()))
def test_hard_systems_inside_the_range_are_bracketed(name):
    """Refuted: SLICOT's AB13DD peak, refereed in mpmath (``test_redteam_hinf``), lies in the certified
    bracket; a loop whose stability cannot be decided (zeta = 1e-15) certifies nothing (rtol inf)."""
    from test_redteam_hinf import _assert_certified_bracket

    A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in _hard_systems()[name])
    h = hinf_norm(A, B, C, D)
    if name == "near-axis-1e-15":
        assert h.stability != "stable" or not math.isfinite(h.rtol)
        return
    _assert_certified_bracket(A, B, C, D)


# --- input limits: decimal bounds of the initial set --------------------------------------------------

#: |u(0)| = 0.7 K_1 at x(0) = (0.7, 0): above 1 for the decimal 0.7, below 1 for its binary64 value.
K1 = 1.4285714285714286
B_TEXT = "0.7"


def _limits_document(u_max_text: str) -> dict:
    """State feedback on ``d'' = -d' + u`` with ``X = [[1, -1/2], [-1/2, 5/4]]`` (``X^-1 =
    [[5/4, 1/2], [1/2, 1]]``, det 1) and ``K = k [5/4, 1/2]``: ``M = K X = [k, 0]`` and the LMI
    ``He(A X - B M) = [[-1, 7/4 - k], [7/4 - k, -5/2]] < 0`` for ``k = 4 K1 / 5``. ``K`` is parallel to
    ``e_1^T X^-1``, so the ellipsoid bound ``b sqrt((X^-1)_11 K X K^T)`` equals ``b |K_1|``, the input at
    t = 0 (up to the rounding of ``K_2``, second order). The limits are written as JSON text."""
    v = {"A": np.array([[0.0, 1.0], [0.0, -1.0]]), "B": np.array([[0.0], [1.0]]),
         "H": np.array([[0.0], [1.0]]), "C": np.array([[1.0, 0.0]]), "D": np.zeros((1, 1)),
         "G": np.zeros((1, 1)), "S": np.eye(1), "E": np.zeros((1, 1))}
    X = np.array([[1.0, -0.5], [-0.5, 1.25]])
    K = np.array([[K1, 0.4 * K1]])
    doc = make_result([v], "state", X=X, M=K @ X)
    doc["gain"].update({"K": K.tolist(), "K1": [[K1]], "K2": [[0.4 * K1]]})
    doc["controller"]["Dc"] = (-K).tolist()
    limits = f'"limits": {{"u_max": [{u_max_text}], "initial_state": [{B_TEXT}, 0]}}'
    text = json.dumps(doc).replace('"limits": null', limits)
    return json.loads(text)


def test_premise_the_limit_document_is_certified_with_room():
    doc = _limits_document("1.01")
    assert Fraction("1.01") > Fraction(B_TEXT) * Fraction(K1)          # the claim is true
    assert verify(doc).verdict is Verdict.CERTIFIED


def test_a_decimal_box_bound_that_rounds_inward_does_not_prove_the_limit():
    doc = _limits_document("1")
    # the claim |u(t)| <= 1 on |x_1(0)| <= 0.7 is false: x(0) = (0.7, 0) gives |u(0)| = 0.7 K1 > 1 ...
    assert Fraction(B_TEXT) * Fraction(K1) > 1
    # ... while the binary64 box bound reads below 0.7 and would give a bound below 1
    assert Fraction(float(B_TEXT)) * Fraction(K1) < 1
    cert = verify(doc)
    proof = next(c for c in cert.checks if c.id == "limits.u1.proof")
    assert proof.status is not Status.PASS
    assert cert.verdict is not Verdict.CERTIFIED


# --- the realized loop of a velocity controller with an ill-conditioned K3 ----------------------------

_CANONICAL = (np.eye(2), np.zeros((2, 1)))
_QUARTER_CAR_S = np.array([[1.0, -1.0], [0.0, 1.0]])
_KINEMATICS = {"S=I": _CANONICAL, "S!=I": (_QUARTER_CAR_S, np.zeros((2, 1))),
               "S!=I,E!=0": (_QUARTER_CAR_S, np.array([[0.0], [-1.0]]))}


def _velocity_design(kinematics: str, delta: float = 5e-9, eta: float = 1e-10) -> dict:
    """Velocity feedback on a two-mass chain ``d' = S v + E w`` with two force inputs and an
    ill-conditioned ``K3 = [[1, 1], [1, 1 + 1e-6]]`` (cond 4e6), ``K1 = K2 = I``; ``X`` is the
    stabilizing solution of the bounded-real Riccati equation of the design loop at
    ``mu = ||T||^2 (1 + 2 delta)`` with ``eta I`` added (so LMI (12) holds with margin ``eta``):
    gamma is ``||T||`` of the design loop to a relative 5e-9."""
    S, E = _KINEMATICS[kinematics]
    Kst, Cd = np.array([[4.0, -2.0], [-2.0, 4.0]]), 0.5 * np.eye(2)
    v = {"A": np.block([[np.zeros((2, 2)), S], [-Kst, -Cd]]),
         "B": np.vstack([np.zeros((2, 2)), np.eye(2)]), "H": np.vstack([E, [[0.0], [1.0]]]),
         "C": np.array([[1.0, 0.0, 0.0, 0.0]]), "D": np.zeros((1, 2)), "G": np.zeros((1, 1)),
         "S": S, "E": E}
    K3 = np.array([[1.0, 1.0], [1.0, 1.0 + 1e-6]])
    K = np.hstack([K3, K3, -K3])                                     # Eq. (41) with K1 = K2 = I
    Aa = np.block([[v["A"], np.zeros((4, 2))], [np.zeros((2, 6))]])
    Acl = Aa - np.vstack([v["B"], -np.eye(2)]) @ K
    Ha, Ca = np.vstack([v["H"], np.zeros((2, 1))]), np.hstack([v["C"], np.zeros((1, 2))])
    mu = _ab13dd(Acl, Ha, Ca)[0] ** 2 * (1 + 2 * delta)
    Q, R = Ca.T @ Ca, Ha @ Ha.T / mu + eta * np.eye(6)
    _, Z, _ = scipy.linalg.schur(np.block([[Acl.T, Q], [-R, -Acl]]), sort="lhp")
    X = Z[6:, :6] @ np.linalg.inv(Z[:6, :6])
    X = (X + X.T) / 2
    doc = make_result([v], "velocity", X=X, M=K @ X, mu=float(mu))
    doc["design"]["objective"], doc["lmi"]["families"] = "hinf", ["hinf"]
    ctrl, blocks = controller("velocity", K, S, E, 2, 4)
    doc["gain"].update({"K": K.tolist(), **{k: b.tolist() for k, b in blocks.items()}})
    doc["controller"].update({k: np.asarray(ctrl[k]).tolist() for k in ("Ac", "Bc", "Cc", "Dc")})
    return doc


def _ab13dd(A, H, C):
    n, p, ny = A.shape[0], H.shape[1], C.shape[0]
    return slycot.ab13dd("C", "I", "N", "Z", n, p, ny, A, np.eye(n), H, C, np.zeros((ny, p)))


def _realized_loop(doc: dict):
    """Plant + STORED controller (docs/results-format.md: ``g' = Ac g + Bc y_m``, ``u = Cc g + Dc y_m``,
    ``y_m = [v; w]``, the ``w`` part only when ``E != 0``); state ``[x; g]``."""
    v = doc["plant"]["vertices"][0]
    A, B, H, C = (np.array(v[k], float) for k in "ABHC")
    Ac, Bc, Cc, Dc = (np.array(doc["controller"][k], float) for k in ("Ac", "Bc", "Cc", "Dc"))
    Px = np.hstack([np.zeros((2, 2)), np.eye(2)])                   # v
    Pw = np.zeros((2, 1))
    if np.any(np.array(doc["plant"]["E"], float)):
        Px, Pw = np.vstack([Px, np.zeros((1, 4))]), np.array([[0.0], [0.0], [1.0]])
    return (np.block([[A + B @ Dc @ Px, B @ Cc], [Bc @ Px, Ac]]), np.vstack([H + B @ Dc @ Pw, Bc @ Pw]),
            np.hstack([C, np.zeros((1, 2))]))


def _mp_gain(A, H, C, w) -> mpmath.mpf:
    """``|C (j w I - A)^-1 H|`` in mpmath (40 digits, the float entries taken exactly)."""
    with mpmath.workdps(40):
        n = A.shape[0]
        R = mpmath.matrix([[(mpmath.mpc(0, w) if i == j else 0) - mpmath.mpf(float(A[i, j]))
                            for j in range(n)] for i in range(n)])
        x = mpmath.lu_solve(R, mpmath.matrix([float(h) for h in H[:, 0]]))
        return abs(mpmath.fsum(mpmath.mpf(float(C[0, i])) * x[i] for i in range(n)))


#: relative size of the change of the stored Bc (equivalence.controller admits about 2e-7 here)
_FORGERY = {"S=I": 3e-7, "S!=I": 3e-7, "S!=I,E!=0": 1.5e-7}


def _forged_velocity_design(kinematics: str) -> dict:
    """The stored Bc moved by ``_FORGERY`` of its norm along the gradient of the realized loop's norm
    (slycot, forward differences): the attacker's choice, not the checker's."""
    doc = _velocity_design(kinematics)
    Bc = np.array(doc["controller"]["Bc"])
    base, h = _ab13dd(*_realized_loop(doc))[0], 1e-6 * np.linalg.norm(Bc)
    grad = np.zeros_like(Bc)
    for idx in np.ndindex(Bc.shape):
        probe = copy.deepcopy(doc)
        probe["controller"]["Bc"] = (Bc + h * (np.arange(Bc.size) == np.ravel_multi_index(idx, Bc.shape))
                                     .reshape(Bc.shape)).tolist()
        grad[idx] = (_ab13dd(*_realized_loop(probe))[0] - base) / h
    step = _FORGERY[kinematics] * np.linalg.norm(Bc) * grad / np.linalg.norm(grad)
    doc["controller"]["Bc"] = (Bc + step).tolist()
    return doc


@pytest.mark.parametrize("kinematics", list(_KINEMATICS))
def test_premise_the_velocity_design_is_certified_and_its_realized_loop_within_gamma(kinematics):
    doc = _velocity_design(kinematics)
    gamma = doc["lmi"]["gamma"]
    norm, _ = _ab13dd(*_realized_loop(doc))
    assert norm < gamma * (1 - 1e-9)
    assert verify(doc).verdict is Verdict.CERTIFIED


@pytest.mark.parametrize("kinematics", list(_KINEMATICS))
def test_a_realized_loop_above_gamma_is_not_certified(kinematics):
    doc = _forged_velocity_design(kinematics)
    gamma = doc["lmi"]["gamma"]
    A, H, C = _realized_loop(doc)
    _, w = _ab13dd(A, H, C)
    assert np.all(np.linalg.eigvals(A).real < 0)                   # the realized loop is stable ...
    assert _mp_gain(A, H, C, float(w)) > mpmath.mpf(gamma) * (1 + mpmath.mpf(10) ** -8)   # ... above gamma
    cert = verify(doc)
    assert cert.verdict is not Verdict.CERTIFIED
    assert any(c.startswith("hinf.realized.v") for c in cert.failed)   # closed by the realized-loop norm


def _two_input_limits_document(u_max: list[float]) -> dict:
    """Two actuators on one mass (``B = [[0, 0], [1, 1]]``), the same ``X`` as above and
    ``K = [0.4; 0.8] [5/4, 1/2]``: each row is parallel to ``e_1^T X^-1``, so input i's ellipsoid
    bound over ``|x_1(0)| <= 1/2, x_2(0) = 0`` (a zero-width interval) is attained at t = 0:
    ``sup_t |u_i(t)| = |K_i1| / 2``, i.e. 1/4 and 1/2."""
    v = {"A": np.array([[0.0, 1.0], [0.0, -1.0]]), "B": np.array([[0.0, 0.0], [1.0, 1.0]]),
         "H": np.array([[0.0], [1.0]]), "C": np.array([[1.0, 0.0]]), "D": np.zeros((1, 2)),
         "G": np.zeros((1, 1)), "S": np.eye(1), "E": np.zeros((1, 1))}
    X = np.array([[1.0, -0.5], [-0.5, 1.25]])
    K = np.array([[0.5, 0.2], [1.0, 0.4]])
    doc = make_result([v], "state", X=X, M=K @ X)
    doc["gain"].update({"K": K.tolist(), "K1": K[:, :1].tolist(), "K2": K[:, 1:].tolist()})
    doc["controller"]["Dc"] = (-K).tolist()
    doc["design"]["limits"] = {"u_max": u_max, "initial_state": [0.5, 0]}
    return doc


@pytest.mark.parametrize("u_max", [[0.3, 0.6], [0.26, 0.51], [0.6, 0.3], [0.3, 0.45], [0.24, 0.6]])
def test_each_input_limit_is_its_own_claim(u_max):
    """Refuted: the limit of input i is compared with input i's bound, in the stated order (a swapped
    pair, a limit below the input at t = 0 on either input, is not certified)."""
    doc = _two_input_limits_document(u_max)
    attained = [abs(Fraction(row[0])) / 2 for row in doc["gain"]["K"]]       # |u_i(0)| at x(0) = (1/2, 0)
    true = all(Fraction(u) >= a for u, a in zip(u_max, attained, strict=True))
    assert (verify(doc).verdict is Verdict.CERTIFIED) is true
