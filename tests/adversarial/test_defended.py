"""Attacks that ``proofs_check`` / ``lmifb`` correctly defend (regression tests; they pass).

Every test states the attack and establishes the truth independently (numpy eigenvalues, mpmath,
dense sampling written here); the product must then refuse the false claim or, where the claim is
true, certify it. Complements ``tests/proofs_check/test_scope.py`` (issues 10 and 16).
"""

from __future__ import annotations

import copy
import functools
import json
import math
import random
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from _adv_common import (
    checker_vertices,
    evaluate,
    one_mass,
    parametric,
    position_hinf,
    position_loop_abscissa,
    scoped_document,
    with_expression,
)
from _fixtures import make_result, quarter_car, solve_lmis

from proofs_check import verify as _verify_full
from proofs_check._check import Status, Verdict
from proofs_check._data import ResultFormatError
from proofs_check._interval import Interval, IntervalError, cos, exp, power, power_int, sin, sqrt
from proofs_check.scope import canonical_sha256

mpmath.mp.prec = 200


def verify(doc, **kw):
    """proofs_check.verify with a smaller simplex grid (sampled evidence only; keeps the suite fast)."""
    kw.setdefault("grid_points", 200)
    return _verify_full(doc, **kw)


# ================================================================ interval enclosures against mpmath
def _random_interval(rng: random.Random) -> Interval:
    kind = rng.random()
    if kind < 0.4:
        a = rng.uniform(-10, 10)
    elif kind < 0.6:
        a = rng.choice([-1, 1]) * 10 ** rng.uniform(-300, 2)
    elif kind < 0.8:
        a = rng.uniform(-700, 700)
    else:
        a = rng.uniform(-1e6, 1e6)
    width = rng.choice([0.0, 5e-324, abs(a) * 2.2e-16, rng.uniform(0, 1), rng.uniform(0, 7)])
    return Interval(a, a + width)


def _image(f, x: Interval, critical) -> tuple:
    points = [mpmath.mpf(x.lo), mpmath.mpf(x.hi)] + [c for c in critical if x.lo <= c <= x.hi]
    values = [f(p) for p in points]
    return min(values), max(values)


@pytest.mark.parametrize("seed", range(4))
def test_sin_cos_sqrt_exp_power_enclosures_contain_the_mpmath_image(seed):
    """The enclosures of proofs_check._interval contain the exact image (extrema included) for
    arguments whose results stay normal (underflow is an open attack, test_open_attacks)."""
    rng = random.Random(seed)
    for _ in range(300):
        x = _random_interval(rng)
        if abs(x.hi) < 1e7:
            ks = range(math.floor(x.lo / math.pi) - 1, math.floor(x.hi / math.pi) + 2)
            crit = [mpmath.pi * k + mpmath.pi / 2 for k in ks] + [mpmath.pi * k for k in ks]
            for f, mf in ((sin, mpmath.sin), (cos, mpmath.cos)):
                lo, hi = _image(mf, x, crit)
                y = f(x)
                assert y.lo <= lo and hi <= y.hi, (f.__name__, x, y, lo, hi)
        if -700 < x.lo and x.hi < 700:
            lo, hi = _image(mpmath.exp, x, [])
            y = exp(x)
            assert y.lo <= lo and hi <= y.hi, ("exp", x, y)
        if x.lo >= 0:
            lo, hi = _image(mpmath.sqrt, x, [])
            y = sqrt(x)
            assert y.lo <= lo and hi <= y.hi, ("sqrt", x, y)
        k = rng.randint(-5, 7)
        if (k >= 0 or not x.contains_zero()) and max(abs(x.lo), abs(x.hi)) < 1e30:
            try:
                y = power_int(x, k)
            except IntervalError:
                continue
            lo, hi = _image(lambda t, k=k: mpmath.power(t, k), x, [mpmath.mpf(0)] if k > 0 else [])
            assert y.lo <= lo and hi <= y.hi, ("power_int", k, x, y)
        if 1e-3 < x.lo and x.hi < 1e3:
            e = rng.choice([0.5, 2.5, -1.5, 1 / 3])
            lo, hi = _image(lambda t, e=e: mpmath.power(t, e), x, [])
            y = power(x, Interval.point(e))
            assert y.lo <= lo and hi <= y.hi, ("power", e, x, y)


def test_division_and_domain_errors_are_refused_not_guessed():
    with pytest.raises(IntervalError):
        Interval(1.0, 2.0) / Interval(-0.0, 1.0)       # negative zero is still zero
    with pytest.raises(IntervalError):
        sqrt(Interval(-5e-324, 1.0))
    with pytest.raises(IntervalError):
        exp(Interval(0.0, 710.0))                        # overflow at a corner
    assert sin(Interval(1e300, 1e300)).lo >= -1 and cos(Interval(-1e22, 1e22)) == Interval(-1.0, 1.0)


# ================================================================ disguised non-affinity
BOX = {"p": {"min": 0.5, "max": 2.0}}
DISGUISES = ["(p**0.5)**2", "p*(1/p)*p", "sin(p)**2 + cos(p)**2 + p",
             "2 - 40*sin(8*pi*p)**2", "2 - 40*exp(-((p - 1.3)/0.01)**2)", "1/(p - 0.45)",
             "(p + 1e17) - 1e17 + 1"]


