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
   (``consistency.scope-vertices``, :func:`proofs_check.scope.derive_scope`) *exactly*
   (``infeasibility.exact-corners``): a Farkas certificate proves infeasibility only for the exact
   data it is checked on, so the stored vertices must be bit for bit the derived corners and every
   enclosure radius of their A and B zero; otherwise the LMIs are proved infeasible at the rounded
   corner plants only, and the verdict is ``inconclusive``. Without the design file the claim is
   about the stored vertices only, and the scope statement says so.

The verdict is then ``not-certified`` (exit 1: nothing can be certified, and that is proved), in every
other case ``inconclusive`` (exit 3); never ``certified``. The diagnosis' own certificates (each family
or vertex alone, the bisection ends) are checked the same way against the sub-problem they claim,
family ``diagnosis``, each bound to the probe it backs (the probe's region holds exactly what its
families need, the certificate's families are theirs, its vertices the probe's), and the bisection
values to the regions of their probes (``diagnosis.bracket:<parameter>``); they inform the engineer
and do not change the verdict.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ._check import Certificate, Check, Status, Verdict
from ._data import ResultFormatError, same_number
from ._interval import Interval
from .infeasibility import check_infeasibility

SCHEMA = "lmifb/infeasible/v1"
#: seconds after which the diagnosis' certificates are no longer checked (reported inconclusive)
DIAGNOSIS_BUDGET_S = 30.0
_REGION_KEYS = ("alpha", "radius", "theta_deg")
EXACT_CORNERS = "infeasibility.exact-corners"
#: what the verdict says when the certificate holds at the stored (rounded) corners only
ROUNDED = ("the LMIs at the rounded corner plants are infeasible (dual certificate verified); the "
           "design's corners are not exactly representable, so infeasibility of the design itself is "
           "not proved")


def _same_region(a: dict[str, Any] | None, b: dict[str, Any] | None) -> bool:
    """The two regions are written with the same numbers, compared exactly: 9007199254740992 and
    9007199254740993 are one double but two radii (a certificate for the smaller disk says nothing
    of the larger; sixth red team), and -0.0 is not 0 (it may stand for a negative decimal)."""
    a, b = a or {}, b or {}
    for key in _REGION_KEYS:
        x, y = a.get(key), b.get(key)
        if (x is None) != (y is None):
            return False
        if x is not None and y is not None and not same_number(x, y):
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


def _probe_problems(probe: dict[str, Any], cert: dict[str, Any], n_vertices: int) -> list[str]:
    """What makes ``cert`` not a certificate of the sub-problem ``probe`` claims (its title: its
    ``families`` at its ``vertices``, for its ``region``): the region holds exactly what the families
    need, the certificate's families are the homogeneous parts of those families (``stability`` for
    ``hinf``, LMI (12)) and its blocks use no other, and the id names the same families / vertices."""
    out: list[str] = []
    fams = [str(f) for f in probe.get("families") or []]
    lmi = [f for f in fams if f != "input-limits"] or ["alpha"]   # input limits alone: with alpha = 0
    region = probe.get("region") or {}
    keys = {"alpha": "alpha", "radius": "radius", "theta": "theta_deg"}
    want = {keys[f] for f in lmi if f in keys}
    have = {k for k in _REGION_KEYS if region.get(k) is not None}
    if have != want:
        out.append(f"the probe's region holds {sorted(have)}, its families {fams} need {sorted(want)}")
    if lmi == ["alpha"] and lmi != fams and region.get("alpha") not in (0, 0.0):
        out.append("input limits alone are probed with alpha = 0")
    expected = (["stability"] if "hinf" in lmi else []) + [f for f in ("alpha", "radius", "theta") if f in lmi]
    inner = cert.get("certificate") or {}
    if list(inner.get("families") or []) != expected:
        out.append(f"the certificate's families {inner.get('families')} are not {expected} (the probe's)")
    implied = {"stability"} if want & {"alpha", "theta_deg"} else set()   # (14) with alpha >= 0, (16)
    used = {b.get("family") for b in inner.get("blocks") or [] if isinstance(b, dict)}
    if not used <= set(expected) | implied:
        out.append(f"the certificate's blocks use {sorted(map(str, used))}, beyond {expected}")
    vertices = list(probe.get("vertices") or [])
    if len(set(map(str, vertices))) != len(vertices):
        out.append("repeated vertices")
    pid = str(probe.get("id") or "")
    named_f = pid.split(":", 1)[1].split("@", 1)[0] if pid.startswith("alone:") else None
    named_v = pid.rsplit("vertex:", 1)[1] if "vertex:" in pid else None
    if named_f is not None and fams != [named_f]:
        out.append(f"the probe {pid!r} has families {fams}")
    if named_v is not None and [str(v) for v in vertices] != [named_v]:
        out.append(f"the probe {pid!r} has vertices {vertices}")
    if pid == "all" and [int(v) for v in vertices] != list(range(1, n_vertices + 1)):
        out.append("the probe 'all' is not at every vertex")
    return out


