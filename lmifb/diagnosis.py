"""Why a design is infeasible: each LMI family and each vertex alone, and how far to relax alpha and r.

Equation numbers refer to the paper in ``../shared/paper/``. Run only after :func:`lmifb.synthesize`
failed with an infeasibility (never on the feasible path). Every probe is one :class:`LmiProblem`
(LMIs (12), (14)-(16) and the input limits) on a subset of the constraints:

* **alone**: one family at all vertices, all families at one vertex, one family at one vertex;
* **without**: every family but one, at all vertices (what to drop);
* **bisection**: the largest feasible ``alpha`` with the other constraints kept, and the smallest
  feasible ``r``, each as an interval ``[feasible found, infeasible found]``.

A probe is *feasible* only when the solver's point passes the synthesis self-check (every LMI
re-evaluated at the returned point); *infeasible* is reported with the dual (Farkas) certificate found
by :func:`lmifb._farkas.find_certificate` when there is one (the CLI has ``proofs_check`` prove it
exactly), otherwise as the solver's word only. Anything else is *undecided*.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, replace
from typing import Any

from ._farkas import certificate_document, find_certificate
from ._problem import LmiProblem, state_scaling
from .errors import SolverError
from .lmis.input_limits import input_limit_set
from .model import PlantVertex
from .spec import DesignSpec, Objective, Region

SCHEMA = "lmifb/diagnosis/v1"
#: limit of bisection steps per bound, and of the whole diagnosis in seconds
MAX_STEPS, BUDGET_S = 12, 60.0
#: per-vertex probes only up to this many vertices (each is one solve per family)
MAX_VERTEX_PROBES = 16
LIMITS = "input-limits"        # the pseudo-family of the input-limit constraints
_INFEASIBLE = {"infeasible", "infeasible_inaccurate"}


class Finding(enum.Enum):
    """What one probe found."""

    FEASIBLE = "feasible"                      # solver point passes the self-check
    INFEASIBLE_CERTIFIED = "infeasible-certificate"   # a dual certificate was found (to be proved)
    INFEASIBLE_UNPROVED = "infeasible-unproved"       # the solver says infeasible, no certificate
    UNDECIDED = "undecided"                    # inaccurate, numerical failure, self-check failed


@dataclass(frozen=True)
class Probe:
    """One sub-problem: ``families`` at ``vertices`` (1-based) for ``region``, and what it gave."""

    id: str
    kind: str                       # "alone" | "without" | "full" | "bisection"
    families: tuple[str, ...]
    vertices: tuple[int, ...]
    region: Region
    finding: Finding
    status: str
    certificate: dict[str, Any] | None = None     # certificate_document of the probe, if found

    @property
    def infeasible(self) -> bool:
        return self.finding in (Finding.INFEASIBLE_CERTIFIED, Finding.INFEASIBLE_UNPROVED)

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "kind": self.kind, "families": list(self.families),
                "vertices": list(self.vertices), "region": self.region.to_json(),
                "finding": self.finding.value, "status": self.status, "certificate": self.certificate}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Probe:
        return cls(id=d["id"], kind=d["kind"], families=tuple(d["families"]),
                   vertices=tuple(int(v) for v in d["vertices"]), region=Region(**d["region"]),
                   finding=Finding(d["finding"]), status=d["status"], certificate=d.get("certificate"))


@dataclass(frozen=True)
class Bracket:
    """The bound of ``parameter`` (``alpha`` largest, ``radius`` smallest) with the rest kept."""

    parameter: str
    given: float
    feasible: Probe | None          # best feasible value found (None: none found)
    infeasible: Probe | None        # closest infeasible value found
    steps: int
    undecided: Probe | None = None  # closest-to-feasible probe between them that decided nothing
    note: str | None = None         # why there is no feasible end, in words

    def value(self, probe: Probe | None) -> float | None:
        if probe is None:
            return None
        return getattr(probe.region, self.parameter)

    def to_json(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "given": self.given, "steps": self.steps,
                "feasible_value": self.value(self.feasible),
                "infeasible_value": self.value(self.infeasible),
                "undecided_value": self.value(self.undecided),
                "feasible": None if self.feasible is None else self.feasible.to_json(),
                "infeasible": None if self.infeasible is None else self.infeasible.to_json(),
                "undecided": None if self.undecided is None else self.undecided.to_json(),
                "note": self.note}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Bracket:
        opt = lambda key: None if d.get(key) is None else Probe.from_json(d[key])  # noqa: E731
        return cls(parameter=d["parameter"], given=float(d["given"]), feasible=opt("feasible"),
                   infeasible=opt("infeasible"), steps=int(d["steps"]), undecided=opt("undecided"),
                   note=d.get("note"))


@dataclass(frozen=True)
class InfeasibilityDiagnosis:
    """Every probe of one infeasible design and the bisection brackets."""

    families: tuple[str, ...]       # the families the design imposes (with ``input-limits``)
    n_vertices: int
    probes: tuple[Probe, ...]
    brackets: tuple[Bracket, ...]
    solver: str
    time_s: float
    complete: bool                  # False: the time budget stopped it

    def to_json(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "families": list(self.families), "n_vertices": self.n_vertices,
                "probes": [p.to_json() for p in self.probes],
                "brackets": [b.to_json() for b in self.brackets], "solver": self.solver,
                "time_s": self.time_s, "complete": self.complete}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> InfeasibilityDiagnosis:
        if d.get("schema") != SCHEMA:
            raise ValueError(f"expected schema {SCHEMA!r}, got {d.get('schema')!r}")
        return cls(families=tuple(d["families"]), n_vertices=int(d["n_vertices"]),
                   probes=tuple(Probe.from_json(p) for p in d["probes"]),
                   brackets=tuple(Bracket.from_json(b) for b in d["brackets"]), solver=d["solver"],
                   time_s=float(d["time_s"]), complete=bool(d["complete"]))


class _Prober:
    """Solves the probes of one spec under one time budget."""

    def __init__(self, spec: DesignSpec, solver: str, budget_s: float) -> None:
        from .augment import augment

        self.spec, self.solver = spec, solver
        self.vertices = augment(spec.plant, spec.feedback)
        self.limits = input_limit_set(spec)
        self.deadline = time.perf_counter() + budget_s
        self.out_of_time = False

    def remaining(self) -> float:
        left = self.deadline - time.perf_counter()
        self.out_of_time = self.out_of_time or left <= 0
        return left

    def probe(self, pid: str, kind: str, families: tuple[str, ...], vertices: tuple[int, ...],
              region: Region) -> Probe:
        lmi_fams = [f for f in families if f != LIMITS]
        limits = self.limits if LIMITS in families else None
        if not lmi_fams:                       # input limits alone: with plain stability (alpha = 0)
            lmi_fams, region = ["alpha"], replace(region, alpha=0.0)
        if limits is not None and limits.energy > 0 and "hinf" not in lmi_fams:
            limits = None                      # a disturbance energy needs mu of LMI (12)
        subset = tuple(self.vertices[i - 1] for i in vertices)
        try:
            finding, status, cert = self._solve(subset, lmi_fams, region, limits)
        except (ValueError, ArithmeticError) as exc:    # numpy's LinAlgError is a ValueError
            finding, status, cert = Finding.UNDECIDED, f"error: {exc}"[:200], None
        if cert is not None:
            plant = tuple(self.spec.plant.vertices[i - 1] for i in vertices)
            cert = certificate_document(cert, plant, self.spec.feedback.value,
                                        self.spec.objective.value, region)
        return Probe(pid, kind, families, vertices, region, finding, status, cert)

    def _solve(self, subset: tuple[PlantVertex, ...], families: list[str], region: Region,
               limits: Any) -> tuple[Finding, str, dict[str, Any] | None]:
        from .synthesis import _self_check

        objective = Objective.HINF if "hinf" in families else Objective.FEASIBLE
        eps = self.spec.solver.epsilon
        timeout = max(self.remaining(), 1.0)
        problem = LmiProblem(subset, objective, families, eps, self.spec.solver.scaling,
                             input_limits=limits)
        raw = problem.solve(region, self.solver, timeout, backoff=0.0)
        status = raw.status[:200]
        if raw.status == "optimal" and raw.X is not None:
            try:
                _self_check(subset, families, region, raw)
                return Finding.FEASIBLE, status, None
            except SolverError:
                status = "optimal, but the self-check failed"
        # a certificate proves infeasibility whatever the solver said (as in synthesis)
        for start in (state_scaling(subset), None):
            cert = find_certificate(subset, families, region, start, solver="CLARABEL")
            if cert is not None:
                return Finding.INFEASIBLE_CERTIFIED, status, cert
        found = Finding.INFEASIBLE_UNPROVED if raw.status in _INFEASIBLE else Finding.UNDECIDED
        return found, status, None


def design_families(spec: DesignSpec) -> tuple[str, ...]:
    """The families the design imposes: ``hinf``, the region's, and ``input-limits`` when stated."""
    fams = (["hinf"] if spec.objective is Objective.HINF else []) + spec.region.families()
    return tuple(fams + ([LIMITS] if input_limit_set(spec) is not None else []))


def diagnose_infeasibility(spec: DesignSpec, solver: str | None = None,
                           budget_s: float = BUDGET_S) -> InfeasibilityDiagnosis:
    """Probe the sub-problems of an infeasible ``spec`` (module docstring), within ``budget_s``."""
    t0 = time.perf_counter()
    name = solver or spec.solver.name
    pr = _Prober(spec, name, budget_s)
    fams, nv = design_families(spec), len(pr.vertices)
    everyone = tuple(range(1, nv + 1))
    probes = [pr.probe("all", "full", fams, everyone, spec.region)]
    probes += _alone_and_without(pr, fams, everyone, spec.region)
    brackets = []
    bisect = probes[0].finding is not Finding.FEASIBLE   # else the failure was numerical: no bound
    if bisect and spec.region.alpha is not None and pr.remaining() > 0:
        brackets.append(_alpha_bracket(pr, fams, everyone, spec.region, probes[0]))
    if bisect and spec.region.radius is not None and pr.remaining() > 0:
        rest = set(fams) - {"radius"}
        without = next((p for p in probes if p.vertices == everyone and set(p.families) == rest), None)
        brackets.append(_radius_bracket(pr, fams, everyone, spec.region, probes[0], without))
    return InfeasibilityDiagnosis(families=fams, n_vertices=nv, probes=tuple(probes),
                                  brackets=tuple(brackets), solver=name,
                                  time_s=time.perf_counter() - t0, complete=not pr.out_of_time)