def _box_corner_design(k_expr: str, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """X, M solved at the plants of the two box corners (the naive, unsound vertex set)."""
    corners = [one_mass(float(evaluate(k_expr, {"p": p})), 0.5) for p in (0.5, 2.0)]
    X, M, _ = solve_lmis(corners, "position", alpha=alpha)
    return X, M


def _dense_worst(K: np.ndarray, k_expr: str) -> float:
    """Largest real part of the design loop over a dense sweep of the box (batched numpy eig)."""
    p = np.concatenate([np.linspace(0.5, 2.0, 3001), [1.3, 1.29, 1.31]])
    k = np.broadcast_to(evaluate(k_expr, {"p": p}), p.shape)
    A = np.zeros((p.size, 3, 3))
    A[:, 0, 1], A[:, 1, 0], A[:, 1, 1], A[:, 1, 2] = 1.0, -k, -0.5, 1.0
    A[:, 2, :] = -K[0]
    return float(np.max(np.linalg.eigvals(A).real))


@pytest.mark.parametrize("k_expr", DISGUISES)
def test_disguised_entries_never_certify_a_false_region(k_expr):
    """X, M from the box corners, stored with the checker's own vertices (so the consistency check
    cannot be what refuses): certified only if a dense independent sweep of the box agrees."""
    alpha = 0.2
    par = parametric(BOX, k=k_expr, c="0.5")
    try:
        vertices = checker_vertices(par)
    except Exception:          # the stub cannot be enclosed: nothing to forge
        pytest.skip("no enclosure")
    X, M = _box_corner_design(k_expr, alpha)
    doc = make_result(vertices, "position", alpha=alpha, X=X, M=M, parametric=par)
    cert = verify(doc, exact=False)
    worst = _dense_worst(np.array(doc["gain"]["K"]), k_expr)
    if cert.verdict is Verdict.CERTIFIED:
        assert worst < -alpha, f"certified but the plant leaves the region (max Re {worst})"


def test_the_disguise_list_contains_real_violations():
    """Meta-check: the list above is an attack, not only controls (some naive designs are wrong)."""
    violated = 0
    for k_expr in ("2 - 40*sin(8*pi*p)**2", "2 - 40*exp(-((p - 1.3)/0.01)**2)"):
        X, M = _box_corner_design(k_expr, 0.2)
        violated += _dense_worst(M @ np.linalg.inv(X), k_expr) > -0.2
    assert violated == 2


@pytest.mark.parametrize("s_expr", ["1 + 0*p", "(p/p)"])
def test_kinematic_rows_depending_on_a_parameter_in_disguise_are_refused(s_expr):
    """d' = S(p) v: refused even when S does not really vary (conservative: the realized controller
    uses one S)."""
    par = parametric(BOX, k="2", c="0.5", s=s_expr)
    doc = scoped_document(par, alpha=0.2)
    cert = verify(doc, exact=False)
    assert cert.verdict is not Verdict.CERTIFIED
    kin = next(c for c in cert.checks if c.id == "scope.kinematics")
    assert kin.status is Status.FAIL


@pytest.mark.parametrize("text", ["1e308*p*10", "exp(800*p)", "p/(p - 1)", "sqrt(p - 1)",
                                  "(p - 1)**0.5", "sin(1e300*p)*1e300*1e300"])
def test_overflow_poles_and_domain_errors_in_the_box_are_never_certified(text):
    doc = with_expression(scoped_document(parametric(BOX, k="p", c="0.5"), alpha=0.2), "A", 1, 0,
                          f"-({text})")
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


def test_sin_of_a_huge_argument_is_enclosed_by_the_whole_range():
    vertices = checker_vertices(parametric(BOX, k="2 + sin(1e300*p)", c="0.5"))
    ks = sorted({-v["A"][1, 0] for v in vertices})
    assert ks[0] <= 1.0 and ks[-1] >= 3.0


@pytest.mark.parametrize("bounds", [(2.0, math.nextafter(2.0, 3.0)), (-0.0, 0.0)])
def test_degenerate_intervals_stay_certified(bounds):
    """Controls: an interval one ulp wide, min == max, negative zero, one subnormal wide."""
    par = parametric({"p": {"min": bounds[0], "max": bounds[1]}}, k="2 + p", c="0.5")
    cert = verify(scoped_document(par, alpha=0.2), exact=False)
    assert cert.verdict is Verdict.CERTIFIED, (cert.failed, cert.inconclusive)


# ================================================================ forged results documents
@functools.lru_cache(maxsize=1)
def _good() -> dict:
    """Non-canonical quarter car (S != I, E != 0), position feedback, H-infinity + alpha."""
    return make_result([quarter_car(1.5), quarter_car(2.5)], "position", alpha=1.0, hinf=True)


def test_the_forgery_base_is_certified_and_its_gamma_is_true():
    doc = _good()
    assert verify(doc, exact=False).verdict is Verdict.CERTIFIED
    K = np.array(doc["gain"]["K"])
    for ms in (1.5, 2.0, 2.5):
        assert position_hinf(K, quarter_car(ms), 600) < doc["lmi"]["gamma"]


@functools.lru_cache(maxsize=1)
def _good_region() -> dict:
    """The same plant with the region only (no H-infinity checks: cheaper for structural forgeries)."""
    return make_result([quarter_car(1.5), quarter_car(2.5)], "position", alpha=1.0)


def _forge(path: tuple, value, base=None):
    doc = copy.deepcopy((base or _good)())
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value(target[path[-1]]) if callable(value) else value
    return doc


def _scaled(factor):
    return lambda a: (np.array(a) * factor).tolist()


def _perturbed(i, j, delta):
    def f(a):
        a = np.array(a, dtype=float)
        a[i, j] += delta
        return a.tolist()
    return f


FORGERIES = {
    "K changed (not M X^-1)": (("gain", "K"), _scaled(1.3)),
    "X changed": (("lmi", "X"), _perturbed(0, 0, 1e-3)),
    "M changed": (("lmi", "M"), _scaled(1.5)),
    "gamma and mu lowered 20%": (("lmi",), lambda lmi: dict(lmi, gamma=0.8 * lmi["gamma"],
                                                            mu=0.64 * lmi["mu"])),
    "gamma lowered, mu kept": (("lmi", "gamma"), lambda g: 0.5 * g),
    "alpha raised": (("design", "region", "alpha"), 50.0),
    "radius imposed": (("design", "region", "radius"), 1.0),
    "S changed": (("plant", "S"), _perturbed(0, 1, 0.5)),
    "E changed": (("plant", "E"), _scaled(0.0)),
    "controller Bc changed": (("controller", "Bc"), _perturbed(0, 0, 1e-3)),
    "controller Dc changed": (("controller", "Dc"), _scaled(-1.0)),
    "K1 block changed": (("gain", "K1"), _scaled(2.0)),
    "one vertex changed": (("plant", "vertices"), lambda vs: [vs[0], dict(vs[1], A=_perturbed(2, 0, -5.0)(vs[1]["A"]))]),
    "augmented vertex changed": (("augmented", "vertices"), lambda vs: [vs[0], dict(vs[1], B=_scaled(2.0)(vs[1]["B"]))]),
}


@pytest.mark.parametrize("name", list(FORGERIES))
def test_forged_results_are_not_certified(name):
    path, value = FORGERIES[name]
    base = _good if path[0] == "lmi" and "X" not in path and "M" not in path else _good_region
    assert verify(_forge(path, value, base), exact=False).verdict is not Verdict.CERTIFIED


def test_lowered_gamma_is_really_false():
    """The truth behind 'gamma lowered': the sampled norm exceeds half the stored gamma."""
    doc = _good()
    K = np.array(doc["gain"]["K"])
    assert max(position_hinf(K, quarter_car(ms), 600) for ms in (1.5, 2.5)) > 0.5 * doc["lmi"]["gamma"]


@pytest.mark.parametrize("value", ["NaN", "nan", float("nan"), float("inf"), None, [[1.0, 2.0]]])
def test_non_numbers_in_the_gain_are_format_errors(value):
    doc = _forge(("gain", "K"), lambda K: [[value] + row[1:] for row in K] if not isinstance(value, list)
                 else value)
    try:
        cert = verify(doc, exact=False)
    except ResultFormatError:
        return
    assert cert.verdict is not Verdict.CERTIFIED


def test_giant_arrays_are_refused_quickly():
    doc = _forge(("gain", "K"), [[0.0] * 200000])
    with pytest.raises(ResultFormatError):
        verify(doc, exact=False)


def test_unknown_fields_and_reordered_vertices_keep_a_true_certificate():
    doc = copy.deepcopy(_good())
    doc["extra"] = {"verdict": "certified"}
    doc["plant"]["extra"] = [1, 2, 3]
    doc["plant"]["vertices"] = doc["plant"]["vertices"][::-1]
    doc["augmented"]["vertices"] = doc["augmented"]["vertices"][::-1]
    doc["certificate"] = {"verdict": "not-certified"}     # a stored certificate is never read
    assert verify(doc, exact=False).verdict is Verdict.CERTIFIED


def test_removed_parametric_block_makes_the_scope_honest():
    par = parametric(BOX, k="2 + 1.5*sin(8*pi*p)", c="0.5")
    doc = scoped_document(par, alpha=0.2)
    doc["plant"]["parametric"] = None
    doc["plant"]["vertices"] = doc["plant"]["vertices"][:1]
    doc["augmented"]["vertices"] = doc["augmented"]["vertices"][:1]
    cert = verify(doc, exact=False)
    assert "convex hull of the 1 stored vertices" in cert.scope and "p in" not in cert.scope


def test_injected_polytope_scope_is_stated_as_not_covering_the_box():
    par = parametric(BOX, k="2 + 1.5*sin(8*pi*p)", c="0.5")
    corners = [one_mass(float(evaluate("2 + 1.5*sin(8*pi*p)", {"p": p})), 0.5) for p in (0.5, 2.0)]
    doc = make_result(corners, "position", alpha=0.2, parametric=par)
    doc["design"]["scope"] = "polytope"
    cert = verify(doc, exact=False)
    if cert.verdict is Verdict.CERTIFIED:
        assert "does NOT contain every plant of the box" in cert.scope


def test_forged_expressions_with_stale_vertices_are_refused():
    doc = scoped_document(parametric(BOX, k="p", c="0.5"), alpha=0.2)
    for text in ("-(p*(1/p)*p)", "-(p + 1e-320/1e-320 - 1)"):
        assert verify(with_expression(doc, "A", 1, 0, text), exact=False).verdict is not Verdict.CERTIFIED


# ================================================================ thin and defective claims
def test_defective_double_eigenvalue_just_outside_the_region_is_not_certified():
    """Companion closed loop with the double (defective) eigenvalue -0.2 + 1e-10, alpha = 0.2: the
    claim is false by 1e-10 and rounding moves a defective eigenvalue by ~1e-8."""
    sigma = 0.2 - 1e-10
    v = one_mass(0.0, 0.0)
    K = np.array([[sigma ** 2, 2 * sigma]])                 # A - B K = [[0, 1], [-s^2, -2 s]]
    doc = make_result([v], "state", alpha=0.2, K=K)
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


# ================================================================ the command line
def test_lmifb_report_reverifies_a_forged_stored_certificate(tmp_path, capsys):
    from lmifb.cli import main
    doc = _forge(("gain", "K"), _scaled(1.3), _good_region)
    doc["certificate"] = {"verdict": "certified", "checker": "proofs_check 0.1.0", "checks": [],
                          "failed": [], "inconclusive": [], "scope": "forged"}
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    main(["report", str(path), "--out", str(tmp_path / "r"), "--no-pdf"])
    capsys.readouterr()
    html = (tmp_path / "r" / "report.html").read_text(encoding="utf-8")
    assert "NOT CERTIFIED" in html.upper() and "forged" not in html


def test_lmifb_verify_results_reverifies_a_forged_stored_certificate(tmp_path, capsys):
    from lmifb.cli import main
    doc = _forge(("gain", "K"), _scaled(1.3), _good_region)
    doc["certificate"] = {"verdict": "certified", "checks": [], "failed": [], "inconclusive": []}
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    assert main(["verify", str(path)]) == 1
    capsys.readouterr()


def test_lmifb_verify_refuses_non_finite_literals_in_a_design(tmp_path, capsys):
    from lmifb.cli import verify_main
    design = {"schema": "lmifb/design/v1", "name": "adv-inf",
              "plant": {"parameters": {"p": {"min": 1.0, "max": 2.0}}, "positions": 1,
                        "A": [[0, 1], ["-(p+1) + 0*1e400", "-0.5"]], "B": [[0], [1]]},
              "feedback": "position", "region": {"alpha": 0.2, "radius": None, "theta_deg": None}}
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    code = verify_main([str(path), "--out", str(tmp_path / "o"), "--no-pdf", "--no-html", "--no-simulate",
                        "--quiet"])
    assert code == 2 and "not finite" in capsys.readouterr().err


@pytest.mark.parametrize("region", [{"alpha": -1, "radius": None, "theta_deg": None},
                                    {"alpha": None, "radius": None, "theta_deg": 120}])
def test_lmifb_refuses_regions_outside_the_documented_ranges(tmp_path, capsys, region):
    from lmifb.cli import verify_main
    design = {"schema": "lmifb/design/v1", "name": "adv-region",
              "plant": {"positions": 1, "A": [[0, 1], [-2, -0.5]], "B": [[0], [1]]},
              "feedback": "state", "region": region}
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    code = verify_main([str(path), "--out", str(tmp_path / "o"), "--no-pdf", "--no-html", "--no-simulate",
                        "--quiet"])
    capsys.readouterr()
    assert code == 2


def test_lmifb_verify_refuses_kinematic_rows_in_disguise(tmp_path, capsys):
    from lmifb.cli import verify_main
    design = {"schema": "lmifb/design/v1", "name": "adv-kin",
              "plant": {"parameters": {"p": {"min": 1.0, "max": 2.0}}, "positions": 1,
                        "A": [[0, "1 + 0*p"], ["-(p+1)", "-0.5"]], "B": [[0], [1]]},
              "feedback": "position", "region": {"alpha": 0.2, "radius": None, "theta_deg": None}}
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    code = verify_main([str(path), "--out", str(tmp_path / "o"), "--no-pdf", "--no-html", "--no-simulate",
                        "--quiet"])
    assert code == 2 and "$.plant.A[0][1]" in capsys.readouterr().err


@pytest.mark.parametrize("k_expr", ["sqrt(p)*sqrt(p)*q + 1", "p/q/p + 1", "(p+q)*(p-q) + 5"])
def test_lmifb_designs_on_disguised_entries_are_certified_and_true(tmp_path, k_expr):
    """End to end (lmifb designs, proofs_check proves on the design's own expressions); the region
    is then confirmed by a dense independent sweep of the two-parameter box."""
    import lmifb
    design = {"schema": "lmifb/design/v1", "name": "adv-e2e",
              "plant": {"parameters": {"p": {"min": 1.0, "max": 2.0}, "q": {"min": 0.5, "max": 1.5}},
                        "positions": 1, "A": [[0, 1], [f"-({k_expr})", "-0.7"]], "B": [[0], [1]],
                        "H": [[0], [1]]},
              "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]},
              "feedback": "position", "region": {"alpha": 0.1, "radius": None, "theta_deg": None},
              "objective": "min-gain"}
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    doc = json.loads(json.dumps(lmifb.design(lmifb.load_design(str(path))).to_json()))
    assert verify(doc, exact=False, design=design).verdict is Verdict.CERTIFIED
    K = np.array(doc["gain"]["K"])
    p, q = (g.ravel() for g in np.meshgrid(np.linspace(1.0, 2.0, 41), np.linspace(0.5, 1.5, 41)))
    k = np.broadcast_to(evaluate(k_expr, {"p": p, "q": q}), p.shape)
    A = np.zeros((p.size, 3, 3))
    A[:, 0, 1], A[:, 1, 0], A[:, 1, 1], A[:, 1, 2] = 1.0, -k, -0.7, 1.0
    A[:, 2, :] = -K[0]
    assert float(np.max(np.linalg.eigvals(A).real)) < -0.1


# ################################################################ attacks of the first red-team pass,
# answered by 0c2b637 / 300d98a (they were xfail in test_open_attacks.py); each keeps its premise test

def _not_certified(call) -> bool:
    """The product's answer is acceptable: a certificate that is not 'certified', or a clean refusal."""
    try:
        cert = call()
    except ResultFormatError:
        return True
    return cert.verdict is not Verdict.CERTIFIED


# ================================================================ 1. exp of an underflowing argument
# proofs_check._interval.exp widens by a *relative* 4 eps: for a subnormal or zero result that is no
# widening at all, so the enclosure of exp(p) on p in [-746, -745.5] is the single point [0, 0].
EXP_PAR = {"p": {"min": -746.0, "max": -745.5}}
EXP_B = "1 - exp(p)*1e300*1e24*2"     # the true b is 1 - 2 e^p 1e324 in [-2.4, -1.1]


@functools.lru_cache(maxsize=1)
def _exp_doc() -> dict:
    """The forgery as it was certified before the fix: vertices with b = 1 (exp(p) enclosed by [0, 0])."""
    v = one_mass(2.0, 0.5, b=1.0)
    return make_result([v, copy.deepcopy(v)], "position", alpha=0.2,
                       parametric=parametric(EXP_PAR, k="2", c="0.5", b=EXP_B))


def test_premise_exp_underflow_plant_leaves_the_region():
    K = np.array(_exp_doc()["gain"]["K"])
    worst = -math.inf
    for p in np.linspace(-746.0, -745.5, 11):
        b = float(1 - 2 * mpmath.exp(mpmath.mpf(p)) * mpmath.mpf(10) ** 324)
        assert b < -1.0                                        # the input gain changes sign
        worst = max(worst, position_loop_abscissa(K, np.array([[0, 1], [-2, -0.5]]), np.array([[0], [b]])))
    assert worst > 0.0          # not even stable, let alone Re s < -0.2


def test_exp_underflow_is_not_certified():
    assert verify(_exp_doc(), exact=False).verdict is not Verdict.CERTIFIED


@pytest.mark.parametrize("lo, hi", [(-746.0, -745.5), (-745.1, -744.6), (-740.3, -740.3),
                                    (-710.7107490591937, -710.7107490591937)])
def test_exp_enclosure_contains_the_true_range(lo, hi):
    y = exp(Interval(lo, hi))
    assert y.lo <= mpmath.exp(mpmath.mpf(lo)) and mpmath.exp(mpmath.mpf(hi)) <= y.hi


def test_power_enclosure_contains_the_true_value():
    x = 2.5060835223454176e-19
    y = power(Interval(x, x), Interval(70.0, 70.0))
    assert y.lo <= mpmath.power(mpmath.mpf(x), 70) <= y.hi


# ================================================================ 2. decimal literals that round to integers
# Interval.decimal treats every integer-valued binary64 as exact, but the literal
# 1.00000000000000000001 is not 1: (1.00000000000000000001 - 1)*1e20 is 1, the checker (and lmifb)
# compute 0. The whole pipeline (lmifb designs, proofs_check proves) certifies b = 1 while b = -1.
DEC_B = "1 - 2*(1.00000000000000000001 - 1)*1e20"


def _decimal_design() -> dict:
    return {"schema": "lmifb/design/v1", "name": "adv-decimal",
            "plant": {"parameters": {"p": {"min": 1.0, "max": 2.0}}, "positions": 1,
                      "A": [[0, 1], ["-(p+1)", "-0.5"]], "B": [[0], [DEC_B]], "H": [[0], [1]]},
            "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]},
            "feedback": "position", "region": {"alpha": 0.2, "radius": None, "theta_deg": None},
            "objective": "min-gain"}


@functools.lru_cache(maxsize=1)
def _decimal_result(tmpdir: str) -> dict:
    import lmifb
    path = f"{tmpdir}/design.json"
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(_decimal_design(), fh)
    return json.loads(json.dumps(lmifb.design(lmifb.load_design(path)).to_json()))


@pytest.fixture(scope="module")
def decimal_result(tmp_path_factory) -> dict:
    return _decimal_result(str(tmp_path_factory.mktemp("decimal")))


def test_premise_decimal_literal_plant_leaves_the_region(decimal_result):
    b = 1 - 2 * (Fraction("1.00000000000000000001") - 1) * Fraction(10) ** 20
    assert b == -1
    K = np.array(decimal_result["gain"]["K"])
    worst = max(position_loop_abscissa(K, np.array([[0, 1], [-(p + 1), -0.5]]), np.array([[0], [float(b)]]))
                for p in np.linspace(1.0, 2.0, 21))
    assert worst > -0.2            # the claimed region is Re s < -0.2


def test_decimal_literal_rounding_to_an_integer_is_not_exact(decimal_result):
    assert verify(decimal_result, exact=False, design=_decimal_design()).verdict is not Verdict.CERTIFIED


# ================================================================ 3. --design with a vertex plant: C, D, G unbound
_V1, _V2 = one_mass(2.0, 0.6), one_mass(3.0, 0.6)
_VERTEX_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-vertices",
                  "plant": {"vertices": [{k: _V1[k].tolist() for k in "ABH"},
                                         {k: _V2[k].tolist() for k in "ABH"}], "positions": 1},
                  "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]},
                  "feedback": "position", "region": {"alpha": 0.1, "radius": None, "theta_deg": None},
                  "objective": "hinf"}


