"""Read the simulation traces of an output folder back into a results document.

Equation numbers refer to the paper in ``../shared/paper/``. ``results.json`` is the certificate and stays
small: the time series of every simulated run (``t``, ``x``, ``u``, ...) live in the sibling file
``simulations.npz`` (numpy, compressed, no pickle), and each run of ``result["simulations"]`` keeps its
metrics and a reference ``"traces": {"file": "simulations.npz", "sha256": ..., "keys": [...]}``
(``docs/results-format.md``). Key ``"3/design_loop.x"`` is the field ``design_loop.x`` of run 3.

This module reads plain files only and never imports :mod:`lmifb`; the simulation figures
(:mod:`reports.sim_figures`) need the traces, the tables need only the metrics.
"""

from __future__ import annotations

import copy
import hashlib
import io
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["TracesError", "attach_traces", "load_result_folder", "trace_reference"]


class TracesError(ValueError):
    """The traces file a results document refers to is corrupt or is not the one it was written with."""


def trace_reference(result: dict[str, Any]) -> dict[str, Any] | None:
    """The ``traces`` reference of the first run that has one (all runs share the file), else None."""
    for run in result.get("simulations") or []:
        if isinstance(run, dict) and isinstance(run.get("traces"), dict):
            return run["traces"]
    return None


def attach_traces(result: dict[str, Any], folder: str | Path | None = None, *,
                  blob: bytes | None = None) -> dict[str, Any]:
    """A copy of ``result`` whose runs carry their time series again.

    Parameters
    ----------
    result : dict
        Results document; runs without a ``traces`` reference are left as they are.
    folder : path, optional
        Folder holding the traces file named by the reference (the folder of results.json).
    blob : bytes, optional
        The traces file's content, instead of reading it from ``folder``.

    Returns
    -------
    dict
        ``result`` itself when nothing refers to a traces file, or when the file is absent (the runs
        then have metrics only, and no figures are drawn); otherwise a copy with the arrays back in
        place of the references (the inline form of the document).

    Raises
    ------
    TracesError
        When the file's sha256 differs from the reference, or it is not a readable npz without pickles.
    """
    ref = trace_reference(result)
    if ref is None:
        return result
    if blob is None:
        path = Path(folder or ".") / str(ref.get("file", ""))
        if not path.is_file():
            return result
        blob = path.read_bytes()
    if hashlib.sha256(blob).hexdigest() != ref.get("sha256"):
        raise TracesError(f"{ref.get('file')}: sha256 differs from the one recorded in results.json "
                          "(the traces belong to another run)")
    arrays = _read_npz(blob, str(ref.get("file")))
    out = copy.deepcopy(result)
    for run in out["simulations"]:
        if isinstance(run, dict) and isinstance(run.get("traces"), dict):
            for key in run.pop("traces").get("keys") or []:
                if key not in arrays:
                    raise TracesError(f"{ref.get('file')}: array {key!r} is missing")
                _set(run, key.split("/", 1)[1], arrays[key].tolist())
    return out


def load_result_folder(folder: str | Path) -> dict[str, Any]:
    """``results.json`` of an output folder, with the traces of ``simulations.npz`` attached."""
    import json

    folder = Path(folder)
    result = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    return attach_traces(result, folder)


def _read_npz(blob: bytes, name: str) -> dict[str, np.ndarray]:
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
            return {key: np.asarray(npz[key], dtype=float) for key in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise TracesError(f"{name}: not a readable npz file of numbers ({exc})") from None


def _set(run: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, leaf = dotted.split(".")
    target = run
    for part in parents:
        target = target.setdefault(part, {})
    target[leaf] = value
