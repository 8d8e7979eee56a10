"""Successful attacks on ``proofs_check.verify`` / ``lmifb-verify`` / ``lmifb verify`` / ``lmifb report``.

Each attack has a *premise* test (passes: the truth, computed independently in this file with numpy,
``fractions`` and ``mpmath``) and an *attack* test that asserts the correct behaviour of the product,
marked ``xfail(strict=True)`` with a one-line reason: when the product is fixed the attack test passes,
strict xfail turns that into a failure, and the marker is to be removed.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from _adv_common import (
    checker_vertices,
    parametric,
)
from _fixtures import make_result

from proofs_check import verify as _verify_full

mpmath.mp.prec = 200


def verify(doc, **kw):
    """proofs_check.verify with a smaller simplex grid (sampled evidence only; keeps the suite fast)."""
    kw.setdefault("grid_points", 200)
    return _verify_full(doc, **kw)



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