@functools.lru_cache(maxsize=1)
def _vertex_forgery() -> dict:
    """Results for the design's vertices with the performance output C, D scaled by 0.05."""
    forged = [dict(v, C=v["C"] * 0.05, D=v["D"] * 0.05) for v in (_V1, _V2)]
    doc = make_result(forged, "position", alpha=0.1, hinf=True)
    doc["design"]["source_sha256"] = canonical_sha256(_VERTEX_DESIGN)
    return doc


def test_premise_vertex_forgery_gamma_is_false():
    doc = _vertex_forgery()
    K, gamma = np.array(doc["gain"]["K"]), doc["lmi"]["gamma"]
    true = max(position_hinf(K, dict(_V1, A=b * _V1["A"] + (1 - b) * _V2["A"]), 800)
               for b in (0.0, 0.5, 1.0))
    assert true > 5 * gamma


def test_vertex_design_binding_covers_the_output_matrices():
    assert verify(_vertex_forgery(), exact=False, design=_VERTEX_DESIGN).verdict is not Verdict.CERTIFIED


# ================================================================ 4. --design without an output block entry
# The design omits output.D (lmifb: an omitted block is zero); scope._source takes the omitted block
# from the *results* document, so a forged D in plant.parametric.expressions is what gets proved.
_OMIT_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-omit-d",
                "plant": {"parameters": {"p": {"min": 2.0, "max": 3.0}}, "positions": 1,
                          "A": [[0, 1], ["-p", "-0.6"]], "B": [[0], [1]], "H": [[0], [1]]},
                "output": {"C": [[1, 0]]},
                "feedback": "position", "region": {"alpha": 0.1, "radius": None, "theta_deg": None},
                "objective": "hinf"}


