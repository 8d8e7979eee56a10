"""Structured results of the checker: :class:`Check`, :class:`Status`, :class:`Verdict`, :class:`Certificate`.

Equation numbers in this package refer to the paper in ``../shared/paper/`` ("Implementations of Full State
Feedback Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

A check compares a *margin* (how far inside the claimed property the data is, in the check's own units)
with a *tolerance* (the largest error floating point or the method could have made in that margin):

* ``margin >  tolerance``  -> :attr:`Status.PASS`
* ``margin < -tolerance``  -> :attr:`Status.FAIL`
* otherwise                -> :attr:`Status.INCONCLUSIVE` (the data cannot decide it)

A failed check is a result, never an exception.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any


class Status(enum.Enum):
    PASS = "pass"
    FAIL = "fail"
    INCONCLUSIVE = "inconclusive"


class Verdict(enum.Enum):
    CERTIFIED = "certified"
    NOT_CERTIFIED = "not-certified"
    INCONCLUSIVE = "inconclusive"


def classify(margin: float, tolerance: float) -> Status:
    """Status of a check from its margin and tolerance (NaN margin is inconclusive)."""
    if not math.isfinite(margin):
        return Status.FAIL if margin == -math.inf else (
            Status.PASS if margin == math.inf else Status.INCONCLUSIVE)
    if margin > tolerance:
        return Status.PASS
    if margin < -tolerance:
        return Status.FAIL
    return Status.INCONCLUSIVE


def _jsonable(value: Any) -> Any:
    """Plain-JSON form of evidence (numpy arrays and scalars become lists and floats)."""
    import numpy as np  # numpy is a dependency of proofs_check; imported here to keep _check light

    if isinstance(value, np.ndarray):
        if np.iscomplexobj(value):
            return [[float(z.real), float(z.imag)] for z in value.ravel()]
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, complex):
        return [_finite(value.real), _finite(value.imag)]
    if isinstance(value, float):
        return _finite(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


def _finite(x: float) -> float | str | None:
    if math.isfinite(x):
        return float(x)
    if math.isnan(x):
        return None
    return "inf" if x > 0 else "-inf"


@dataclass(frozen=True)
class Check:
    """One verified (or refuted) claim about a design."""

    id: str
    family: str
    title: str
    status: Status
    margin: float
    tolerance: float
    evidence: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return self.status is Status.PASS

    @classmethod
    def from_margin(cls, id: str, family: str, title: str, margin: float, tolerance: float,
                    evidence: dict[str, Any] | None = None) -> Check:
        return cls(id=id, family=family, title=title, status=classify(margin, tolerance),
                   margin=float(margin), tolerance=float(tolerance), evidence=evidence or {})

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "family": self.family, "title": self.title,
                "status": self.status.value, "passed": self.passed,
                "margin": _finite(self.margin), "tolerance": _finite(self.tolerance),
                "evidence": _jsonable(self.evidence)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Check:
        def num(v: Any) -> float:
            if v is None:
                return math.nan
            if v == "inf":
                return math.inf
            if v == "-inf":
                return -math.inf
            return float(v)
        return cls(id=data["id"], family=data["family"], title=data["title"],
                   status=Status(data["status"]), margin=num(data["margin"]),
                   tolerance=num(data["tolerance"]), evidence=data.get("evidence", {}))


@dataclass(frozen=True)
class Certificate:
    """All checks of one design and the verdict derived from them."""

    verdict: Verdict
    checks: tuple[Check, ...]
    scope: str
    checker: str = "proofs_check 0.1.0"

    @property
    def failed(self) -> list[str]:
        return [c.id for c in self.checks if c.status is Status.FAIL]

    @property
    def inconclusive(self) -> list[str]:
        return [c.id for c in self.checks if c.status is Status.INCONCLUSIVE]

    @classmethod
    def from_checks(cls, checks: list[Check], scope: str) -> Certificate:
        """``certified`` only if every check passes; any failure -> ``not-certified``;
        otherwise any inconclusive check (or no checks at all) -> ``inconclusive``."""
        statuses = {c.status for c in checks}
        if Status.FAIL in statuses:
            verdict = Verdict.NOT_CERTIFIED
        elif Status.INCONCLUSIVE in statuses or not checks:
            verdict = Verdict.INCONCLUSIVE
        else:
            verdict = Verdict.CERTIFIED
        return cls(verdict=verdict, checks=tuple(checks), scope=scope)

    def to_json(self) -> dict[str, Any]:
        return {"verdict": self.verdict.value, "checker": self.checker,
                "checks": [c.to_json() for c in self.checks],
                "failed": self.failed, "inconclusive": self.inconclusive, "scope": self.scope}

    def _repr_html_(self) -> str:
        """The verdict, the scope and every check as an HTML table (Jupyter); all text is escaped."""
        from html import escape

        def cell(value: float) -> str:
            return escape(f"{value:.3g}") if math.isfinite(value) else escape(str(value))

        rows = "".join(
            f"<tr><td><code>{escape(c.id)}</code></td><td>{escape(c.family)}</td>"
            f"<td><b>{escape(c.status.value)}</b></td><td>{cell(c.margin)}</td><td>{cell(c.tolerance)}</td>"
            f"<td>{escape(c.title)}</td></tr>" for c in self.checks)
        return (f"<div><p><b>{escape(self.verdict.value.upper())}</b> ({escape(self.checker)}; "
                f"{len(self.checks)} checks, {len(self.failed)} failed, {len(self.inconclusive)} "
                f"inconclusive)</p><p>{escape(self.scope)}</p><table><thead><tr><th>check</th><th>family"
                "</th><th>status</th><th>margin</th><th>tolerance</th><th>claim</th></tr></thead>"
                f"<tbody>{rows}</tbody></table></div>")

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Certificate:
        return cls(verdict=Verdict(data["verdict"]),
                   checks=tuple(Check.from_json(c) for c in data["checks"]),
                   scope=data.get("scope", ""), checker=data.get("checker", ""))
