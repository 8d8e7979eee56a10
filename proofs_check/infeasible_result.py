"""Verify the results document of an infeasible design (schema ``lmifb/infeasible/v1``).

Equation numbers refer to the paper in ``../shared/paper/``; the argument is docs/proofs.md, "Proved
infeasibility". The document claims that the design LMIs of Theorems 1-2 have no solution. The claim
is *proved* only when its dual (Farkas) certificate

1. is bound to the document (``infeasibility.binding``): same feedback kind, objective and region as
   ``design``, and its plant vertices are exactly the stored ``plant.vertices`` (A and B), so that a
   certificate of some other, easier-to-refute problem cannot be passed off as this one;
2. passes :func:`proofs_check.infeasibility.check_infeasibility` (exact rational arithmetic); and,
   when the design file is given, the document was made from it (``scope.binding``, sha256) and its
   stored vertices are the polytope corners the checker derives itself from the design's expressions
   (``consistency.scope-vertices``, :func:`proofs_check.scope.derive_scope`).

The verdict is then ``not-certified`` (exit 1: nothing can be certified, and that is proved), in every
other case ``inconclusive`` (exit 3); never ``certified``. The diagnosis' own certificates (each family
or vertex alone, the bisection ends) are checked the same way against the sub-problem they claim,
family ``diagnosis``; they inform the engineer and do not change the verdict.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ._check import Certificate, Check, Status, Verdict
from ._data import ResultFormatError
from .infeasibility import check_infeasibility

SCHEMA = "lmifb/infeasible/v1"
#: seconds after which the diagnosis' certificates are no longer checked (reported inconclusive)
DIAGNOSIS_BUDGET_S = 30.0
_REGION_KEYS = ("alpha", "radius", "theta_deg")


def _same_region(a: dict[str, Any] | None, b: dict[str, Any] | None) -> bool:
    a, b = a or {}, b or {}
    for key in _REGION_KEYS:
        x, y = a.get(key), b.get(key)
        if (x is None) != (y is None):
            return False
        if x is not None and y is not None and float(x) != float(y):
            return False
    return True


def _same_vertices(cert_vertices: list[Any], plant_vertices: list[Any]) -> bool:
    if len(cert_vertices) != len(plant_vertices):
        return False
    for c, p in zip(cert_vertices, plant_vertices, strict=True):
        for key in ("A", "B"):
            x, y = np.asarray(c.get(key), dtype=float), np.asarray(p.get(key), dtype=float)
            if x.size != y.size or not np.array_equal(x.ravel(), y.ravel()):
                return False
    return True


def binding_problems(cert: dict[str, Any], feedback: Any, objective: Any, region: dict[str, Any] | None,
                     plant_vertices: list[Any]) -> list[str]:
    """What differs between the certificate document and the problem it is claimed for."""
    out = []
    if cert.get("feedback") != feedback:
        out.append(f"feedback {cert.get('feedback')!r} != {feedback!r}")
    if cert.get("objective") != objective:
        out.append(f"objective {cert.get('objective')!r} != {objective!r}")
    if not _same_region(cert.get("region"), region):
        out.append(f"region {cert.get('region')} != {region}")
    try:
        same = _same_vertices((cert.get("plant") or {}).get("vertices") or [], plant_vertices)
    except (TypeError, ValueError, AttributeError):
        same = False
    if not same:
        out.append("plant vertices differ from the ones the claim is about")
    return out


def _proof(cid: str, family: str, title: str, cert: dict[str, Any] | None, problems: list[str]) -> Check:
    """One check: the certificate is bound (``problems`` empty) and proved exactly."""
    if not isinstance(cert, dict):
        return Check(id=cid, family=family, title=title, status=Status.INCONCLUSIVE, margin=math.nan,
                     tolerance=0.0, evidence={"reason": "no dual certificate: the solver's word only"})
    if problems:
        return Check(id=cid, family=family, title=title, status=Status.FAIL, margin=-math.inf,
                     tolerance=0.0, evidence={"reason": "certificate not bound to the claim: "
                                              + "; ".join(problems)})
    checks = check_infeasibility(cert)
    worst = next((c for c in checks if c.status is Status.FAIL), None) or next(
        (c for c in checks if c.status is Status.INCONCLUSIVE), None)
    if worst is None:
        return Check(id=cid, family=family, title=title, status=Status.PASS, margin=checks[-1].margin,
                     tolerance=0.0, evidence=dict(checks[-1].evidence))
    return Check(id=cid, family=family, title=title, status=worst.status, margin=worst.margin,
                 tolerance=0.0, evidence={"failed_check": worst.id, **worst.evidence})


def _main_checks(doc: dict[str, Any]) -> list[Check]:
    design, plant = doc.get("design") or {}, doc.get("plant") or {}
    cert = (doc.get("infeasibility") or {}).get("dual_certificate")
    problems = [] if not isinstance(cert, dict) else binding_problems(
        cert, design.get("feedback"), design.get("objective"), design.get("region"),
        plant.get("vertices") or [])
    return [_proof("infeasibility.proof", "infeasibility",
                   "the dual (Farkas) certificate is this design's and proves its LMIs infeasible (exact)",
                   cert, problems)]


def _diagnosis_checks(doc: dict[str, Any]) -> list[Check]:
    design, plant = doc.get("design") or {}, doc.get("plant") or {}
    vertices = plant.get("vertices") or []
    started, out = time.perf_counter(), list[Check]()
    for probe in ((doc.get("diagnosis") or {}).get("probes") or []) + [
            b.get(end) for b in (doc.get("diagnosis") or {}).get("brackets") or []
            for end in ("infeasible",) if b.get(end)]:
        cert = probe.get("certificate")
        if not isinstance(cert, dict):
            continue
        cid = f"diagnosis.{probe.get('id')}"
        title = f"{', '.join(probe.get('families') or [])} at vertices {probe.get('vertices')} is infeasible"
        if any(c.id == cid for c in out):
            continue
        if time.perf_counter() - started > DIAGNOSIS_BUDGET_S:
            out.append(Check(id=cid, family="diagnosis", title=title, status=Status.INCONCLUSIVE,
                             margin=math.nan, tolerance=0.0,
                             evidence={"reason": f"not checked: DIAGNOSIS_BUDGET_S = {DIAGNOSIS_BUDGET_S:g} s"}))
            continue
        try:
            subset = [vertices[int(i) - 1] for i in probe.get("vertices") or []]
        except (IndexError, TypeError, ValueError):
            subset = []
        problems = binding_problems(cert, design.get("feedback"), design.get("objective"),
                                    probe.get("region"), subset) if subset else ["unknown vertices"]
        out.append(_proof(cid, "diagnosis", title, cert, problems))
    return out


def _design_checks(doc: dict[str, Any], design: Any) -> tuple[list[Check], str | None]:
    """With the design file: the scope checks of :func:`proofs_check.scope.derive_scope` (binding by
    sha256, the enclosure, the kinematic rows) and that the stored plant vertices are the corners the
    checker derives itself (``consistency.scope-vertices``); and the scope statement."""
    from ._data import parse_result
    from .scope import derive_scope

    plant = doc["plant"]
    try:
        n, m = int(plant["n"]), int(plant["m"])
        n_aug = n if doc["design"].get("feedback") == "state" else n + m
        stand_in = {"schema": "lmifb/result/v1", "name": doc.get("name", ""), "design": doc["design"],
                    "plant": plant, "gain": {"K": np.zeros((m, n_aug)).tolist()}, "lmi": None,
                    "controller": {}}
        scope = derive_scope(parse_result(stand_in), design)
    except (ResultFormatError, KeyError, TypeError, ValueError) as exc:
        return [Check(id="scope.binding", family="scope", title="the results document was made from the "
                      "given design", status=Status.FAIL, margin=-math.inf, tolerance=0.0,
                      evidence={"reason": f"{type(exc).__name__}: {exc}"[:500]})], None
    return list(scope.checks), scope.statement


def verify_infeasible(doc: dict[str, Any], design: Any = None) -> Certificate:
    """The certificate of an ``lmifb/infeasible/v1`` document (module docstring); with ``design``
    (the parsed design.json), also that the document was made from it.

    Raises
    ------
    ResultFormatError
        If ``doc`` is not such a document.
    """
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise ResultFormatError(f"$.schema: expected '{SCHEMA}', got {got!r}")
    for key in ("design", "plant", "infeasibility"):
        if not isinstance(doc.get(key), dict):
            raise ResultFormatError(f"$.{key}: missing")
    bound, statement = _design_checks(doc, design) if design is not None else ([], None)
    if any(c.status is Status.FAIL for c in bound):
        # not this design's document: nothing it contains is proved for the design (and not tried)
        main = bound + [Check(id="infeasibility.proof", family="infeasibility", title="the dual certificate "
                              "proves the design LMIs infeasible", status=Status.INCONCLUSIVE, margin=math.nan,
                              tolerance=0.0, evidence={"reason": "not attempted: the document is not "
                                                       "bound to the given design"})]
        diagnosis: list[Check] = []
    else:
        main, diagnosis = _main_checks(doc) + bound, _diagnosis_checks(doc)
    proved = all(c.status is Status.PASS for c in main)
    region = (doc["design"].get("region") or {})
    where = ", ".join(f"{k} = {region[k]:g}" for k in _REGION_KEYS if region.get(k) is not None)
    polytope = ("" if statement is None else
                f" They are the corners of the polytope lmifb designs on for {statement.rstrip('.')}: a "
                "controller for the physical plants alone is not excluded, only one this method certifies.")
    scope = (f"Proved: the LMIs of Theorems 1-2 have no common solution for the region {where or '(none)'} "
             f"at the {len(doc['plant'].get('vertices') or [])} stored plant vertices (dual certificate "
             f"checked in exact arithmetic): no controller can be certified by this method.{polytope}"
             if proved else
             "Not proved: the solver reported infeasibility, but no dual certificate bound to this design "
             "was verified; the design is inconclusive, neither certified nor proved impossible.")
    return Certificate(verdict=Verdict.NOT_CERTIFIED if proved else Verdict.INCONCLUSIVE,
                       checks=tuple(main + diagnosis), scope=scope)


__all__ = ["DIAGNOSIS_BUDGET_S", "SCHEMA", "binding_problems", "verify_infeasible"]
