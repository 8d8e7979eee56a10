"""Successful attacks on ``proofs_check.verify`` / ``lmifb-verify`` / ``lmifb verify`` / ``lmifb report``.

Each attack has a *premise* test (passes: the truth, computed independently in this file with numpy,
``fractions`` and ``mpmath``) and an *attack* test that asserts the correct behaviour of the product,
marked ``xfail(strict=True)`` with a one-line reason: when the product is fixed the attack test passes,
strict xfail turns that into a failure, and the marker is to be removed.
"""

from __future__ import annotations

import copy
import functools
import json
import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from _adv_common import (checker_vertices, evaluate, one_mass, parametric, position_hinf,
                         position_loop_abscissa, scoped_document)
from _fixtures import make_result

from proofs_check import verify as _verify_full
from proofs_check._check import Verdict
from proofs_check._data import ResultFormatError
from proofs_check._interval import Interval, exp, power
from proofs_check.scope import canonical_sha256

mpmath.mp.prec = 200


def verify(doc, **kw):
    """proofs_check.verify with a smaller simplex grid (sampled evidence only; keeps the suite fast)."""
    kw.setdefault("grid_points", 200)
    return _verify_full(doc, **kw)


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
    return scoped_document(parametric(EXP_PAR, k="2", c="0.5", b=EXP_B), alpha=0.2)


def test_premise_exp_underflow_plant_leaves_the_region():
    K = np.array(_exp_doc()["gain"]["K"])
    worst = -math.inf
    for p in np.linspace(-746.0, -745.5, 11):
        b = float(1 - 2 * mpmath.exp(mpmath.mpf(p)) * mpmath.mpf(10) ** 324)
        assert b < -1.0                                        # the input gain changes sign
        worst = max(worst, position_loop_abscissa(K, np.array([[0, 1], [-2, -0.5]]), np.array([[0], [b]])))
    assert worst > 0.0          # not even stable, let alone Re s < -0.2


@pytest.mark.xfail(strict=True, reason="_interval.exp widens relatively: exp of an underflowing "
                                       "argument is enclosed by [0, 0]; false certificate")
def test_exp_underflow_is_not_certified():
    assert verify(_exp_doc(), exact=False).verdict is not Verdict.CERTIFIED


@pytest.mark.xfail(strict=True, reason="_interval.exp / power: subnormal or underflowed results are "
                                       "not widened, the enclosure misses the true value")
@pytest.mark.parametrize("lo, hi", [(-746.0, -745.5), (-745.1, -744.6), (-740.3, -740.3),
                                    (-710.7107490591937, -710.7107490591937)])
def test_exp_enclosure_contains_the_true_range(lo, hi):
    y = exp(Interval(lo, hi))
    assert y.lo <= mpmath.exp(mpmath.mpf(lo)) and mpmath.exp(mpmath.mpf(hi)) <= y.hi


@pytest.mark.xfail(strict=True, reason="_interval.power(x, 70) via exp(y log x) underflows to the "
                                       "point [0, 0], which excludes the positive true value")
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


@pytest.mark.xfail(strict=True, reason="Interval.decimal: an integer-valued binary64 from a non-integer "
                                       "literal (1.00000000000000000001) is taken as exact; lmifb-verify "
                                       "certifies b = 1 for the plant with b = -1")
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


@pytest.mark.xfail(strict=True, reason="scope._vertex_scope compares only A, B, H with the design's "
                                       "vertices: forged C/D certify a gamma 15x too small")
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


@pytest.mark.xfail(strict=True, reason="scope._source fills a block the design omits (output.D) from "
                                       "the forged results instead of zero; false gamma certified")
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


@pytest.mark.xfail(strict=True, reason="design.region.alpha < 0 is accepted (lmifb refuses it): an "
                                       "unstable state-feedback loop is certified though 'Hurwitz "
                                       "stability is always required'")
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


@pytest.mark.xfail(strict=True, reason="design.region.theta_deg = 120 is accepted (lmifb refuses >= 90): "
                                       "a claim on an empty sector is certified")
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


@pytest.mark.xfail(strict=True, reason="parameter names are not checked against ast's NFKC folding: "
                                       "'\uff50' in an expression reads the fixed parameter 'p'")
def test_nfkc_folded_parameter_names_are_refused():
    assert _not_certified(lambda: verify(_nfkc_doc(), exact=False))