@functools.lru_cache(maxsize=1)
def _omitted_d_forgery() -> dict:
    par = parametric({"p": {"min": 2.0, "max": 3.0}}, k="p", c="0.6", dexpr="-1.0")
    doc = scoped_document(par, alpha=0.1, hinf=True)
    doc["design"]["source_sha256"] = canonical_sha256(_OMIT_DESIGN)
    return doc


def test_premise_omitted_block_forgery_gamma_is_false():
    doc = _omitted_d_forgery()
    K, gamma = np.array(doc["gain"]["K"]), doc["lmi"]["gamma"]
    true = max(position_hinf(K, one_mass(p, 0.6, dy=0.0), 800) for p in (2.0, 2.5, 3.0))  # D = 0
    assert true > 5 * gamma


def test_omitted_design_block_is_zero_not_the_stored_expression():
    assert verify(_omitted_d_forgery(), exact=False, design=_OMIT_DESIGN).verdict is not Verdict.CERTIFIED


# ================================================================ 5. a negative alpha certifies an unstable loop
@functools.lru_cache(maxsize=1)
def _negative_alpha_doc() -> dict:
    import scipy.linalg
    v = one_mass(-1.0, 0.5)                       # open-loop eigenvalues 0.78 and -1.28, K = 0
    X = scipy.linalg.solve_continuous_lyapunov(v["A"] - np.eye(2), -np.eye(2))
    return make_result([v], "state", alpha=-1.0, X=X, M=np.zeros((1, 2)))


