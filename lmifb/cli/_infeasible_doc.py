"""The stored document of an infeasible design (schema ``lmifb/infeasible/v1``) and its verdict.

Equation numbers refer to the paper cited in README.md. Kept apart from :mod:`lmifb.cli._infeasible`
(which prints and writes) so that :mod:`lmifb.cli._outcomes` can decide an exit code from the verdict
without importing the writer (no import cycle).
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from lmifb.errors import InfeasibleError, SolverError

SCHEMA = "lmifb/infeasible/v1"
_INFEASIBLE_STATUS = {"infeasible", "infeasible_inaccurate"}


def infeasible_like(exc: BaseException) -> bool:
    """An :class:`InfeasibleError`, or a :class:`SolverError` whose solver status says infeasible."""
    if isinstance(exc, InfeasibleError):
        return True
    return isinstance(exc, SolverError) and (exc.status or "") in _INFEASIBLE_STATUS


def is_infeasible_document(doc: Any) -> bool:
    return isinstance(doc, dict) and doc.get("schema") == SCHEMA


def infeasible_document(spec: Any, exc: BaseException, diagnosis: Any) -> dict[str, Any]:
    """The plain document (without ``certificate``/``status``, which :func:`certify_infeasible` sets)."""
    from lmifb.result import plant_to_json, versions

    return {"schema": SCHEMA, "kind": "infeasible", "status": None, "name": spec.name,
            "design": spec.to_json(), "plant": plant_to_json(spec.plant),
            "infeasibility": {"message": str(exc), "error": type(exc).__name__,
                              "solver_status": getattr(exc, "status", None),
                              "culprit": getattr(exc, "culprit", None),
                              "dual_certificate": getattr(exc, "certificate", None)},
            "diagnosis": None if diagnosis is None else diagnosis.to_json(),
            "certificate": None, "created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "versions": versions()}


def certify_infeasible(doc: dict[str, Any], design: Any = None) -> dict[str, Any]:
    """``doc`` with the verdict of proofs_check re-derived from the plain data (and bound to the
    parsed ``design``, when given)."""
    from proofs_check.infeasible_result import verify_infeasible

    cert = verify_infeasible(json.loads(json.dumps(doc)), design=design).to_json()
    return dict(doc, certificate=cert, status="proved" if cert["verdict"] == "not-certified" else "not-proved")
