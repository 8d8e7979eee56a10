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

import mpmath
import numpy as np
import pytest
from _adv_common import (checker_vertices, evaluate, one_mass, parametric, position_hinf,
                         position_loop_abscissa, scoped_document, with_expression)
from _fixtures import make_result, quarter_car, solve_lmis

from proofs_check import verify as _verify_full
from proofs_check._check import Status, Verdict
from proofs_check._data import ResultFormatError
from proofs_check._interval import Interval, IntervalError, cos, exp, power, power_int, sin, sqrt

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
            lo, hi = _image(lambda t: mpmath.power(t, k), x, [mpmath.mpf(0)] if k > 0 else [])
            assert y.lo <= lo and hi <= y.hi, ("power_int", k, x, y)
        if 1e-3 < x.lo and x.hi < 1e3:
            e = rng.choice([0.5, 2.5, -1.5, 1 / 3])
            lo, hi = _image(lambda t: mpmath.power(t, e), x, [])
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
DISGUISES = ["p - p + 2", "--p", "p**1.0", "(p**0.5)**2", "p*(1/p)*p", "1/(1/p)",
             "sin(p)**2 + cos(p)**2 + p", "p*p - p*p + 1", "2 - 40*sin(8*pi*p)**2",
             "2 - 40*exp(-((p - 1.3)/0.01)**2)", "p**2 - 2*p + 1.5", "1/(p - 0.45)",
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


@pytest.mark.parametrize("s_expr", ["1 + 0*p", "1 + p - p", "(p/p)", "1 + 0*sin(p)"])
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


@pytest.mark.parametrize("bounds", [(2.0, math.nextafter(2.0, 3.0)), (2.0, 2.0), (-0.0, 0.0),
                                    (0.0, 5e-324)])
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


def _forge(path: tuple, value):
    doc = copy.deepcopy(_good())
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
    assert verify(_forge(path, value), exact=False).verdict is not Verdict.CERTIFIED


def test_lowered_gamma_is_really_false():
    """The truth behind 'gamma lowered': the sampled norm exceeds half the stored gamma."""
    doc = _good()
    K = np.array(doc["gain"]["K"])
    assert max(position_hinf(K, quarter_car(ms), 600) for ms in (1.5, 2.5)) > 0.5 * doc["lmi"]["gamma"]


@pytest.mark.parametrize("value", ["NaN", "nan", float("nan"), float("inf"), "1e3", None, True,
                                   [[1.0, 2.0]]])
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
    for text in ("-(p*(1/p)*p)", "-(p**2**0.5**2)", "-(p + 1e-320/1e-320 - 1)", "-(3*p)"):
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
def test_lmifb_verify_and_report_reverify_a_forged_stored_certificate(tmp_path, capsys):
    from lmifb.cli import main
    doc = _forge(("gain", "K"), _scaled(1.3))
    doc["certificate"] = {"verdict": "certified", "checker": "proofs_check 0.1.0", "checks": [],
                          "failed": [], "inconclusive": [], "scope": "forged"}
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    assert main(["verify", str(path)]) == 1
    main(["report", str(path), "--out", str(tmp_path / "r"), "--no-pdf"])
    capsys.readouterr()
    html = (tmp_path / "r" / "report.html").read_text(encoding="utf-8")
    assert "NOT CERTIFIED" in html.upper() and "forged" not in html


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