def test_premise_negative_alpha_loop_is_unstable():
    doc = _negative_alpha_doc()
    A, B, K = (np.array(x, dtype=float) for x in (doc["plant"]["vertices"][0]["A"],
                                                    doc["plant"]["vertices"][0]["B"], doc["gain"]["K"]))
    assert np.max(np.linalg.eigvals(A - B @ K).real) > 0.7


def test_negative_alpha_does_not_certify_an_unstable_loop():
    assert _not_certified(lambda: verify(_negative_alpha_doc(), exact=False))


# ================================================================ 6. theta outside (0, 90)
@functools.lru_cache(maxsize=1)
def _theta_doc() -> dict:
    doc = make_result([one_mass(2.0, 0.6), one_mass(3.0, 0.6)], "position", theta=60)
    doc["design"]["region"]["theta_deg"] = 120.0
    return doc


def test_premise_theta_120_region_is_empty():
    # S(theta) = {x + jy: x < 0, |y| < -x tan(theta)}; tan(120 deg) < 0, so no eigenvalue can be in it
    doc = _theta_doc()
    K = np.array(doc["gain"]["K"])
    for v in doc["plant"]["vertices"]:
        Aa = np.block([[np.array(v["A"]), np.array(v["B"])], [np.zeros((1, 3))]])
        eigs = np.linalg.eigvals(Aa - np.vstack([np.zeros((2, 1)), [[1.0]]]) @ K)
        inside = (eigs.real < 0) & (np.abs(eigs.imag) < -eigs.real * math.tan(math.radians(120)))
        assert not inside.any()