def _id_conflicts(diag: dict[str, Any]) -> set[str]:
    """Ids shared by probes that differ (in the probe list or at a bracket's ends): a check is found by
    its id, so a second probe with a proved probe's id would borrow that proof."""
    seen: dict[str, Any] = {}
    conflicts: set[str] = set()
    ends = [b.get(end) for b in diag.get("brackets") or [] if isinstance(b, dict)
            for end in ("feasible", "infeasible", "undecided")]
    for probe in (diag.get("probes") or []) + ends:
        if not isinstance(probe, dict):
            continue
        pid = str(probe.get("id"))
        if pid in seen and seen[pid] != probe:
            conflicts.add(pid)
        seen.setdefault(pid, probe)
    return conflicts


def _bracket_checks(brackets: list[Any]) -> list[Check]:
    """``diagnosis.bracket:<parameter>``: the values the report prints are the regions of the probes
    that back them (the infeasible end's certificate is bound to that region by its own check)."""
    out = []
    for b in brackets:
        if not isinstance(b, dict):
            continue
        param, problems = str(b.get("parameter")), []
        for end in ("feasible", "infeasible", "undecided"):
            value, probe = b.get(f"{end}_value"), b.get(end)
            region = (probe or {}).get("region") if isinstance(probe, dict) else None
            got = None if region is None else region.get(param)
            try:
                same = (value is None and probe is None) or (
                    value is not None and got is not None and float(value) == float(got))
            except (TypeError, ValueError):
                same = False
            if not same:
                problems.append(f"{end}_value {value!r} is not its probe's {param} {got!r}")
        out.append(Check(id=f"diagnosis.bracket:{param}", family="diagnosis",
                         title=f"the bisection values of {param} are those of their probes",
                         status=Status.FAIL if problems else Status.PASS,
                         margin=-math.inf if problems else math.inf, tolerance=0.0,
                         evidence={"problems": problems} if problems else {}))
    return out


def _diagnosis_checks(doc: dict[str, Any]) -> list[Check]:
    design, plant = doc.get("design") or {}, doc.get("plant") or {}
    vertices = plant.get("vertices") or []
    diag = doc.get("diagnosis") or {}
    started, out, conflicts = time.perf_counter(), list[Check](), _id_conflicts(diag)
    for probe in (diag.get("probes") or []) + [
            b.get(end) for b in diag.get("brackets") or [] if isinstance(b, dict)
            for end in ("infeasible",) if b.get(end)]:
        cert = probe.get("certificate") if isinstance(probe, dict) else None
        if not isinstance(cert, dict):
            continue
        cid = f"diagnosis.{probe.get('id')}"
        title = f"{', '.join(map(str, probe.get('families') or []))} at vertices {probe.get('vertices')} is infeasible"
        if any(c.id == cid for c in out):
            continue
        if time.perf_counter() - started > DIAGNOSIS_BUDGET_S:
            out.append(Check(id=cid, family="diagnosis", title=title, status=Status.INCONCLUSIVE,
                             margin=math.nan, tolerance=0.0,
                             evidence={"reason": f"not checked: DIAGNOSIS_BUDGET_S = {DIAGNOSIS_BUDGET_S:g} s"}))
            continue
        try:
            subset = [vertices[int(i) - 1] for i in probe.get("vertices") or [] if int(i) >= 1]
            if len(subset) != len(probe.get("vertices") or []):
                subset = []
        except (IndexError, TypeError, ValueError):
            subset = []
        problems = binding_problems(cert, design.get("feedback"), design.get("objective"),
                                    probe.get("region"), subset) if subset else ["unknown vertices"]
        if str(probe.get("id")) in conflicts:   # the report finds a probe's proof by its id
            problems.append(f"two different probes have the id {probe.get('id')!r}")
        try:
            problems += _probe_problems(probe, cert, len(vertices))
        except (TypeError, ValueError, AttributeError, IndexError) as exc:
            problems.append(f"malformed probe: {type(exc).__name__}: {exc}"[:200])
        out.append(_proof(cid, "diagnosis", title, cert, problems))
    return out + _bracket_checks(diag.get("brackets") or [])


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
    return list(scope.checks) + [_exact_corners(plant.get("vertices") or [], scope)], scope.statement


#: the radius bound an exact binary64 number has (``Interval.radius`` is an upper bound rounded up, so
#: a point interval reports the smallest such bound, not 0; any interval of positive width exceeds it)
_POINT = Interval.point(0.0).radius


def _key(A: Any, B: Any) -> tuple[tuple[int, ...], tuple[int, ...], bytes]:
    """The exact value of one plant's ``(A, B)``, shapes included (``-0.0`` and ``0.0`` are the same
    real)."""
    a, b = np.atleast_2d(np.asarray(A, dtype=float)), np.atleast_2d(np.asarray(B, dtype=float))
    return a.shape, b.shape, (np.concatenate([a.ravel(), b.ravel()]) + 0.0).tobytes()


def _exact_corners(stored: list[Any], scope: Any) -> Check:
    """``infeasibility.exact-corners``: a Farkas certificate proves infeasibility only for the exact
    data it is checked on, and no robust version over enclosure radii is available. So the stored
    vertices must be, exactly (as a multiset of reals), the corners the checker derives from the design,
    and every enclosure radius of their A and B must be zero (the corner values are exact binary64
    numbers; LMIs (12)-(16)'s homogeneous parts, all a certificate uses, read only A and B).
    Otherwise: inconclusive (the rounded corner plants are infeasible, the design is not proved)."""
    title = "the stored vertices are exactly the design's corners, exact binary64 numbers"
    reason = None
    try:
        radii = scope.radii
        if radii is None:
            reason = "the checker derived no enclosure of the design's corners"
        elif any(np.any(np.asarray(r.A) > _POINT) or np.any(np.asarray(r.B) > _POINT) for r in radii):
            reason = ("the design's corners are not exactly representable (nonzero enclosure radii: "
                      "decimal literals or rounded expressions)")
        else:
            pool: dict[tuple[tuple[int, ...], tuple[int, ...], bytes], int] = {}
            for v in scope.vertices:
                pool[_key(v.A, v.B)] = pool.get(_key(v.A, v.B), 0) + 1
            for v in stored:
                k = _key(v["A"], v["B"])
                if pool.get(k, 0) <= 0:
                    reason = "a stored vertex is not bit for bit one of the design's corners"
                    break
                pool[k] -= 1
            if reason is None and any(pool.values()):
                reason = "the stored vertices are not all of the design's corners"
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        reason = f"stored vertices unreadable: {type(exc).__name__}: {exc}"[:300]
    if reason is None:
        return Check(id=EXACT_CORNERS, family="infeasibility", title=title, status=Status.PASS,
                     margin=math.inf, tolerance=0.0, evidence={"n_corners": len(stored)})
    return Check(id=EXACT_CORNERS, family="infeasibility", title=title, status=Status.INCONCLUSIVE,
                 margin=math.nan, tolerance=0.0, evidence={"reason": reason})


