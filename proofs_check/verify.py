"""Run every check family on a results document and build the :class:`~proofs_check._check.Certificate`.

Equation numbers refer to the paper in ``../shared/paper/``. The document is read through
:func:`proofs_check._data.parse_result` only (plain data, schema ``lmifb/result/v1``); nothing of
``lmifb`` is imported. Families, in order: ``controllability`` and ``theorems`` (Theorems 3-4),
``consistency``, ``lmi`` (Theorems 1-2 in floating point with rigorous error bounds), ``lmi-exact``
(exact rational arithmetic), ``poles``, ``poles-grid``, ``poles-box``, ``hinf``, ``hinf-grid``,
``equivalence`` (realized vs design closed loop) and, in audit mode, ``lyapunov``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._check import Certificate, Check
from ._data import ResultData, ResultFormatError, parse_result
from ._layers import reconcile_lmi_layers
from .scope import Scope, derive_scope

__all__ = ["verify", "verify_file", "ResultFormatError"]


def _guarded(family: str, run: Callable[[], list[Check]]) -> list[Check]:
    """Run a family; a missing optional module or an unexpected error inside one family becomes an
    inconclusive check (so the verdict can never be ``certified``), not a crash of the whole
    verification. A malformed document still raises :class:`ResultFormatError`."""
    try:
        return run()
    except ImportError as exc:
        return [Check.from_margin(f"{family}.unavailable", family, f"{family} checks could not run",
                                  math.nan, 0.0, {"reason": f"import failed: {exc}"})]
    except ResultFormatError:
        raise
    except (ArithmeticError, AssertionError, AttributeError, ValueError, TypeError, KeyError,
            IndexError, np.linalg.LinAlgError) as exc:
        return [Check.from_margin(f"{family}.error", family, f"{family} checks could not be completed",
                                  math.nan, 0.0, {"reason": f"{type(exc).__name__}: {exc}"[:500]})]


def _controllability(data: ResultData) -> list[Check]:
    from .controllability import check_controllability
    return check_controllability(data)


def _hinf(data: ResultData) -> list[Check]:
    from .augment import closed_loop
    from .hinf import check_hinf
    gamma = data.gamma
    if gamma is None and data.mu is not None:
        gamma = math.sqrt(data.mu)
    if gamma is None:
        return []
    loops = [closed_loop(data.feedback, v, data.K) for v in data.vertices]
    return check_hinf([(c.A, c.H, c.C, c.G) for c in loops], gamma)


def _hinf_realized(data: ResultData) -> list[Check]:
    """``hinf.realized.v*`` (and their ``-grid`` twins): the H-infinity norm of the *implemented* loop --
    the plant at every vertex wired to the stored ``Ac, Bc, Cc, Dc`` -- is below the claimed gamma, as
    ``poles.realized`` proves its eigenvalues. The design loop's checks prove the gain K; the stored
    controller is compared with K's change of variables only within rounding-derived thresholds, and
    for an ill-conditioned gain a controller inside them can realize a norm above gamma (fifth red
    team). Not run when the realization carries the omega = integral-of-w states (position feedback
    with E != 0): their exact integrators cancel from w -> z only in exact arithmetic, and that loop's
    norm is covered by the equivalence family alone (docs/proofs.md)."""
    from .equivalence import realized_controller, realized_loop
    from .hinf import check_hinf

    gamma = data.gamma
    if gamma is None and data.mu is not None:
        gamma = math.sqrt(data.mu)
    c = realized_controller(data) if gamma is not None else None
    if c is None:
        return []                      # no claim, or equivalence.realization fails and says why
    size = data.n + c["Ac"].shape[0]
    loops = []
    with np.errstate(invalid="ignore", over="ignore"):
        for v in data.vertices:
            A, H, C, G = realized_loop(data, v, c)
            if A.shape[0] != size:     # omega states: see the docstring
                return []
            loops.append((A, H, C, G))
    return check_hinf(loops, gamma, label_prefix="hinf.realized",
                      subject=", implemented loop (the plant and the stored Ac, Bc, Cc, Dc)")


def _families(data: ResultData, grid_points: int, exact: bool) -> list[tuple[str, Callable]]:
    from . import equivalence, hinf_grid, limits, lmi, poles
    families: list[tuple[str, Callable]] = [
        ("controllability", lambda: _controllability(data)),
        ("lmi", lambda: lmi.check_lmis(data)),
    ]
    if exact:
        from . import exact as exact_layer
        families.append(("lmi-exact", lambda: exact_layer.check_lmis_exact(data)))
    else:           # the implemented K, in the float layer (lmi-exact.gain does it exactly)
        families.append(("lmi", lambda: lmi.check_gain_lmis(data)))
    families += [
        ("poles", lambda: poles.check_poles(data)),
        ("poles", lambda: poles.check_poles_realized(data)),
        ("poles-grid", lambda: poles.check_poles_grid(data, grid_points)),
        ("poles-box", lambda: poles.check_poles_box(data)),
        ("hinf", lambda: _hinf(data)),
        ("hinf", lambda: _hinf_realized(data)),
        ("hinf-grid", lambda: hinf_grid.check_hinf_grid(data)),
        ("equivalence", lambda: equivalence.check_equivalence(data)),
        ("limits", lambda: limits.check_limits(data)),
    ]
    if (data.raw.get("lmi") or {}).get("certificate") == "parameter-dependent":
        from . import pdlf
        families.append(("pdlf", lambda: pdlf.check_document(data, exact)))
    elif data.X is None:
        from . import lyapunov
        families.append(("lyapunov", lambda: lyapunov.check_lyapunov(data)))
    return families


def _vertices(count: int) -> str:
    return "its one vertex" if count == 1 else f"all {count} vertices"


def _scope_words(data: ResultData, scope: Scope, checks: list[Check]) -> str:
    """Words on what was proved over which set (the first sentence is the scope itself)."""
    statuses = {c.status.value for c in checks}
    lead = ("Proved for " if statuses == {"pass"} else
            "Claimed for " if "fail" not in statuses else "Claimed (NOT proved: a check failed) for ")
    if "fail" not in statuses and statuses != {"pass"}:
        lead = "Claimed (not decided: a check is inconclusive) for "
    parts = [lead + scope.statement + "."]
    if data.X is not None:
        parts.append(
            f"How: the LMIs of Theorems 1-2 were re-evaluated at {_vertices(len(data.vertices))} with "
            + ("X = V V^T from the stored factor V and M = K X, both formed exactly " if data.X_factor is not None
               else "the stored X and M ")
            + "(floating point with rigorous rounding bounds that also cover the "
            "enclosure radii of the vertex plants"
            + (", and in exact rational arithmetic" if any(c.family == "lmi-exact" for c in checks) else "")
            + "); they are affine in the plant matrices and share one X, so they hold on the convex hull "
            "of the vertices, which contains every plant of the scope.")
    elif (data.raw.get("lmi") or {}).get("certificate") == "parameter-dependent":
        parts.append("How: parameter-dependent Lyapunov certificates X(beta) = sum beta_i X_i with common "
                     "multipliers (docs/proofs.md, 'Parameter-dependent certificates') were formed and proved "
                     f"at {_vertices(len(data.vertices))} by proofs_check.pdlf, covering the vertex radii; "
                     "the extended LMIs are affine in the plant and in X(beta), so they hold on the polytope.")
    else:
        lyap = [c for c in checks if c.family == "lyapunov" and c.id.endswith(".region")]
        if lyap and lyap[0].passed:
            parts.append("Audit mode: a common Lyapunov matrix was found and verified, so the region "
                         "(quadratic D-stability) of the given gain is proved on the scope.")
        else:
            parts.append("Audit mode: no common Lyapunov matrix was verified; pole placement is only "
                         "sampled (vertex and grid eigenvalues), not proved on the scope.")
    parts.append("Closed-loop eigenvalues and H-infinity norms were also sampled at the vertices, on a "
                 "simplex grid and on the physical box (evidence; a sampled violation is a failure).")
    parts.append("The realized position/velocity controller was checked to be similar to the design "
                 "closed loop at every vertex; both loops are affine in the plant matrices, so the "
                 "similarity holds on the whole scope (for consistent initialization).")
    return " ".join(parts)


def verify(result: dict[str, Any], grid_points: int = 2000, exact: bool = True,
           design: dict[str, Any] | None = None) -> Certificate:
    """Re-derive every claim of a results document and return the certificate.

    Parameters
    ----------
    result
        The parsed JSON document (schema ``lmifb/result/v1``).
    grid_points
        Number of points of the simplex grid of ``poles-grid``.
    exact
        Run the exact rational layer ``lmi-exact`` (slower).
    design
        The design document (parsed ``design.json``) the result claims to come from. The scope is then
        derived from the design's own expressions and ``scope.binding`` checks the stored sha256.

    Returns
    -------
    Certificate
        ``certified`` only if every check passes.

    Raises
    ------
    ResultFormatError
        If the document does not follow ``lmifb/result/v1`` (the message names the field).
    """
    stored = parse_result(result)
    scope = derive_scope(stored, design)
    checks: list[Check] = list(scope.checks)
    checks.extend(_guarded("consistency", lambda: consistency_checks(stored)))
    data = dataclasses.replace(stored, vertices=scope.vertices, radii=scope.radii,
                               parametric=_parametric_of(stored, scope, design))
    for family, run in _families(data, grid_points, exact):
        checks.extend(_guarded(family, run))
    checks = reconcile_lmi_layers(checks)   # one layer's proof decides what the other could not
    return Certificate.from_checks(checks, _scope_words(data, scope, checks))


def _parametric_of(data: ResultData, scope: Scope, design: dict[str, Any] | None) -> dict | None:
    """The expression source the box samplers use: the design's own when a design is given."""
    if design is None or scope.kind == "vertices":
        return data.parametric
    from .scope import _source
    source = _source(data, design)
    if source is None:
        return data.parametric
    params, exprs = source
    return {"parameters": {k: {"min": lo, "max": hi} for k, (lo, hi) in params.items()},
            "expressions": exprs}


def consistency_checks(data: ResultData) -> list[Check]:
    """Family ``consistency`` on the stored document (stored vertices, augmented system, gain)."""
    from . import equivalence, lmi, names
    return (lmi.check_consistency(data) + equivalence.check_gain_blocks(data)
            + names.check_measurements(data) + names.check_kinds(data))


def verify_file(path: str | Path, grid_points: int = 2000, exact: bool = True,
                design: str | Path | None = None) -> Certificate:
    """:func:`verify` on a ``results.json`` file.

    Raises
    ------
    ResultFormatError
        If the file is not valid JSON or not a ``lmifb/result/v1`` document.
    """
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ResultFormatError(f"$: {path} is not valid JSON ({exc})") from None
    design_doc = None
    if design is not None:
        try:
            design_doc = json.loads(Path(design).read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ResultFormatError(f"$: {design} is not valid JSON ({exc})") from None
    return verify(doc, grid_points=grid_points, exact=exact, design=design_doc)
