"""Simulation traces out of results.json, into the sibling file ``simulations.npz``.

Equation numbers refer to the paper cited in README.md. results.json is the certificate and must stay
small (well under 1 MB for every shipped example): the time series of each simulated run move to
``simulations.npz`` (``numpy.savez_compressed``, float arrays only, read with ``allow_pickle=False``), and
each run keeps its metrics and ``"traces": {"file", "sha256", "keys"}``. The array of key
``"3/design_loop.x"`` is the field ``design_loop.x`` of run 3; ``reports.traces.attach_traces`` is the
inverse. The file is listed with its sha256 in MANIFEST.json like every other output.
"""

from __future__ import annotations

import copy
import hashlib
import io
from typing import Any

import numpy as np

TRACES_FILE = "simulations.npz"
TRACE_FIELDS = ("t", "x", "u", "u_command", "xi", "omega", "w", "absolute_positions",
                "design_loop.x", "design_loop.u")


def split_traces(doc: dict[str, Any]) -> tuple[dict[str, Any], bytes | None]:
    """``(doc without time series, content of simulations.npz)``; ``(doc, None)`` without simulations.

    Fields that are null (``u_command`` without saturation, ``w`` in position mode, ...) stay in the run.
    """
    runs = doc.get("simulations")
    if not runs:
        return doc, None
    arrays: dict[str, np.ndarray] = {}
    slim_runs, keys_of = [], []
    for i, run in enumerate(runs):
        slim, keys = copy.deepcopy(run), []
        for field in TRACE_FIELDS:
            value = _pop(slim, field)
            if value is not None:
                arrays[f"{i}/{field}"] = np.asarray(value, dtype=float)
                keys.append(f"{i}/{field}")
        if slim.get("design_loop") == {}:
            del slim["design_loop"]
        slim_runs.append(slim)
        keys_of.append(keys)
    buffer = io.BytesIO()
    save: Any = np.savez_compressed      # numpy's stub types **arrays as its keyword options
    save(buffer, **arrays)
    blob = buffer.getvalue()
    digest = hashlib.sha256(blob).hexdigest()
    for slim, keys in zip(slim_runs, keys_of, strict=True):
        if keys:
            slim["traces"] = {"file": TRACES_FILE, "sha256": digest, "keys": keys}
    return {**doc, "simulations": slim_runs}, blob


def _pop(run: dict[str, Any], dotted: str) -> Any:
    *parents, leaf = dotted.split(".")
    target: Any = run
    for part in parents:
        target = target.get(part) if isinstance(target, dict) else None
    if not isinstance(target, dict) or target.get(leaf) is None:
        return None
    return target.pop(leaf)
