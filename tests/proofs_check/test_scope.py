"""The checker derives the scope itself: exact multi-affinity, interval lifting, binding to the design.

Regression tests for the soundness issues (10 and 16): each builds a results document by hand (plants
written out here, LMIs solved here with cvxpy at the vertices a naive designer would use) and checks
that ``proofs_check`` does not certify a claim that an independent dense sampling of the box refutes.
"""

from __future__ import annotations

import ast
import copy
import functools
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proofs_check import verify
from proofs_check._check import Status, Verdict
from proofs_check._data import parse_result
from proofs_check._interval import Interval, IntervalError, cos, exp, power_int, sin, sqrt
from proofs_check._lifting import Lifter
from proofs_check.scope import canonical_sha256, derive_scope, design_objective

from ._fixtures import make_result


# ---------------------------------------------------------------- plants written out for the tests
def one_mass(k: float, c: float, b: float = 1.0, h: float = 1.0, s: float = 1.0) -> dict:
    """x = [d, v], d' = s v, v' = -k d - c v + b u + h w; output z = d (+0.1 u)."""
    return {"A": np.array([[0.0, s], [-k, -c]]), "B": np.array([[0.0], [b]]),
            "H": np.array([[0.0], [h]]), "C": np.array([[1.0, 0.0]]), "D": np.array([[0.1]]),
            "G": np.array([[0.0]]), "S": np.array([[s]]), "E": np.array([[0.0]])}


def one_mass_parametric(parameters: dict, k: str, c: str, b: str = "1", h: str = "1", s: str = "1",
                        cexpr: str = "1") -> dict:
    return {"parameters": parameters,
            "interval_parameters": [p for p, v in parameters.items() if "min" in v],
            "expressions": {"A": [["0", s], [f"-({k})", f"-({c})"]], "B": [["0"], [b]],
                            "H": [["0"], [h]], "C": [[cexpr, "0"]], "D": [["0.1"]], "G": [["0"]]}}


def dense_box(parameters: dict, count: int = 4000, seed: int = 7) -> dict[str, np.ndarray]:
    """Independent sampler of the box: uniform points, the centre, all one-parameter mid-lines."""
    rng = np.random.default_rng(seed)
    names = [p for p, v in parameters.items() if "min" in v]
    lo = np.array([parameters[p]["min"] for p in names])
    hi = np.array([parameters[p]["max"] for p in names])
    pts = [rng.uniform(size=(count, len(names))), np.full((1, len(names)), 0.5)]
    for i in range(len(names)):
        line = np.full((201, len(names)), 0.5)
        line[:, i] = np.linspace(0, 1, 201)
        pts.append(line)
    unit = np.vstack(pts)
    env = {p: lo[i] + (hi[i] - lo[i]) * unit[:, i] for i, p in enumerate(names)}
    env.update({p: np.full(len(unit), v["value"]) for p, v in parameters.items() if "value" in v})
    return env


@functools.lru_cache(maxsize=4096)
def _parsed(text: str):
    return ast.parse(text, mode="eval").body


_OPS = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide,
        ast.Pow: np.power}
_FNS = {"sqrt": np.sqrt, "sin": np.sin, "cos": np.cos, "exp": np.exp}


def _eval(text: str, env: dict) -> np.ndarray:
    """numpy evaluation of an expression, written here independently of both packages."""
    def ev(n):
        if isinstance(n, ast.Constant):
            return np.float64(n.value)
        if isinstance(n, ast.Name):
            return np.float64(math.pi) if n.id == "pi" else np.asarray(env[n.id], dtype=float)
        if isinstance(n, ast.UnaryOp):
            return -ev(n.operand) if isinstance(n.op, ast.USub) else ev(n.operand)
        if isinstance(n, ast.BinOp):
            return _OPS[type(n.op)](ev(n.left), ev(n.right))
        return _FNS[n.func.id](ev(n.args[0]))
    return ev(_parsed(text))


