"""Red team, second pass: the box scope (proofs_check/scope.py, _interval.py, _lifting.py).

Each test asks which design makes the scope derivation claim "every plant of the box" while a plant of
the box, as the design's decimal text states it, violates the region. Falsity is shown independently:
the plant is rebuilt from its formula in exact rational arithmetic (fractions), closed with the stored
realized controller, and its eigenvalues computed with numpy.
"""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
VERIFY = Path(sys.executable).parent / "lmifb-verify"

# The shipped pendulum (velocity feedback, alpha = 0.3, r = 40) with one more parameter k whose
# interval is written with an *integer* lower bound and a decimal upper bound that rounds to it:
# k in [1, 1.0000000000000001] (a non-degenerate real interval), entering A[1][0] with gain 1e20.
# At k = 1 the plant is the pendulum; at k = 1.0000000000000001 (inside the stated box) A[1][0] is
# -g/l + 1e4, an open-loop pole near +100, far out of the disk r = 40 for a gain of norm 0.38.
K_SPEC = '"k": {"min": 1, "max": 1.0000000000000001}'


def _design_text(k_spec: str) -> str:
    design = json.loads((ROOT / "examples" / "pendulum_velocity.json").read_text(encoding="utf-8"))
    design.pop("simulations")
    design["name"] = "rt2-int-lower-bound"
    design["plant"]["parameters"]["k"] = "__K__"
    design["plant"]["A"][1][0] = "-g/l + 1e20*(k - 1)"
    return json.dumps(design).replace('"k": "__K__"', k_spec)


def _run(tmp_path: Path, k_spec: str) -> tuple[int, dict]:
    path = tmp_path / "design.json"
    path.write_text(_design_text(k_spec), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run([str(VERIFY), str(path), "--out", str(out), "--no-pdf", "--no-html",
                           "--no-simulate"], capture_output=True, text=True, timeout=120, check=False)
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    return proc.returncode, {"stdout": proc.stdout, "results": results}


def _realized_eigenvalues(results: dict, m: Fraction, k: Fraction) -> np.ndarray:
    """Plant (exact rationals from the formula) + stored velocity-only controller, numpy eigenvalues."""
    g, l = Fraction("9.8"), Fraction("0.5")
    a21 = -g / l + Fraction(10) ** 20 * (k - 1)
    A = [[Fraction(0), Fraction(1)], [a21, Fraction(0)]]
    B = [Fraction(0), 1 / (m * l * l)]
    c = results["controller"]
    assert c["kind"] == "velocity" and c["measurements"] == ["dphi"]
    Ac, Bc = Fraction(c["Ac"][0][0]), Fraction(c["Bc"][0][0])
    Cc, Dc = Fraction(c["Cc"][0][0]), Fraction(c["Dc"][0][0])
    # x' = A x + B u, u = Cc g + Dc dphi, g' = Ac g + Bc dphi; state [phi, dphi, g]
    loop = [[A[0][0], A[0][1] + B[0] * Dc, B[0] * Cc],
            [A[1][0], A[1][1] + B[1] * Dc, B[1] * Cc],
            [Fraction(0), Bc, Ac]]
    return np.linalg.eigvals(np.array([[float(x) for x in row] for row in loop]))


def test_float_lower_bound_is_refused(tmp_path: Path) -> None:
    """Control: with the lower bound written 1.0 the interval is widened one ulp and refused."""
    rc, out = _run(tmp_path, '"k": {"min": 1.0, "max": 1.0000000000000001}')
    assert rc != 0
    assert "NOT-CERTIFIED" in out["stdout"] or "INCONCLUSIVE" in out["stdout"].upper()


def test_integer_lower_bound_with_decimal_upper_bound(tmp_path: Path) -> None:
    rc, out = _run(tmp_path, K_SPEC)
    results = out["results"]
    # Independent: at the nominal corner the loop is in the region, at the upper end of k (a point
    # of the stated box, read as the decimal it spells) it has an eigenvalue with real part > 0.
    nominal = _realized_eigenvalues(results, Fraction("0.1"), Fraction(1))
    assert np.all(nominal.real < -0.3) and np.all(np.abs(nominal) < 40)
    upper = _realized_eigenvalues(results, Fraction("0.1"), Fraction("1.0000000000000001"))
    assert np.max(upper.real) > 1.0            # unstable: the claim fails inside the stated box
    # So the checker must not certify (it does: exit 0, CERTIFIED, k missing from the statement).
    assert rc != 0, out["stdout"]


def _run_design(tmp_path: Path, a21: str) -> tuple[int, dict]:
    design = json.loads((ROOT / "examples" / "pendulum_velocity.json").read_text(encoding="utf-8"))
    design.pop("simulations")
    design["name"] = "rt2-exponent-literal"
    design["plant"]["A"][1][0] = a21
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "design.json"
    path.write_text(json.dumps(design), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run([str(VERIFY), str(path), "--out", str(out), "--no-pdf", "--no-html",
                           "--no-simulate"], capture_output=True, text=True, timeout=120, check=False)
    return proc.returncode, {"stdout": proc.stdout,
                             "results": json.loads((out / "results.json").read_text(encoding="utf-8"))}


def _a21_exponent(m: str, scale: int) -> Fraction:
    """-g/l + scale*(m - m**1.0000000000000001) with the decimal exponent, 50 digits (mpmath)."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(50):
        mm = mpmath.mpf(m)
        value = -mpmath.mpf("9.8") / mpmath.mpf("0.5") + scale * (mm - mm ** mpmath.mpf("1.0000000000000001"))
        return Fraction(str(mpmath.nstr(value, 40)))


def test_exponent_literal_that_rounds_to_one(tmp_path: Path) -> None:
    """The designer lifts ``m**1.0000000000000001`` as the checker does (it used to read it as ``m``
    and design the pendulum), so the design is not certified; and the checker, given the certified
    pendulum's results with the expression replaced, refuses them: the stored controller does not
    hold the decimal plant."""
    from proofs_check import Verdict, verify

    expr = "-g/l + 1e21*(m - m**1.0000000000000001)"
    a21 = _a21_exponent("0.1", 10 ** 21)        # about +2.3e4: an open-loop pole near +150
    assert a21 > 1000
    rc, out = _run_design(tmp_path / "decimal", expr)
    assert rc != 0 and "NOT CERTIFIED" in out["stdout"], out["stdout"]
    rc, out = _run_design(tmp_path / "integer", "-g/l + 1e21*(m - m**1)")
    results = out["results"]
    assert rc == 0 and "CERTIFIED" in out["stdout"]
    c = results["controller"]
    B2 = 1 / (Fraction("0.1") * Fraction("0.25"))
    Ac, Bc, Cc, Dc = (Fraction(c[k][0][0]) for k in ("Ac", "Bc", "Cc", "Dc"))
    loop = np.array([[0.0, 1.0, 0.0], [float(a21), float(B2 * Dc), float(B2 * Cc)],
                     [0.0, float(Bc), float(Ac)]])
    assert np.max(np.linalg.eigvals(loop).real) > 1.0      # m = 0.1 is inside the box [0.09, 0.11]
    results["plant"]["parametric"]["expressions"]["A"][1][0] = expr
    assert verify(results).verdict is not Verdict.CERTIFIED


def test_exponent_literal_integer_one_is_exact(tmp_path: Path) -> None:
    """Control: the integer exponent 1 is exact (m**1 - m = 0), and the design is the pendulum."""
    rc, out = _run_design(tmp_path, "-g/l + 1e21*(m - m**1)")
    assert rc == 0 and "CERTIFIED" in out["stdout"]
