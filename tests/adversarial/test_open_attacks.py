"""Successful attacks on ``proofs_check.verify`` / ``lmifb-verify`` / ``lmifb verify`` / ``lmifb report``.

Each attack has a *premise* test (passes: the truth, computed independently in this file with numpy,
``fractions`` and ``mpmath``) and an *attack* test that asserts the correct behaviour of the product,
marked ``xfail(strict=True)`` with a one-line reason: when the product is fixed the attack test passes,
strict xfail turns that into a failure, and the marker is to be removed.
"""

from __future__ import annotations

import functools

import mpmath
import numpy as np
import pytest
from _adv_common import (
    checker_vertices,
    parametric,
)
from _fixtures import make_result

from proofs_check import verify as _verify_full
from proofs_check._check import Verdict

mpmath.mp.prec = 200


def verify(doc, **kw):
    """proofs_check.verify with a smaller simplex grid (sampled evidence only; keeps the suite fast)."""
    kw.setdefault("grid_points", 200)
    return _verify_full(doc, **kw)


# ================================================================ 12. the report prints forged flags
@functools.lru_cache(maxsize=1)
def _forged_report() -> str:
    """report.html of a document whose plant.parametric carries a forged 'affine' flag and forged
    vertex corners (k = 2 + 0.3 sin(3p) on p in [0, 1]; vertex 1 is the plant at p = 0)."""
    from reports import render_html
    par = parametric({"p": {"min": 0.0, "max": 1.0}}, k="2 + 0.3*sin(3*p)", c="0.6")
    par["affine"] = {"p": True}
    par["vertex_parameters"] = [{"p": 99.0}, {"p": -42.0}]
    doc = make_result(checker_vertices(par), "position", K=np.array([[5.0, 3.0, 4.0]]), parametric=par)
    return render_html(doc, {})


def test_report_does_not_print_a_forged_affinity_flag():
    html = _forged_report()
    row = html[html.index("matrices affine in it"):]
    row = row[:row.index("</tbody>")]
    assert ">yes<" not in row


# ================================================================ 18. the report labels vertices with forged corners
def _one(k: float) -> dict:
    from _adv_common import one_mass
    return one_mass(k, 0.6)


def test_premise_vertex_one_is_the_plant_at_p_zero():
    vertices = checker_vertices(parametric({"p": {"min": 0.0, "max": 1.0}}, k="2 + 0.3*sin(3*p)", c="0.6"))
    assert abs(-vertices[0]["A"][1, 0] - 2.0) < 1e-9 and all(-v["A"][1, 0] <= 2.3 + 1e-9 for v in vertices)


def test_report_does_not_print_forged_vertex_corners():
    html = _forged_report()
    assert "p = 99" not in html and "p = -42" not in html


# ================================================================ 20. a minimal H-infinity design is refused
# No region, objective hinf by default: lmifb's minimum-gamma gain is huge (Bc ~ 7.6e11), the LMIs are
# proved, the realized loop is stable with abscissa -15.87 (mpmath, 60 digits), but the *sampled*
# evidence check poles-box.realized is undecided (tolerance 3.5e4 against margin 15.9) and turns the
# verdict into inconclusive (lmifb-verify exit 3).
_PLAIN_DESIGN = {"schema": "lmifb/design/v1", "name": "adv-plain-hinf",
                 "plant": {"parameters": {"p": {"min": 1.0, "max": 2.0}}, "positions": 1,
                           "A": [[0, 1], ["-(p+1)", "-0.5"]], "B": [[0], ["1"]], "H": [[0], ["1"]]},
                 "output": {"C": [[1, 0]]}, "feedback": "position",
                 "gain_bound": None}   # the paper's LMIs alone: the huge gain this attack is about


@pytest.fixture(scope="module")
def plain_hinf_result(tmp_path_factory) -> dict:
    import json

    import lmifb
    path = tmp_path_factory.mktemp("plain") / "design.json"
    path.write_text(json.dumps(_PLAIN_DESIGN), encoding="utf-8")
    return json.loads(json.dumps(lmifb.design(lmifb.load_design(str(path))).to_json()))


def test_premise_plain_hinf_realized_loop_is_stable(plain_hinf_result):
    mpmath.mp.dps = 60
    c = plain_hinf_result["controller"]
    assert c["measurements"] == ["x1"] and len(c["Ac"]) == 1
    Ac, Bc, Cc, Dc = (mpmath.mpf(c[k][0][0]) for k in ("Ac", "Bc", "Cc", "Dc"))
    for p in (1.0, 1.25, 1.5, 1.75, 2.0):       # realized loop: d' = v, v' = -(p+1) d - 0.5 v + u
        M = mpmath.matrix([[0, 1, 0], [-(p + 1) + Dc, -0.5, Cc], [Bc, 0, Ac]])
        assert max(mpmath.re(e) for e in mpmath.eig(M)[0]) < -15


def test_plain_hinf_design_is_certified(plain_hinf_result):
    assert verify(plain_hinf_result, exact=False, design=_PLAIN_DESIGN).verdict is Verdict.CERTIFIED