def plant_at(par: dict, env: dict) -> dict:
    """Plant matrices at the points of ``env`` (arrays -> stacks ``(k, r, c)``; scalars -> matrices)."""
    k = max((np.size(v) for v in env.values()), default=1)
    scalar = all(np.ndim(v) == 0 for v in env.values())
    out = {}
    for key, rows in par["expressions"].items():
        M = np.array([[np.broadcast_to(_eval(t, env), (k,)) for t in row] for row in rows], dtype=float)
        out[key] = M[:, :, 0] if scalar else np.moveaxis(M, 2, 0)
    return out


def worst_sampled(doc: dict, par: dict, count: int = 4000, hinf: bool = False) -> tuple[float, float]:
    """(largest Re eig of the design loop, largest H-inf norm) over the dense sample, numpy only."""
    K = np.array(doc["gain"]["K"])
    v = plant_at(par, dense_box(par["parameters"], count))
    k, n, m = v["B"].shape
    Z = np.zeros
    A = np.concatenate([np.concatenate([v["A"], v["B"]], axis=2), Z((k, m, n + m))], axis=1)
    B = np.concatenate([Z((k, n, m)), np.broadcast_to(np.eye(m), (k, m, m))], axis=1)
    C = np.concatenate([v["C"], v["D"]], axis=2)
    H = np.concatenate([v["H"], Z((k, m, v["H"].shape[2]))], axis=1)
    Acl = A - B @ K
    worst_re = float(np.max(np.linalg.eigvals(Acl).real))
    if not hinf:
        return worst_re, math.nan
    if worst_re >= 0:
        return worst_re, math.inf
    worst_h = 0.0
    I = np.eye(Acl.shape[1])
    for w in np.concatenate([[0.0], np.logspace(-2, 3, 300)]):
        G = C @ np.linalg.solve(1j * w * I - Acl, H.astype(complex))
        worst_h = max(worst_h, float(np.max(np.linalg.norm(G, 2, axis=(1, 2)))))
    return worst_re, worst_h


# ---------------------------------------------------------------- interval arithmetic
@given(st.floats(-5, 5), st.floats(0, 4), st.integers(-4, 5))
@settings(max_examples=200)
def test_interval_enclosures_contain_sampled_values(a, width, k):
    x = Interval(a, a + width)
    samples = np.linspace(x.lo, x.hi, 101)
    for f, g in ((sin, np.sin), (cos, np.cos), (exp, np.exp)):
        y = f(x)
        assert np.all(g(samples) >= y.lo) and np.all(g(samples) <= y.hi)
    if x.lo > 0:
        y = sqrt(x)
        assert np.all(np.sqrt(samples) >= y.lo) and np.all(np.sqrt(samples) <= y.hi)
    if k >= 0 or not x.contains_zero():
        try:
            y = power_int(x, k)
        except IntervalError:   # an underflow to 0 before a division: refused, never wrong
            assert k < 0
            return
        with np.errstate(all="ignore"):
            vals = samples.astype(float) ** k
        assert np.all(vals >= y.lo) and np.all(vals <= y.hi)


def test_interval_refuses_poles_and_domain_errors():
    with pytest.raises(IntervalError, match="containing 0"):
        Interval(1, 2) / Interval(-1, 1)
    with pytest.raises(IntervalError, match="below 0"):
        sqrt(Interval(-1, 1))
    assert sin(Interval(0, 4)).hi == 1.0 and cos(Interval(1, 4)).lo == -1.0


# ---------------------------------------------------------------- exact multi-affinity
BOX = {"e": Interval(-1, 1), "th": Interval(-math.pi, math.pi), "p": Interval(0, 1), "q": Interval(1, 2),
       "r": Interval(2, 3), "Ms": Interval(1.455, 2.45), "kg": Interval.decimal(2.0)}


@pytest.mark.parametrize("text", ["2*p+q", "p*q", "p*q*r", "9/kg*p", "(p+1)*q", "-(p-q)*e", "p**1",
                                  "kg*p/3"])