# ================================================================ 8-11. crashes
def _base_doc() -> dict:
    return scoped_document(parametric({"p": {"min": 1.0, "max": 2.0}}, k="p", c="0.5"), alpha=0.2)


@functools.lru_cache(maxsize=1)
def _cached_base() -> dict:
    return _base_doc()


@pytest.mark.xfail(strict=True, reason="proofs_check.verify raises OverflowError (int too large to "
                                       "convert to float) on a 401-digit integer literal")
def test_huge_integer_literal_does_not_crash_the_checker():
    doc = copy.deepcopy(_cached_base())
    doc["plant"]["parametric"]["expressions"]["A"][1][0] = "-(p + 0*1" + "0" * 400 + ")"
    assert _not_certified(lambda: verify(doc, exact=False))


@pytest.mark.xfail(strict=True, reason="proofs_check.verify raises OverflowError (Interval.decimal of "
                                       "inf) on the literal 1e400 in a results document")
def test_infinite_float_literal_does_not_crash_the_checker():
    doc = copy.deepcopy(_cached_base())
    doc["plant"]["parametric"]["expressions"]["A"][1][0] = "-(p + 0*1e400)"
    assert _not_certified(lambda: verify(doc, exact=False))


@pytest.mark.xfail(strict=True, reason="lmifb-verify: 'internal error ... OverflowError' (exit 3) on a "
                                       "401-digit integer literal instead of an input error (exit 2)")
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


@pytest.mark.xfail(strict=True, reason="scope._corner_plants raises IndexError when the expressions "
                                       "have rows for an empty (ny = 0 or p = 0) matrix")
def test_expressions_for_an_empty_matrix_do_not_crash_the_checker():
    assert _not_certified(lambda: verify(_no_output_doc(), exact=False))


@pytest.mark.xfail(strict=True, reason="lmifb verify results.json: 'internal error at scope.py: "
                                       "IndexError' (exit 3) instead of a format error (exit 2)")
def test_expressions_for_an_empty_matrix_are_a_format_error_in_lmifb_verify(tmp_path, capsys):
    from lmifb.cli import main
    path = tmp_path / "results.json"
    path.write_text(json.dumps(_no_output_doc()), encoding="utf-8")
    code = main(["verify", str(path)])
    err = capsys.readouterr().err
    assert "internal error" not in err and code in (1, 2)


# ================================================================ 12. the report prints a forged flag
@pytest.mark.xfail(strict=True, reason="reports prints the stored plant.parametric.affine flag "
                                       "('matrices affine in it: yes' for 2 + 0.3 sin(3p))")
def test_report_does_not_print_a_forged_affinity_flag():
    from reports import render_html
    par = parametric({"p": {"min": 0.0, "max": 1.0}}, k="2 + 0.3*sin(3*p)", c="0.6")
    par["affine"] = {"p": True}
    doc = make_result(checker_vertices(par), "position", K=np.array([[5.0, 3.0, 4.0]]), parametric=par)
    html = render_html(doc, {})
    row = html[html.index("matrices affine in it"):]
    row = row[:row.index("</tbody>")]
    assert ">yes<" not in row


# ================================================================ 13. a negative gamma is certified
@functools.lru_cache(maxsize=1)
def _hinf_doc() -> dict:
    return make_result([one_mass(2.0, 0.6), one_mass(3.0, 0.6)], "position", alpha=0.1, hinf=True)


def test_premise_negative_gamma_claim_is_false():
    doc = _hinf_doc()
    K = np.array(doc["gain"]["K"])
    assert position_hinf(K, one_mass(2.0, 0.6), 400) > 0 > -doc["lmi"]["gamma"]   # a norm is >= 0


@pytest.mark.xfail(strict=True, reason="lmi.gamma < 0 is accepted: hinf.v* certify '||T||_inf < gamma' "
                                       "for gamma = -0.054 (LMI (12) is checked at gamma**2)")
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


@pytest.mark.xfail(strict=True, reason="scope.binding checks sha256, feedback and region but not the "
                                       "audited gain: another K is certified as 'made from the design'")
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


@pytest.mark.xfail(strict=True, reason="controller.measurements are never compared with plant.names "
                                       "(issue 10.6): swapped names certify a loop that is unstable as wired")
def test_swapped_measurement_names_are_not_certified():
    doc = copy.deepcopy(_named_doc())
    assert verify(doc, exact=False).verdict is Verdict.CERTIFIED          # the honest file
    doc["controller"]["measurements"] = ["zus-zr", "zs-zus", "int(dzr)"]
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED
