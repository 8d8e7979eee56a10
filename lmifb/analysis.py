"""Worst-case analysis of a given gain: sampled lower bounds and certified upper bounds.

Equation numbers refer to the paper cited in README.md. For the design closed loop of Eq. (6) (the
gain ``K`` of a :class:`~lmifb.result.Design`, synthesized or audited) and each quantity

* ``hinf``: the H-infinity norm from w to y (worst case: the largest),
* ``decay-rate``: ``-max Re(lambda)`` (region alpha of Eq. (13); worst case: the smallest),
* ``spectral-radius``: ``max |lambda|`` (region r; worst case: the largest),
* ``sector-angle``: ``max atan(|Im lambda| / -Re lambda)`` in degrees (region theta; the largest),

:func:`analyze` returns an interval that contains the true worst case over the plants of the design:

* one end is **sampled** over the PHYSICAL parameter box (the plant evaluated from its expressions;
  for a plant given by vertices, over the simplex): scrambled Sobol starts, then bounded Nelder-Mead
  from the best starts (:mod:`lmifb._worst_search`). Each sampled value is attained by a plant of the
  box, so it is a bound from the inside (``hinf`` uses the certified lower bound of
  :func:`proofs_check.hinf_norm`; eigenvalues are floating point, i.e. evidence);
* the other end is **certified** by an analysis LMI over the vertices of the design's polytope: the
  common-X (quadratic) condition and the parameter-dependent Lyapunov function ``X(beta) = sum
  beta_i X_i`` with the extended conditions of ``docs/proofs.md`` ("Parameter-dependent
  certificates"), each proved by :mod:`proofs_check.pdlf` from the plain results document.

The conservatism ratio is ``upper / lower`` of that interval (1 means the certificate is tight).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import _pdlf_bounds as bounds
from ._worst_search import SearchSpace, search_worst
from .result import Design

SCHEMA = "lmifb/worst-case/v1"
QUANTITIES = {"hinf": ("hinf", True), "alpha": ("decay-rate", False),
              "radius": ("spectral-radius", True), "theta": ("sector-angle", True)}


@dataclass(frozen=True)
class Bound:
    """The worst case of one quantity: sampled and certified ends, and where the sample was taken.

    ``worst_is_largest``: the worst case is the supremum (hinf, radius, angle), so the interval is
    ``[sampled, certified]``; otherwise (decay rate) it is ``[certified, sampled]``. ``spec`` is the
    design's own requirement (alpha, r, theta, or the printed gamma), ``None`` if it has none.
    """

    quantity: str
    family: str
    worst_is_largest: bool
    sampled: float
    where: dict[str, float]
    quadratic: float | None
    parameter_dependent: float | None
    spec: float | None = None
    evaluations: int = 0

    def interval(self, certified: float | None) -> tuple[float | None, float | None]:
        """``(lower, upper)`` with the given certified end."""
        if self.worst_is_largest:
            return self.sampled, certified
        return certified, self.sampled

    def ratio(self, certified: float | None) -> float | None:
        """Conservatism ``upper / lower`` (None without a certificate or with a lower end <= 0)."""
        lo, hi = self.interval(certified)
        if lo is None or hi is None or not lo > 0:
            return None
        return hi / lo

    @property
    def margin(self) -> float | None:
        """Sampled worst value against the requirement (> 0: the requirement holds there)."""
        if self.spec is None:
            return None
        return self.spec - self.sampled if self.worst_is_largest else self.sampled - self.spec

    def to_json(self) -> dict[str, Any]:
        return {"quantity": self.quantity, "family": self.family,
                "worst_is_largest": self.worst_is_largest,
                "sampled": self.sampled if math.isfinite(self.sampled) else None,
                "where": self.where, "quadratic": self.quadratic,
                "parameter_dependent": self.parameter_dependent, "spec": self.spec,
                "evaluations": self.evaluations,
                "ratio_quadratic": self.ratio(self.quadratic),
                "ratio_parameter_dependent": self.ratio(self.parameter_dependent)}

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> Bound:
        keys = ("quantity", "family", "worst_is_largest", "sampled", "where", "quadratic",
                "parameter_dependent", "spec", "evaluations")
        values = {k: doc[k] for k in keys if k in doc}
        if values.get("sampled") is None:      # not finite (an unstable sampled plant)
            values["sampled"] = math.inf if values["worst_is_largest"] else -math.inf
        return cls(**values)


@dataclass(frozen=True)
class WorstCase:
    """Result of :func:`analyze`: one :class:`Bound` per quantity and the proved certificates."""

    name: str
    feedback: str
    space: str                       # "box" (physical parameters) or "simplex" (vertex weights)
    bounds: tuple[Bound, ...]
    certificates: tuple[dict[str, Any], ...] = field(default=(), repr=False)
    starts: int = 0

    def bound(self, quantity: str) -> Bound:
        """The bound of ``quantity`` (``hinf``, ``decay-rate``, ``spectral-radius``, ``sector-angle``)."""
        for b in self.bounds:
            if quantity in (b.quantity, b.family):
                return b
        raise KeyError(f"no bound for {quantity!r}; have {[b.quantity for b in self.bounds]}")

    def to_json(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "name": self.name, "feedback": self.feedback, "space": self.space,
                "starts": self.starts, "bounds": [b.to_json() for b in self.bounds],
                "certificates": list(self.certificates)}

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> WorstCase:
        if doc.get("schema") != SCHEMA:
            raise ValueError(f"$.schema: expected '{SCHEMA}', got {doc.get('schema')!r}")
        return cls(name=doc["name"], feedback=doc["feedback"], space=doc["space"],
                   bounds=tuple(Bound.from_json(b) for b in doc["bounds"]),
                   certificates=tuple(doc.get("certificates") or ()), starts=int(doc.get("starts", 0)))


def _as_design(source: Design | dict[str, Any] | str | os.PathLike[str]
               ) -> tuple[Design, dict[str, Any] | None]:
    """A :class:`Design` (and the design document, when given one) from any accepted input."""
    if isinstance(source, Design):
        return source, None
    doc = source if isinstance(source, dict) else json.loads(Path(source).read_text(encoding="utf-8"))
    if doc.get("schema") == "lmifb/result/v1":
        return Design.from_json(doc), None
    from .design_file import load_design
    from .pipeline import design

    return design(load_design(doc)), doc


def _families(design: Design) -> list[tuple[str, float | None]]:
    """Analysed families: hinf (with a disturbance and an output), alpha always (stability), r, theta."""
    spec, plant = design.spec, design.spec.plant
    out: list[tuple[str, float | None]] = []
    if plant.p > 0 and plant.ny > 0:
        out.append(("hinf", design.gamma))
    out.append(("alpha", spec.region.alpha))
    if spec.region.radius is not None:
        out.append(("radius", spec.region.radius))
    if spec.region.theta_deg is not None:
        out.append(("theta", spec.region.theta_deg))
    return out


def _verifier(doc: dict[str, Any], design_doc: dict[str, Any] | None, exact: bool):
    from proofs_check.pdlf import verify_certificates

    def verify(cert: dict[str, Any]) -> bool:
        checks = verify_certificates(doc, [cert], design=design_doc, exact=exact)
        return all(c.passed for c in checks)
    return verify


def _certified(family: str, loops, sampled: float, kind: str, verify) -> tuple[float, dict] | None:
    if family == "hinf":
        found = bounds.certify_hinf(loops, kind, verify)
        return None if found is None else (math.sqrt(found[0]), found[1])
    if not math.isfinite(sampled):
        return None
    return bounds.bisect_region(loops, family, sampled, kind, verify)


def _bound(design: Design, space: SearchSpace, family: str, spec: float | None, starts: int, seed: int,
           verify) -> tuple[Bound, list[dict[str, Any]]]:
    quantity, largest = QUANTITIES[family]
    sampled, where, count = search_worst(space, quantity, starts, seed)
    K = design.K
    loops = [(v.A - v.B @ K, v.H, v.C - v.D @ K, v.G) for v in design.augmented]
    quad = _certified(family, loops, sampled, "quadratic", verify)
    searched = _certified(family, loops, sampled, "parameter-dependent", verify)
    if family == "hinf":
        squared = lambda r: None if r is None else (r[0] ** 2, r[1])  # noqa: E731
        pd = bounds.best_parameter_dependent(squared(quad), squared(searched), loops, False, verify)
        pd = None if pd is None else (math.sqrt(pd[0]), pd[1])
    else:
        pd = bounds.best_parameter_dependent(quad, searched, loops, not largest, verify)
    certs = [c[1] for c in (quad, pd) if c is not None]
    return Bound(quantity=quantity, family=family, worst_is_largest=largest, sampled=float(sampled),
                 where=where, quadratic=None if quad is None else quad[0],
                 parameter_dependent=None if pd is None else pd[0], spec=spec, evaluations=count), certs


def analyze(design_or_results: Design | dict[str, Any] | str | os.PathLike[str], starts: int = 32,
            seed: int = 0, exact: bool = True) -> WorstCase:
    """Worst-case analysis of the gain of a design: sampled and certified ends of every quantity.

    Parameters
    ----------
    design_or_results
        A :class:`Design`, a results document (``lmifb/result/v1``) or a design document
        (``lmifb/design/v1``, designed first), or the path of either JSON file.
    starts
        Number of scrambled Sobol points of the global stage (the corners of the box are added).
    seed
        Seed of the Sobol scrambling (the analysis is deterministic for a given seed).
    exact
        Prove the certificates in exact rational arithmetic too (:mod:`proofs_check.pdlf`).

    Returns
    -------
    WorstCase
        For each quantity the interval that contains its worst case over the design's plants,

        .. math:: \\text{sampled} \\le \\sup_{\\beta} q(\\beta) \\le \\text{certified}

        (reversed for the decay rate), with ``certified`` from the common-X and from the
        parameter-dependent certificate, only when :mod:`proofs_check.pdlf` proved it.
    """
    design, design_doc = _as_design(design_or_results)
    space = SearchSpace.of(design)
    verify = _verifier(design.to_json(), design_doc, exact)
    found, certs = [], []
    for family, spec in _families(design):
        bound, proved = _bound(design, space, family, spec, starts, seed, verify)
        found.append(bound)
        certs.extend(proved)
    return WorstCase(name=design.spec.name, feedback=design.spec.feedback.value, space=space.kind,
                     bounds=tuple(found), certificates=tuple(certs), starts=starts)