def test_multi_affine_entries_are_not_lifted(text):
    lifter = Lifter(("e", "th", "p", "q", "r", "Ms"), BOX)
    _, degrees = lifter.transform(text)
    assert not lifter.atoms and all(d == 1 for d in degrees.values())


@pytest.mark.parametrize("text, atom", [("p*q**2", "q ** 2"), ("kg*e*cos(th)", "cos(th)"),
                                        ("sin(4*pi*p)", "sin(4 * pi * p)"), ("p*p", "p * p"),
                                        ("1/q", "1/(q)"), ("sqrt(q)", "sqrt(q)"), ("exp(p)", "exp(p)"),
                                        ("9/Ms", "1/(Ms)")])
def test_non_affine_entries_are_lifted(text, atom):
    lifter = Lifter(("e", "th", "p", "q", "r", "Ms"), BOX)
    lifter.transform(text)
    assert [a.text for a in lifter.atoms.values()] == [atom]


def test_shared_atom_is_one_coordinate_and_quanser_is_proved_on_the_box():
    lifter = Lifter(("Ms",), BOX)
    for text in ("-ks/Ms".replace("ks", "900"), "7.5/Ms", "1/Ms"):
        lifter.transform(text)
    assert len(lifter.atoms) == 1
    atom = next(iter(lifter.atoms.values()))
    assert atom.enclosure.lo <= 1 / 2.45 <= 1 / 1.455 <= atom.enclosure.hi
    assert atom.enclosure.hi - atom.enclosure.lo < (1 / 1.455 - 1 / 2.45) * (1 + 1e-12)


# ---------------------------------------------------------------- regression tests of issue 10 / 16
def _naive_design(par: dict, kind="position", alpha=None, hinf=False, **kw):
    """The LMIs solved at the plants at the corners of the parameter box (the old, unsound scope)."""
    names = [p for p, v in par["parameters"].items() if "min" in v]
    fixed = {p: v["value"] for p, v in par["parameters"].items() if "value" in v}
    corners = []
    for c in itertools.product(*[(par["parameters"][p]["min"], par["parameters"][p]["max"]) for p in names]):
        env = dict(fixed, **dict(zip(names, c, strict=True)))
        v = plant_at(par, env)
        v["S"], v["E"] = v["A"][:1, 1:], v["H"][:1]
        corners.append(v)
    unique = []
    for v in corners:
        if not any(all(np.array_equal(v[k], u[k]) for k in v) for u in unique):
            unique.append(v)
    doc = make_result(unique, kind, alpha=alpha, hinf=hinf, parametric=par, **kw)
    return doc


def test_cos_of_an_interval_parameter_is_not_taken_for_affine():
    """Issue 10.1: kg*e*cos(th) with the corners th = +-pi: the plant at th = 0 is another plant."""
    params = {"e": {"min": -1.0, "max": 1.0}, "th": {"min": -math.pi, "max": math.pi}, "kg": {"value": 3.0}}
    for extra in ("p1", "p2", "p3", "p4", "p5"):   # seven interval parameters in all
        params[extra] = {"min": 0.0, "max": 1.0}
    par = one_mass_parametric(params, k="1 - kg*e*(1+cos(th)) + 0*(p1+p2+p3+p4+p5)", c="0.4")
    doc = _naive_design(par, alpha=0.1)
    worst_re, _ = worst_sampled(doc, par, 1500)
    assert worst_re > -0.1, "the test plant must be outside the region somewhere in the box"
    cert = verify(doc, exact=False)
    assert cert.verdict is not Verdict.CERTIFIED
    scope = next(c for c in cert.checks if c.id == "scope.enclosure")
    assert any(x["expression"] == "cos(th)" for x in scope.evidence["coordinates"])


def test_exp_bump_in_H_is_covered_by_the_enclosure():
    """Issue 16.2: a disturbance gain that peaks between equal-valued corners."""
    params = {"p": {"min": 0.0, "max": 1.0}}
    par = one_mass_parametric(params, k="2", c="0.8", h="0.2 + 5*exp(-(p-0.5)**2/0.01)")
    doc = _naive_design(par, hinf=True)
    _, worst_h = worst_sampled(doc, par, 300, hinf=True)
    assert worst_h > 1.5 * doc["lmi"]["gamma"]
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


def test_hump_in_C_is_covered_by_the_enclosure():
    params = {"p": {"min": -1.0, "max": 1.0}}
    par = one_mass_parametric(params, k="2", c="0.8", cexpr="1 + 2*(1 - p**2)")
    doc = _naive_design(par, hinf=True)
    _, worst_h = worst_sampled(doc, par, 300, hinf=True)
    assert worst_h > 1.2 * doc["lmi"]["gamma"]
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


def test_narrow_lorentzian_stiffness_is_not_certified():
    """Issue 16.3: a feature no grid finds; the enclosure must not be fooled."""
    params = {"p": {"min": 0.0, "max": 1.0}, "w": {"value": 5e-5}}
    par = one_mass_parametric(params, k="1 - 30*w**2/((p-0.5)**2 + w**2)", c="0.5")
    doc = _naive_design(par, alpha=0.2)
    at_peak = plant_at(par, {"p": 0.5, "w": 5e-5})
    K = np.array(doc["gain"]["K"])
    n = 2
    A = np.block([[at_peak["A"], at_peak["B"]], [np.zeros((1, n + 1))]])
    B = np.vstack([np.zeros((n, 1)), np.eye(1)])
    assert np.max(np.linalg.eigvals(A - B @ K).real) > 0
    assert verify(doc, exact=False).verdict is not Verdict.CERTIFIED


def test_parameter_dependent_kinematics_are_refused():
    """Issue 16.1: d' = S(p) v with S equal at both corners; the realized loop uses one S."""
    params = {"p": {"min": -1.0, "max": 1.0}}
    par = one_mass_parametric(params, k="2", c="0.6", s="2/(exp(p)+exp(-p))")
    doc = _naive_design(par, alpha=0.1)
    cert = verify(doc, exact=False)
    assert cert.verdict is not Verdict.CERTIFIED
    kin = next(c for c in cert.checks if c.id == "scope.kinematics")
    assert kin.status is Status.FAIL and "A[0][1]" in kin.evidence["offending_entries"][0]


def test_gamma_claim_needs_the_bounded_real_lmi():
    """Issue 10.2: objective 'feasible' but a gamma kept in the file: LMI (12) is checked."""
    v = one_mass(2.0, 0.5)
    doc = make_result([v, one_mass(3.0, 0.5)], "position", alpha=0.2)
    doc["lmi"]["mu"], doc["lmi"]["gamma"] = 1e-6, 1e-3
    cert = verify(doc, exact=False)
    hinf = [c for c in cert.checks if c.id.startswith("lmi.hinf")]
    assert hinf and cert.verdict is Verdict.NOT_CERTIFIED


def test_results_bound_to_the_design():
    """Issue 10.6: a file whose parametric block was removed and whose vertices were cut to one."""
    par = one_mass_parametric({"m": {"min": 1.0, "max": 2.0}}, k="2/m", c="0.5/m", b="1/m")
    doc = _naive_design(par, alpha=0.2)
    design = {"schema": "lmifb/design/v1", "name": "x",
              "plant": {"parameters": {"m": {"min": 1.0, "max": 2.0}}, "positions": 1,
                        "A": [[0, 1], ["-2/m", "-0.5/m"]], "B": [[0], ["1/m"]], "H": [[0], [1]]},
              "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]}, "feedback": "position",
              "region": {"alpha": 0.2, "radius": None, "theta_deg": None},
              "objective": "feasible"}       # the fixture's (the design's default would be "hinf")
    doc["design"]["source_sha256"] = canonical_sha256(design)
    doc["plant"]["names"] = {"states": ["x1", "x2"], "inputs": ["u1"], "disturbances": ["w1"],
                             "outputs": ["y1"]}        # lmifb's default names: the design names none
    doc["controller"]["measurements"] = ["x1"]         # position feedback measures d = x1 (E = 0)
    doc["controller"]["measurement_kind"] = ["position"]
    assert verify(doc, exact=False, design=design).verdict is Verdict.CERTIFIED
    forged = copy.deepcopy(doc)
    forged["plant"]["parametric"] = None
    forged["plant"]["vertices"] = forged["plant"]["vertices"][:1]
    forged["augmented"]["vertices"] = forged["augmented"]["vertices"][:1]
    alone = verify(forged, exact=False)
    assert "convex hull of the 1 stored vertices" in alone.scope      # honest about its set
    assert verify(forged, exact=False, design=design).verdict is Verdict.NOT_CERTIFIED
    other = copy.deepcopy(design)
    other["plant"]["parameters"]["m"]["max"] = 3.0
    cert = verify(doc, exact=False, design=other)
    assert "scope.binding" in cert.failed