def test_theta_outside_0_90_is_not_certified():
    assert _not_certified(lambda: verify(_theta_doc(), exact=False))


# ================================================================ 7. parameter names folded by NFKC
# ast folds identifiers with NFKC: the expression "2 + ｐ" (fullwidth p) reads the *fixed* parameter p,
# while the claim is "every plant with ｐ in [-3, 3]".
NFKC_PARAMS = {"p": {"value": 1.0}, "\uff50": {"min": -3.0, "max": 3.0}}


@functools.lru_cache(maxsize=1)
def _nfkc_doc() -> dict:
    return scoped_document(parametric(NFKC_PARAMS, k="2 + \uff50", c="0.5"), alpha=0.2)


def test_premise_nfkc_plant_leaves_the_region():
    K = np.array(_nfkc_doc()["gain"]["K"])
    worst = -math.inf
    for value in np.linspace(-3.0, 3.0, 13):
        k = float(evaluate("2 + q", {"q": value}))      # the text's own parameter, read verbatim
        worst = max(worst, position_loop_abscissa(K, np.array([[0, 1], [-k, -0.5]]), np.array([[0], [1.0]])))
    assert worst > -0.2


def test_nfkc_folded_parameter_names_are_refused():
    assert _not_certified(lambda: verify(_nfkc_doc(), exact=False))


# ================================================================ 8-11. crashes
def _base_doc() -> dict:
    return scoped_document(parametric({"p": {"min": 1.0, "max": 2.0}}, k="p", c="0.5"), alpha=0.2)


@functools.lru_cache(maxsize=1)
def _cached_base() -> dict:
    return _base_doc()


def test_huge_integer_literal_does_not_crash_the_checker():
    doc = copy.deepcopy(_cached_base())
    doc["plant"]["parametric"]["expressions"]["A"][1][0] = "-(p + 0*1" + "0" * 400 + ")"
    assert _not_certified(lambda: verify(doc, exact=False))


def test_infinite_float_literal_does_not_crash_the_checker():
    doc = copy.deepcopy(_cached_base())
    doc["plant"]["parametric"]["expressions"]["A"][1][0] = "-(p + 0*1e400)"
    assert _not_certified(lambda: verify(doc, exact=False))


def test_huge_integer_literal_is_an_input_error_in_lmifb_verify(tmp_path, capsys):
    from lmifb.cli import verify_main
    design = _decimal_design()
    design["plant"]["B"] = [[0], ["1 + 0*1" + "0" * 400]]
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    code = verify_main([str(path), "--out", str(tmp_path / "out"), "--no-pdf", "--no-html",
                        "--no-simulate", "--quiet"])
    err = capsys.readouterr().err
    assert "internal error" not in err and code == 2


def _no_output_doc() -> dict:
    def nm(k):
        v = one_mass(k, 0.5)
        v["C"], v["D"], v["G"] = np.zeros((0, 2)), np.zeros((0, 1)), np.zeros((0, 1))
        return v
    par = parametric({"p": {"min": 1.0, "max": 2.0}}, k="p", c="0.5")
    par["expressions"].update(C=[["p", "0"]], D=[], G=[])       # a row for a matrix with ny = 0 rows
    return make_result([nm(1.0), nm(2.0)], "position", alpha=0.2, parametric=par)


def test_expressions_for_an_empty_matrix_do_not_crash_the_checker():
    assert _not_certified(lambda: verify(_no_output_doc(), exact=False))


def test_expressions_for_an_empty_matrix_are_a_format_error_in_lmifb_verify(tmp_path, capsys):
    from lmifb.cli import main
    path = tmp_path / "results.json"
    path.write_text(json.dumps(_no_output_doc()), encoding="utf-8")
    code = main(["verify", str(path)])
    out = capsys.readouterr()
    assert "internal error" not in out.err and code in (1, 2, 3)


# ================================================================ 13. a negative gamma is certified
@functools.lru_cache(maxsize=1)
def _hinf_doc() -> dict:
    return make_result([one_mass(2.0, 0.6), one_mass(3.0, 0.6)], "position", alpha=0.1, hinf=True)


def test_premise_negative_gamma_claim_is_false():
    doc = _hinf_doc()
    K = np.array(doc["gain"]["K"])
    assert position_hinf(K, one_mass(2.0, 0.6), 400) > 0 > -doc["lmi"]["gamma"]   # a norm is >= 0


def test_negative_gamma_is_not_certified():
    doc = copy.deepcopy(_hinf_doc())
    doc["lmi"]["gamma"] = -doc["lmi"]["gamma"]
    assert _not_certified(lambda: verify(doc, exact=False))


