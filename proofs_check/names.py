"""The realized controller's measurements are the signals the change of variables assumes.

The realized controller of docs/results-format.md reads ``y_m`` in a fixed order: position feedback
``[d; omega]`` (the q position states, then ``omega = int w`` when ``E != 0``, Eqs. (28)-(34)),
velocity feedback ``[v; w]`` (the q velocity states, then ``w`` when ``E != 0``, Fig. 5), state
feedback ``x``. The names in ``controller.measurements`` are what an engineer wires to the sensors, so
they must name exactly those signals of ``plant.names`` in that order (check ``equivalence.measurements``):
swapped names would implement a different, possibly unstable, loop while the matrices are right.
"""

from __future__ import annotations

import numpy as np

from ._check import Check
from ._data import ResultData


def expected_measurements(data: ResultData) -> tuple[list[str], list[str]] | None:
    """``(names, kinds)`` the realization prescribes, or ``None`` when the plant names no states."""
    names = (data.raw.get("plant") or {}).get("names") or {}
    states, dist = list(names.get("states") or []), list(names.get("disturbances") or [])
    if len(states) != data.n:
        return None
    uses_w = data.feedback != "state" and bool(np.any(data.E != 0))
    if uses_w and len(dist) != data.p:
        return None
    if data.feedback == "position":
        extra = [f"int({w})" for w in dist] if uses_w else []
        return states[:data.q] + extra, ["position"] * data.q + ["exogenous-position"] * len(extra)
    if data.feedback == "velocity":
        extra = dist if uses_w else []
        return states[data.q:] + extra, ["velocity"] * data.q + ["exogenous"] * len(extra)
    return states, ["position"] * data.q + ["velocity"] * data.q


def check_measurements(data: ResultData) -> list[Check]:
    """Family ``equivalence``: ``controller.measurements`` (and kinds) are the prescribed signals."""
    expected = expected_measurements(data)
    if expected is None:
        if data.controller.get("measurements"):
            return [Check.from_margin("equivalence.measurements", "equivalence",
                                      "the realized controller's measurements are the signals its "
                                      "matrices assume", float("-inf"), 0.0,
                                      {"reason": "controller.measurements names signals, but "
                                                 "plant.names does not name the plant's states (and "
                                                 "disturbances) to check them against"})]
        return []
    names, kinds = expected
    got_names = list(data.controller.get("measurements") or [])
    got_kinds = list(data.controller.get("measurement_kind") or [])
    ok = got_names == names and got_kinds == kinds
    return [Check.from_margin("equivalence.measurements", "equivalence",
                              "the realized controller's measurements are the signals its matrices assume",
                              float("inf") if ok else float("-inf"), 0.0,
                              {"expected": names, "stored": got_names, "expected_kinds": kinds,
                               "stored_kinds": got_kinds})]


def check_kinds(data: ResultData) -> list[Check]:
    """Family ``consistency``: the document's own labels of what its matrices are -- ``controller.kind``
    and ``controller.nc`` (how lmifb's readers and simulations wire the stored controller) and
    ``augmented.kind`` -- say the feedback the checker verifies (``design.feedback``). A position
    controller relabelled ``velocity`` would be read from the velocities: another, possibly unstable,
    loop, with every matrix unchanged."""
    expected_nc = 0 if data.feedback == "state" else data.m
    found: dict[str, object] = {}
    problems = []
    if data.controller:
        found["controller.kind"] = data.controller.get("kind")
        found["controller.nc"] = data.controller.get("nc")
        if found["controller.kind"] != data.feedback:
            problems.append(f"controller.kind is {found['controller.kind']!r}")
        if type(found["controller.nc"]) is not int or found["controller.nc"] != expected_nc:
            problems.append(f"controller.nc is {found['controller.nc']!r}, the {data.feedback} "
                            f"controller has {expected_nc} states")
    augmented = data.raw.get("augmented")
    if isinstance(augmented, dict):
        found["augmented.kind"] = augmented.get("kind")
        if found["augmented.kind"] != data.feedback:
            problems.append(f"augmented.kind is {found['augmented.kind']!r}")
    elif augmented is not None:
        problems.append("augmented is not an object")
    evidence: dict[str, object] = {"design.feedback": data.feedback, **found}
    if problems:
        evidence["reason"] = "; ".join(problems) + f", but design.feedback is {data.feedback!r}"
    return [Check.from_margin("consistency.kinds", "consistency",
                              "the stored controller and augmented system are labelled with the "
                              "verified feedback", float("-inf") if problems else float("inf"), 0.0,
                              evidence)]