@pytest.mark.parametrize(("extra", "default"), [({}, "hinf"), ({"output": None}, "min-gain")])
def test_objective_omitted_by_the_design_is_bound_by_its_default(extra, default):
    """A design without "objective" is designed with lmifb's default (hinf with H-inf data, plant H
    and output C; else min-gain): a stored objective other than that default is not this design's."""
    design = {"schema": "lmifb/design/v1", "name": "x",
              "plant": {"parameters": {"m": {"min": 1.0, "max": 2.0}}, "positions": 1,
                        "A": [[0, 1], ["-2/m", "-0.5/m"]], "B": [[0], ["1/m"]], "H": [[0], [1]]},
              "output": {"C": [[1, 0]], "D": [[0.1]], "G": [[0]]}, "feedback": "position",
              "region": {"alpha": 0.2, "radius": None, "theta_deg": None}}
    design = {k: v for k, v in {**design, **extra}.items() if v is not None}
    assert design_objective(design) == default
    for stored in ("hinf", "min-gain", "feasible"):
        doc = _naive_design(one_mass_parametric({"m": {"min": 1.0, "max": 2.0}}, k="2/m", c="0.5/m",
                                                b="1/m"), alpha=0.2)
        doc["design"]["objective"] = stored
        doc["design"]["source_sha256"] = canonical_sha256(design)
        cert = verify(doc, exact=False, design=design)
        binding = next(c for c in cert.checks if c.id == "scope.binding")
        problems = " ".join(binding.evidence["problems"])
        assert ("objective" in problems) is (stored != default), problems


def test_parametric_without_parameters_does_not_crash():
    """Issue 10.7."""
    par = one_mass_parametric({}, k="2", c="0.5")
    doc = make_result([one_mass(2.0, 0.5)], "position", alpha=0.2, parametric=par)
    doc["plant"]["parametric"].pop("parameters")
    cert = verify(doc, exact=False)
    assert cert.verdict is Verdict.CERTIFIED and "no interval parameter" in cert.scope


# ---------------------------------------------------------------- controls that must stay certified
def _scope_vertices(par) -> list[dict]:
    stub = make_result([one_mass(2.0, 0.5)], "position", K=np.ones((1, 3)), parametric=par)
    scope = derive_scope(parse_result(stub))
    return [{k: getattr(v, k) for k in ("A", "B", "H", "C", "D", "G")} for v in scope.vertices]


def _scoped_design(par, alpha=0.2, hinf=False):
    """The LMIs solved at the checker's own scope vertices (a correct designer)."""
    vertices = [dict(d, S=d["A"][:1, 1:], E=d["H"][:1]) for d in _scope_vertices(par)]
    return make_result(vertices, "position", alpha=alpha, hinf=hinf, parametric=par)