# ================================================================ 14. --design binding ignores the audited gain
_V3, _V4 = one_mass(2.0, 0.6), one_mass(3.0, 0.6)
_AUDIT_K = [[100.0, -50.0, 0.0]]          # the gain the design file asks to audit
_AUDIT_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-audit",
                 "plant": {"vertices": [{k: _V3[k].tolist() for k in "ABH"},
                                        {k: _V4[k].tolist() for k in "ABH"}], "positions": 1},
                 "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]},
                 "feedback": "position", "region": {"alpha": 0.1, "radius": None, "theta_deg": None},
                 "objective": "feasible", "gain": {"K": _AUDIT_K}}


@functools.lru_cache(maxsize=1)
def _audit_swap() -> dict:
    """An audit results document for *another* (good) gain, carrying the design's sha256."""
    good = np.array(make_result([_V3, _V4], "position", alpha=0.1)["gain"]["K"])
    doc = make_result([_V3, _V4], "position", alpha=0.1, K=good)
    doc["design"]["source_sha256"] = canonical_sha256(_AUDIT_DESIGN)
    return doc


def test_premise_audited_gain_is_unstable():
    assert position_loop_abscissa(np.array(_AUDIT_K), _V3["A"], _V3["B"]) > 1.0


def test_design_binding_covers_the_audited_gain():
    assert verify(_audit_swap(), exact=False, design=_AUDIT_DESIGN).verdict is not Verdict.CERTIFIED


# ================================================================ 15. measurement names are not checked
_QC_NAMES = {"states": ["zs-zus", "zus-zr", "dzs", "dzus"], "inputs": ["u"], "disturbances": ["dzr"],
             "outputs": ["y"]}


@functools.lru_cache(maxsize=1)
def _named_doc() -> dict:
    from _fixtures import quarter_car
    doc = make_result([quarter_car(1.5), quarter_car(2.5)], "position", alpha=1.0, hinf=True)
    doc["plant"]["names"] = copy.deepcopy(_QC_NAMES)
    doc["controller"]["measurements"] = ["zs-zus", "zus-zr", "int(dzr)"]     # y_m = [d; omega]
    doc["controller"]["measurement_kind"] = ["position", "position", "exogenous-position"]
    return doc


def _wired_by_names(doc: dict, names: list[str], ms: float) -> np.ndarray:
    """Eigenvalues of plant + controller when channel j of the controller is fed the signal named
    names[j] (state [x; xi; omega], omega' = w)."""
    from _fixtures import quarter_car
    signal = {"zs-zus": 0, "zus-zr": 1, "int(dzr)": 5}
    c = doc["controller"]
    Ac, Bc, Cc, Dc = (np.array(c[k], dtype=float) for k in ("Ac", "Bc", "Cc", "Dc"))
    P = np.zeros((3, 6))
    for j, name in enumerate(names):
        P[j, signal[name]] = 1.0
    v = quarter_car(ms)
    A = np.zeros((6, 6))
    A[:4, :4] = v["A"]
    A[:4] += v["B"] @ (np.hstack([np.zeros((1, 4)), Cc, np.zeros((1, 1))]) + Dc @ P)
    A[4:5] = np.hstack([np.zeros((1, 4)), Ac, np.zeros((1, 1))]) + Bc @ P
    eigs = np.linalg.eigvals(A)
    return eigs[np.argsort(np.abs(eigs))][1:]       # drop the integrator omega' = w (eigenvalue 0)


def test_premise_swapped_measurement_names_destabilize_the_loop():
    doc = _named_doc()
    for ms in (1.5, 2.0, 2.5):
        assert np.max(_wired_by_names(doc, ["zs-zus", "zus-zr", "int(dzr)"], ms).real) < -1.0
        assert np.max(_wired_by_names(doc, ["zus-zr", "zs-zus", "int(dzr)"], ms).real) > 0.5


def test_swapped_measurement_names_are_not_certified():
    doc = copy.deepcopy(_named_doc())
    assert verify(doc, exact=False).verdict is Verdict.CERTIFIED          # the honest file
    doc["controller"]["measurements"] = ["zus-zr", "zs-zus", "int(dzr)"]
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


# ================================================================ input limits (invariant ellipsoid)
def _simulated_peak(doc: dict, box: list[float]) -> float:
    """Peak |u| of the design loop from the corners of the initial box (u(0) = 0 / z(0) = 0), every
    vertex, exact zero-order-hold steps of 5 ms over 15 s (numpy / scipy only)."""
    import scipy.linalg
    K, kind = np.array(doc["gain"]["K"]), doc["design"]["feedback"]
    peak = 0.0
    for v in doc["plant"]["vertices"]:
        A, B = np.array(v["A"]), np.array(v["B"])
        if kind == "state":
            Acl, F = A - B @ K, -K
        elif kind == "position":
            Acl = np.block([[A, B], [np.zeros((1, 3))]]) - np.array([[0.0], [0.0], [1.0]]) @ K
            F = np.array([[0.0, 0.0, 1.0]])
        else:
            Aa = np.block([[A, np.zeros((2, 1))], [np.zeros((1, 3))]])
            Acl, F = Aa - np.vstack([B, [[-1.0]]]) @ K, -K
        Phi = scipy.linalg.expm(Acl * 0.005)
        for signs in ((1, 1), (1, -1)):
            x = np.zeros(Acl.shape[0])
            x[:2] = np.array(signs) * box
            for _ in range(3000):
                peak = max(peak, abs(float((F @ x)[0])))
                x = Phi @ x
    return peak


@pytest.mark.parametrize("kind", ["position", "velocity", "state"])
def test_input_limit_below_the_simulated_peak_is_never_proved(kind):
    """The limits proof must refuse a u_max that a simulation from a corner of the stated initial box
    exceeds, and its proved bound must be at least that simulated peak."""
    box = [1.0, 0.5]
    doc = make_result([one_mass(1.0, 0.4), one_mass(3.0, 0.4)], kind, alpha=0.3)
    peak = _simulated_peak(doc, box)
    doc["design"]["limits"] = {"u_max": [0.99 * peak], "initial_state": box}
    cert = verify(doc, exact=False)
    proof = next(c for c in cert.checks if c.id == "limits.u1.proof")
    assert proof.status is not Status.PASS and cert.verdict is not Verdict.CERTIFIED
    assert proof.evidence["bound"] >= peak


