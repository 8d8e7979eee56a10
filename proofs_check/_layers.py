"""Two proofs of one statement: the floating-point ``lmi`` layer and the exact ``lmi-exact`` layer.

Equation numbers refer to the paper in ``../shared/paper/``. ``lmi.<F>.v<i>`` and
``lmi-exact.<F>.v<i>`` decide the same statement: LMI ``F`` of Theorems 1-2 (Eqs. (12), (14)-(16)) is
negative definite at vertex ``i`` for the stored symmetric part of ``X`` and the stored ``M``, for every
plant within the scope's enclosure radii of that vertex, at the same level ``mu`` and region parameter
(both layers take them from :func:`proofs_check.lmi.region_families`); ``lmi.X`` and ``lmi-exact.X``
both decide ``X > 0``. Each layer is a proof on its own (rigorous rounding bounds / exact rationals),
so when one proves the statement and the other could not decide it, the statement is proved: the
undecided check is marked passed, with the deciding check named in its evidence. Nothing else changes:
a failed check stays failed (a refutation by one layer and a proof by the other is a contradiction, and
it shows as a failure), and a check without a passing twin stays as it is.
"""

from __future__ import annotations

import dataclasses

from ._check import Check, Status

_FLOAT, _EXACT = "lmi", "lmi-exact"


def _twin_id(check: Check) -> str | None:
    """The id of the same statement in the other layer, or None for checks without one."""
    if check.id.endswith(".gain"):          # lmi-exact.gain proves the LMIs with M' = K X, not M
        return None
    if check.family == _FLOAT and check.id.startswith(_FLOAT + "."):
        return _EXACT + check.id[len(_FLOAT):]
    if check.family == _EXACT and check.id.startswith(_EXACT + "."):
        return _FLOAT + check.id[len(_EXACT):]
    return None


def reconcile_lmi_layers(checks: list[Check]) -> list[Check]:
    """``checks`` with every inconclusive ``lmi``/``lmi-exact`` check whose twin passed marked passed."""
    by_id = {c.id: c for c in checks}
    out = []
    for c in checks:
        twin = by_id.get(_twin_id(c) or "")
        if c.status is Status.INCONCLUSIVE and twin is not None and twin.status is Status.PASS \
                and twin.family != c.family:
            c = dataclasses.replace(c, status=Status.PASS, evidence={
                **c.evidence, "decided_by": twin.id,
                "own_status": "inconclusive (margin within this layer's error bound)"})
        out.append(c)
    return out