def _alone_and_without(pr: _Prober, fams: tuple[str, ...], everyone: tuple[int, ...],
                       region: Region) -> list[Probe]:
    out = []
    for f in fams:
        if len(fams) > 1 and pr.remaining() > 0:
            out.append(pr.probe(f"alone:{f}", "alone", (f,), everyone, _only(region, (f,))))
        if len(fams) > 2 and pr.remaining() > 0:      # with two families "without" one is "alone"
            rest = tuple(g for g in fams if g != f)
            out.append(pr.probe(f"without:{f}", "without", rest, everyone, _only(region, rest)))
    if 1 < len(everyone) <= MAX_VERTEX_PROBES:
        for i in everyone:
            if pr.remaining() <= 0:
                break
            out.append(pr.probe(f"vertex:{i}", "alone", fams, (i,), region))
            for f in fams if len(fams) > 1 else ():
                out.append(pr.probe(f"alone:{f}@vertex:{i}", "alone", (f,), (i,), _only(region, (f,))))
    return out


def _only(region: Region, fams: tuple[str, ...]) -> Region:
    """``region`` with the constraints not in ``fams`` left out."""
    return Region(alpha=region.alpha if "alpha" in fams else None,
                  radius=region.radius if "radius" in fams else None,
                  theta_deg=region.theta_deg if "theta" in fams else None)


def _alpha_bracket(pr: _Prober, fams: tuple[str, ...], everyone: tuple[int, ...], region: Region,
                   full: Probe) -> Bracket:
    """Largest feasible alpha in ``[0, given]`` with the rest kept (Eq. (14) is monotone in alpha:
    feasible at ``alpha`` implies feasible at every smaller ``alpha >= 0``)."""
    given = float(region.alpha or 0.0)
    at = lambda a, k: pr.probe(f"bisection:alpha:{k}", "bisection", fams, everyone,  # noqa: E731
                               replace(region, alpha=a))
    bad = full if full.infeasible else None
    good = at(0.0, 0)
    if good.finding is not Finding.FEASIBLE:
        note = ("even alpha = 0 (plain stability) is infeasible with the other constraints kept"
                if good.infeasible else "alpha = 0 with the other constraints kept was undecided")
        return Bracket("alpha", given, None, good if good.infeasible else bad, 1, None, note)
    return _bisect(pr, "alpha", given, good, bad or full, at, lambda p: p.finding is Finding.FEASIBLE)


def _radius_bracket(pr: _Prober, fams: tuple[str, ...], everyone: tuple[int, ...], region: Region,
                    full: Probe, without: Probe | None) -> Bracket:
    """Smallest feasible r with the rest kept: r is doubled until feasible (at most 20 times), then
    bisected; when the problem without the disk is not feasible, no r helps."""
    given = float(region.radius or 0.0)
    at = lambda r, k: pr.probe(f"bisection:radius:{k}", "bisection", fams, everyone,  # noqa: E731
                               replace(region, radius=r))
    bad = full
    if without is not None and without.infeasible:
        return Bracket("radius", given, None, bad if bad.infeasible else None, 0, None,
                       "without the disk the problem is infeasible too (" + without.id + ")")
    good, steps = None, 0
    r = given
    while good is None and steps < 20 and pr.remaining() > 0:
        r, steps = 2.0 * r, steps + 1
        p = at(r, steps)
        if p.finding is Finding.FEASIBLE:
            good = p
        elif p.infeasible:
            bad = p
    if good is None:
        return Bracket("radius", given, None, bad if bad.infeasible else None, steps, None,
                       f"no feasible r up to {r:.6g} (doubled {steps} times)")
    b = _bisect(pr, "radius", given, good, bad, at, lambda p: p.finding is Finding.FEASIBLE, steps)
    return b


def _bisect(pr: _Prober, parameter: str, given: float, good: Probe, bad: Probe, at: Any, ok: Any,
            steps: int = 1) -> Bracket:
    """Bisect between a feasible and a not-feasible probe. An undecided midpoint is searched past
    like an infeasible one (the feasible end stays one that passed the self-check), but it is kept
    apart: the infeasible end is always a probe that the solver or a certificate called infeasible."""
    lo, hi = getattr(good.region, parameter), getattr(bad.region, parameter)
    undecided = None if bad.infeasible else bad
    worst = bad if bad.infeasible else None
    for _ in range(MAX_STEPS):
        if abs(hi - lo) <= 1e-4 * max(abs(lo), abs(hi), 1e-12) or pr.remaining() <= 0:
            break
        steps += 1
        p = at(0.5 * (lo + hi), steps)
        if ok(p):
            good, lo = p, getattr(p.region, parameter)
            continue
        hi = getattr(p.region, parameter)
        if p.infeasible:
            worst = p
        else:
            undecided = p
    if undecided is not None and worst is not None and _between(parameter, undecided, worst, good):
        undecided = None              # an undecided probe beyond the infeasible end says nothing
    return Bracket(parameter, given, good, worst, steps, undecided)


def _between(parameter: str, undecided: Probe, worst: Probe, good: Probe) -> bool:
    """True when ``undecided`` lies on the far side of ``worst`` (seen from ``good``)."""
    u, w, g = (float(getattr(p.region, parameter)) for p in (undecided, worst, good))
    return abs(u - g) > abs(w - g)


__all__ = ["BUDGET_S", "Bracket", "Finding", "InfeasibilityDiagnosis", "LIMITS", "MAX_STEPS", "Probe",
           "SCHEMA", "design_families", "diagnose_infeasibility"]
