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
    ok = got_names == names and (not got_kinds or got_kinds == kinds)
    return [Check.from_margin("equivalence.measurements", "equivalence",
                              "the realized controller's measurements are the signals its matrices assume",
                              float("inf") if ok else float("-inf"), 0.0,
                              {"expected": names, "stored": got_names, "expected_kinds": kinds,
                               "stored_kinds": got_kinds})]