def _check_regions(doc: dict[str, Any]) -> None:
    """Every region of the document (the design's, the certificate's, each probe's) holds null or
    finite JSON numbers that binary64 can hold: 10**400 is a format error naming the field, not an
    OverflowError deep in a comparison (sixth red team)."""
    cert = (doc.get("infeasibility") or {}).get("dual_certificate")
    probes = (doc.get("diagnosis") or {}).get("probes") if isinstance(doc.get("diagnosis"), dict) else None
    places = [("$.design.region", (doc.get("design") or {}).get("region"))]
    if isinstance(cert, dict):
        places.append(("$.infeasibility.dual_certificate.region", cert.get("region")))
    for i, probe in enumerate(probes if isinstance(probes, list) else []):
        if isinstance(probe, dict):
            places.append((f"$.diagnosis.probes[{i}].region", probe.get("region")))
    for where, region in places:
        if region is None:
            continue
        if not isinstance(region, dict):
            raise ResultFormatError(f"{where}: expected a JSON object")
        for key in _REGION_KEYS:
            value = region.get(key)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ResultFormatError(f"{where}.{key}: not a number")
            try:
                finite = math.isfinite(float(value))
            except OverflowError:
                finite = False
            if not finite:
                raise ResultFormatError(f"{where}.{key}: not a finite binary64 number")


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
    _check_regions(doc)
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
    exact = next((c for c in bound if c.id == EXACT_CORNERS), None)
    if exact is not None and exact.status is not Status.PASS:
        diagnosis = [_at_rounded_corners(c) for c in diagnosis]
    proved = all(c.status is Status.PASS for c in main)
    return Certificate(verdict=Verdict.NOT_CERTIFIED if proved else Verdict.INCONCLUSIVE,
                       checks=tuple(main + diagnosis), scope=_scope_text(doc, main, statement, proved))


def _at_rounded_corners(check: Check) -> Check:
    """A diagnosis proof that holds at the stored (rounded) corners only: not proved for the design."""
    if check.status is not Status.PASS or check.id.startswith("diagnosis.bracket:"):
        return check
    return Check(id=check.id, family=check.family, title=check.title, status=Status.INCONCLUSIVE,
                 margin=math.nan, tolerance=0.0, evidence={"reason": ROUNDED, **check.evidence})


def _scope_text(doc: dict[str, Any], main: list[Check], statement: str | None, proved: bool) -> str:
    region = (doc["design"].get("region") or {})
    where = ", ".join(f"{k} = {region[k]:g}" for k in _REGION_KEYS if region.get(k) is not None)
    count = len(doc["plant"].get("vertices") or [])
    if proved and statement is None:
        return (f"Proved for the stored vertices only: the LMIs of Theorems 1-2 have no common solution "
                f"for the region {where or '(none)'} at the {count} stored plant vertices (dual "
                "certificate checked in exact arithmetic). That these are exactly the design's corners "
                "is not checked without the design file (lmifb verify results.json --design design.json).")
    if proved and statement is not None:
        return (f"Proved: the LMIs of Theorems 1-2 have no common solution for the region {where or '(none)'} "
                f"at the {count} corners of the polytope lmifb designs on for {statement.rstrip('.')} "
                "(exact binary64 corners, stored bit for bit; dual certificate checked in exact arithmetic): "
                "no controller can be certified by this method. A controller for the physical plants "
                "alone is not excluded, only one this method certifies.")
    exact = next((c for c in main if c.id == EXACT_CORNERS), None)
    proof = next((c for c in main if c.id == "infeasibility.proof"), None)
    if exact is not None and exact.status is not Status.PASS and proof is not None \
            and proof.status is Status.PASS:
        return (f"Not proved for the design: {ROUNDED} ({exact.evidence.get('reason')}). The design is "
                "inconclusive, neither certified nor proved impossible.")
    return ("Not proved: the solver reported infeasibility, but no dual certificate bound to this design "
            "was verified; the design is inconclusive, neither certified nor proved impossible.")


__all__ = ["DIAGNOSIS_BUDGET_S", "EXACT_CORNERS", "ROUNDED", "SCHEMA", "binding_problems",
           "verify_infeasible"]