@pytest.mark.parametrize("params, k, c", [
    ({"p": {"min": 1.0, "max": 2.0}, "q": {"min": 0.5, "max": 1.0}}, "p*q", "0.5 + 0.1*p"),
    ({"p": {"min": 1.0, "max": 2.0}, "q": {"min": 0.5, "max": 1.0}, "r": {"min": 1.0, "max": 1.5}},
     "p*q*r", "0.6"),
    ({"p": {"min": 2.0, "max": math.nextafter(2.0, 3.0)}}, "p", "0.5"),
    ({"m1": {"min": 1.0, "max": 2.0}, "m2": {"min": 0.5, "max": 1.0}}, "3/(m1+m2)", "0.5"),
])
def test_controls_stay_certified(params, k, c):
    par = one_mass_parametric(params, k=k, c=c)
    doc = _scoped_design(par)
    cert = verify(doc)
    assert cert.verdict is Verdict.CERTIFIED, cert.failed + cert.inconclusive
    worst_re, _ = worst_sampled(doc, par, 300)
    assert worst_re < -0.2


# ---------------------------------------------------------------- property: certified => no sampled violation
_LEAVES = ["p", "q", "0.5", "1.5", "2"]


@st.composite
def expressions(draw, depth=3):
    if depth == 0 or draw(st.booleans()):
        return draw(st.sampled_from(_LEAVES))
    kind = draw(st.sampled_from(["+", "-", "*", "/", "**", "sqrt", "sin", "cos", "exp"]))
    a = draw(expressions(depth=depth - 1))
    if kind in ("sqrt",):
        return f"sqrt(1 + ({a})**2)"
    if kind in ("sin", "cos", "exp"):
        return f"{kind}({a})" if kind != "exp" else f"exp(0.3*sin({a}))"
    b = draw(expressions(depth=depth - 1))
    if kind == "/":
        return f"({a})/(2 + sin({b}))"
    if kind == "**":
        return f"({a})**2"
    return f"({a}) {kind} ({b})"


def _design_for(par: dict, mode: str, seed: int, alpha: float) -> dict:
    """scoped: LMIs at the checker's scope vertices; naive: X, M from the corners of the box, stored
    with the scope vertices (so only the proof decides); gain: a random gain, audit mode."""
    if mode == "scoped":
        return _scoped_design(par, alpha=alpha)
    scoped = _scoped_design(par, alpha=alpha)
    if mode == "naive":
        naive = _naive_design(par, alpha=alpha)
        for key in ("lmi", "gain", "controller"):
            scoped[key] = naive[key]
        return scoped
    rng = np.random.default_rng(seed)
    K = np.array([[rng.uniform(-0.5, 3), rng.uniform(-0.5, 3), rng.uniform(0.0, 3)]])
    vertices = [dict(v, S=np.array(v["A"])[:1, 1:], E=np.array(v["H"])[:1])
                for v in _scope_vertices(par)]
    return make_result(vertices, "position", alpha=alpha, K=K, parametric=par)


@given(expressions(), expressions(), st.sampled_from(["scoped", "naive", "gain"]), st.integers(0, 99))
@settings(max_examples=40, deadline=None)
def test_certified_claims_survive_dense_sampling(k_expr, c_expr, mode, seed):
    params = {"p": {"min": 0.0, "max": 1.0}, "q": {"min": -1.0, "max": 1.0}}
    par = one_mass_parametric(params, k=f"1 + 0.5*sin({k_expr})", c=f"0.6 + 0.3*cos({c_expr})")
    try:
        doc = _design_for(par, mode, seed, alpha=0.15)
    except (TypeError, ValueError, np.linalg.LinAlgError):
        return   # the test's own solver found nothing to check
    if mode != "gain" and doc["lmi"]["X"] is None:
        return
    cert = verify(doc, exact=mode != "gain")
    _OUTCOMES.append((mode, cert.verdict))
    if cert.verdict is Verdict.CERTIFIED:
        worst_re, _ = worst_sampled(doc, par, 2000)
        assert worst_re < -0.15 + 1e-9


_OUTCOMES: list = []


def test_property_run_certified_some_and_refused_some():
    """The property above must have exercised both outcomes (else it asserted nothing)."""
    if not _OUTCOMES:
        pytest.skip("property test not run in this session")
    verdicts = {v for _, v in _OUTCOMES}
    assert Verdict.CERTIFIED in verdicts and len(verdicts) > 1, _OUTCOMES
