"""Successful attacks on ``proofs_check.verify`` / ``lmifb-verify`` / ``lmifb verify`` / ``lmifb report``.

Each attack has a *premise* test (passes: the truth, computed independently in this file with numpy,
``fractions`` and ``mpmath``) and an *attack* test that asserts the correct behaviour of the product,
marked ``xfail(strict=True)`` with a one-line reason: when the product is fixed the attack test passes,
strict xfail turns that into a failure, and the marker is to be removed.
"""

from __future__ import annotations

import copy
import functools

import mpmath
import numpy as np
import pytest
from _adv_common import (
    checker_vertices,
    parametric,
)
from _fixtures import make_result, quarter_car

from proofs_check import verify as _verify_full
from proofs_check._check import Verdict
from proofs_check.scope import canonical_sha256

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


@pytest.mark.xfail(strict=True, reason="reports prints the stored plant.parametric.affine flag "
                                       "('matrices affine in it: yes' for 2 + 0.3 sin(3p))")
def test_report_does_not_print_a_forged_affinity_flag():
    html = _forged_report()
    row = html[html.index("matrices affine in it"):]
    row = row[:row.index("</tbody>")]
    assert ">yes<" not in row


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
    doc["plant"]["names"] = dict(copy.deepcopy(_QC_NAMES), outputs=["y"])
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


@pytest.mark.xfail(strict=True, reason="scope.binding does not compare plant.names with the design's "
                                       "names: states and measurements swapped together are certified")
def test_design_binding_covers_the_state_names():
    doc = copy.deepcopy(_honest_named())
    doc["plant"]["names"]["states"] = ["zus-zr", "zs-zus", "dzus", "dzs"]
    doc["controller"]["measurements"] = list(_SWAPPED)
    assert verify(doc, exact=False, design=_QC_DESIGN).verdict is not Verdict.CERTIFIED


@pytest.mark.xfail(strict=True, reason="names.check_measurements returns no check when plant.names is "
                                       "removed: swapped measurement names are certified unverified")
def test_measurement_names_without_plant_names_are_not_certified():
    doc = copy.deepcopy(_honest_named())
    doc["plant"]["names"] = {}
    doc["controller"]["measurements"] = list(_SWAPPED)
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


# ================================================================ 18. the report labels vertices with forged corners
def _one(k: float) -> dict:
    from _adv_common import one_mass
    return one_mass(k, 0.6)


def test_premise_vertex_one_is_the_plant_at_p_zero():
    vertices = checker_vertices(parametric({"p": {"min": 0.0, "max": 1.0}}, k="2 + 0.3*sin(3*p)", c="0.6"))
    assert abs(-vertices[0]["A"][1, 0] - 2.0) < 1e-9 and all(-v["A"][1, 0] <= 2.3 + 1e-9 for v in vertices)


@pytest.mark.xfail(strict=True, reason="reports labels each vertex with the stored (forgeable) "
                                       "plant.parametric.vertex_parameters: 'Vertex 1 - p = 99' for p in [0, 1]")
def test_report_does_not_print_forged_vertex_corners():
    html = _forged_report()
    assert "p = 99" not in html and "p = -42" not in html


# ================================================================ 19. the design's input limits are not bound
_L1, _L2 = _one(2.0), _one(3.0)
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


@pytest.mark.xfail(strict=True, reason="scope.binding does not compare design.limits: a results file "
                                       "with u_max = 1e6 (or no limits) is certified against a design "
                                       "asking u_max = 0.5, which its loop violates")
def test_design_binding_covers_the_input_limits():
    doc = copy.deepcopy(_limits_doc())
    doc["design"]["limits"]["u_max"] = [1e6]
    assert verify(doc, exact=False, design=_LIMITS_DESIGN).verdict is not Verdict.CERTIFIED