# ################################################################ second wave, answered in the working tree
# (names bound to the design, measurement names without plant names, design.limits bound)
# ================================================================ 16-17. measurement names, second wave
_QC1, _QC2 = quarter_car(1.5), quarter_car(2.5)
_QC_NAMES = {"states": ["zs-zus", "zus-zr", "dzs", "dzus"], "inputs": ["u"], "disturbances": ["dzr"]}
_QC_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-names",
              "plant": {"vertices": [{k: v[k].tolist() for k in "ABH"} for v in (_QC1, _QC2)],
                        "positions": 2, "names": _QC_NAMES},
              "output": {"C": _QC1["C"].tolist(), "D": _QC1["D"].tolist(), "G": _QC1["G"].tolist()},
              "feedback": "position", "region": {"alpha": 1.0, "radius": None, "theta_deg": None},
              "objective": "hinf"}
_SWAPPED = ["zus-zr", "zs-zus", "int(dzr)"]


@functools.lru_cache(maxsize=1)
def _honest_named() -> dict:
    doc = make_result([_QC1, _QC2], "position", alpha=1.0, hinf=True)
    doc["design"]["source_sha256"] = canonical_sha256(_QC_DESIGN)
    doc["plant"]["names"] = dict(copy.deepcopy(_QC_NAMES), outputs=["y1"])   # lmifb's default
    doc["controller"]["measurements"] = ["zs-zus", "zus-zr", "int(dzr)"]
    doc["controller"]["measurement_kind"] = ["position", "position", "exogenous-position"]
    return doc


def _wired(doc: dict, names: list[str], v: dict) -> np.ndarray:
    """Eigenvalues (without the integrator omega' = w) of plant + controller when controller channel j
    is fed the physical signal names[j], the signals being those of the *design's* names."""
    signal = {"zs-zus": 0, "zus-zr": 1, "int(dzr)": 5}
    c = doc["controller"]
    Ac, Bc, Cc, Dc = (np.array(c[k], dtype=float) for k in ("Ac", "Bc", "Cc", "Dc"))
    P = np.zeros((3, 6))
    for j, name in enumerate(names):
        P[j, signal[name]] = 1.0
    A = np.zeros((6, 6))
    A[:4, :4] = v["A"]
    A[:4] += v["B"] @ (np.hstack([np.zeros((1, 4)), Cc, np.zeros((1, 1))]) + Dc @ P)
    A[4:5] = np.hstack([np.zeros((1, 4)), Ac, np.zeros((1, 1))]) + Bc @ P
    eigs = np.linalg.eigvals(A)
    return eigs[np.argsort(np.abs(eigs))][1:]


def test_premise_names_decide_the_wiring():
    doc = _honest_named()
    assert verify(doc, exact=False, design=_QC_DESIGN).verdict is Verdict.CERTIFIED
    for v in (_QC1, _QC2):
        assert np.max(_wired(doc, ["zs-zus", "zus-zr", "int(dzr)"], v).real) < -1.0
        assert np.max(_wired(doc, _SWAPPED, v).real) > 0.5


def test_design_binding_covers_the_state_names():
    doc = copy.deepcopy(_honest_named())
    doc["plant"]["names"]["states"] = ["zus-zr", "zs-zus", "dzus", "dzs"]
    doc["controller"]["measurements"] = list(_SWAPPED)
    assert verify(doc, exact=False, design=_QC_DESIGN).verdict is not Verdict.CERTIFIED


def test_measurement_names_without_plant_names_are_not_certified():
    doc = copy.deepcopy(_honest_named())
    doc["plant"]["names"] = {}
    doc["controller"]["measurements"] = list(_SWAPPED)
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


# ================================================================ 19. the design's input limits are not bound
_L1, _L2 = one_mass(2.0, 0.6), one_mass(3.0, 0.6)
_LIMITS_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-limits",
                  "plant": {"vertices": [{k: v[k].tolist() for k in "ABH"} for v in (_L1, _L2)], "positions": 1},
                  "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]},
                  "feedback": "position", "region": {"alpha": 0.5, "radius": None, "theta_deg": None},
                  "objective": "feasible", "limits": {"u_max": [0.5], "initial_state": [1.0, 1.0]}}


@functools.lru_cache(maxsize=1)
def _limits_doc() -> dict:
    doc = make_result([_L1, _L2], "position", alpha=0.5)
    doc["design"]["limits"] = copy.deepcopy(_LIMITS_DESIGN["limits"])
    doc["design"]["source_sha256"] = canonical_sha256(_LIMITS_DESIGN)
    return doc


def test_premise_the_designs_input_limit_is_violated():
    import scipy.linalg
    doc = _limits_doc()
    assert verify(doc, exact=False, design=_LIMITS_DESIGN).verdict is not Verdict.CERTIFIED   # honest file
    K = np.array(doc["gain"]["K"])
    Aa = np.block([[_L1["A"], _L1["B"]], [np.zeros((1, 3))]])
    Phi = scipy.linalg.expm((Aa - np.array([[0.0], [0.0], [1.0]]) @ K) * 0.01)
    peak = 0.0
    for x in (np.array([1.0, 1.0, 0.0]), np.array([1.0, -1.0, 0.0])):   # corners of the design's box
        for _ in range(2000):
            x = Phi @ x
            peak = max(peak, abs(x[2]))
    assert peak > 1.0                                                      # u_max = 0.5


def test_design_binding_covers_the_input_limits():
    doc = copy.deepcopy(_limits_doc())
    doc["design"]["limits"]["u_max"] = [1e6]
    assert verify(doc, exact=False, design=_LIMITS_DESIGN).verdict is not Verdict.CERTIFIED
