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


def split_traces(doc: dict[str, Any], compress: bool = True) -> tuple[dict[str, Any], bytes | None]:
    """``(doc without time series, content of simulations.npz)``; ``(doc, None)`` without simulations.

    Fields that are null (``u_command`` without saturation, ``w`` in position mode, ...) stay in the run.
    ``compress=False`` stores the arrays uncompressed (the same npz format, read back alike; for
    passing a document to another process, where compressing costs more than it saves).
    """
    runs = doc.get("simulations")
    if not runs:
        return doc, None
    arrays: dict[str, np.ndarray] = {}
    slim_runs, keys_of = [], []
    for i, run in enumerate(runs):
        slim, traces = _slim(run)
        keys = [f"{i}/{field}" for field in TRACE_FIELDS if field in traces]
        arrays.update({f"{i}/{field}": np.asarray(traces[field], dtype=float) for field in TRACE_FIELDS
                       if field in traces})
        slim_runs.append(slim)
        keys_of.append(keys)
    buffer = io.BytesIO()
    save: Any = np.savez_compressed if compress else np.savez   # (stubs type **arrays as options)
    save(buffer, **arrays)
    blob = buffer.getvalue()
    digest = hashlib.sha256(blob).hexdigest()
    for slim, keys in zip(slim_runs, keys_of, strict=True):
        if keys:
            slim["traces"] = {"file": TRACES_FILE, "sha256": digest, "keys": keys}
    return {**doc, "simulations": slim_runs}, blob


def _slim(run: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(run without its non-null trace fields, {dotted field: trace})``; the rest is copied (deep),
    the traces are not (they are the bulk of the document and only read)."""
    slim: dict[str, Any] = {}
    traces: dict[str, Any] = {}
    for key, value in run.items():
        if key == "design_loop" and isinstance(value, dict):
            inner = {}
            for leaf, item in value.items():
                if f"{key}.{leaf}" in TRACE_FIELDS and item is not None:
                    traces[f"{key}.{leaf}"] = item
                else:
                    inner[leaf] = copy.deepcopy(item)
            if inner:                      # an emptied design_loop is dropped
                slim[key] = inner
        elif key in TRACE_FIELDS and value is not None:
            traces[key] = value
        else:
            slim[key] = copy.deepcopy(value)
    return slim, traces
