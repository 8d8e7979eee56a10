"""One design file, checked as a CI gate does it: design -> simulate -> certify, nothing written.

Equation numbers refer to the paper cited in README.md. :func:`check_design` is what ``lmifb-verify``
does up to the certificate (the same functions of :mod:`lmifb.cli._run`), for front ends that are not
the command line: the pytest plugin :mod:`lmifb.pytest_plugin` turns its verdict into a test outcome.
"""

from __future__ import annotations

import json
import os
from typing import Any

from lmifb.errors import SolverError

from ._outcomes import DeadlineExceeded
from ._run import _design_document, certify, load_and_design, simulate_all
from ._traces import split_traces

DESIGN_MARK = "lmifb/design/v1"


def is_design_file(path: str | os.PathLike[str]) -> bool:
    """A ``.json`` file whose top-level object has ``"schema": "lmifb/design/v1"`` -- decided on the
    parsed JSON, so an escaped spelling (``"lmifb\\/design\\/v1"``) or a schema key far into a large file
    counts -- or whose text names the schema literally (a file that does but is not valid JSON, or is
    too large to read, is a design file too, and fails with the error ``lmifb-verify`` gives)."""
    if not os.fspath(path).endswith(".json"):
        return False
    try:
        with open(path, "rb") as fh:
            data = fh.read(_SNIFF_BYTES + 1)
    except OSError:
        return False
    if DESIGN_MARK.encode() in data:
        return True
    if len(data) > _SNIFF_BYTES:
        return False
    try:
        top = json.loads(data.decode("utf-8"), object_pairs_hook=_Pairs)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return False
    # every "schema" key of the top-level object (a duplicate key is refused by lmifb-verify)
    return isinstance(top, _Pairs) and any(k == "schema" and v == DESIGN_MARK for k, v in top)


class _Pairs(list):
    """A JSON object as its list of (key, value) pairs, duplicates kept."""


_SNIFF_BYTES = 64_000_000      # parse at most this much to decide (lmifb-verify reads 5 MB)


def check_design(path: str | os.PathLike[str], *, simulate: bool = True, solver: str | None = None,
                 timeout: float | None = None) -> dict[str, Any]:
    """The results document of ``path`` with its certificate (``doc["certificate"]["verdict"]``), as
    ``lmifb-verify`` would write it (simulation traces left out).

    Raises
    ------
    lmifb.errors.LmifbError
        As ``lmifb-verify`` meets them (bad input, refused plant, infeasible, solver failure);
        :func:`lmifb.cli.outcome_of` says what each means; the time limit ``timeout`` (seconds)
        ends in a :class:`~lmifb.errors.SolverError` (inconclusive).
    """
    source = os.fspath(path)
    try:
        _, design = load_and_design(source, solver, timeout)
    except DeadlineExceeded:
        raise SolverError(f"{source}: stopped after the time limit of {timeout} s; nothing certified") from None
    doc = design.to_json()
    if simulate:
        doc["simulations"] = simulate_all(doc)
    doc, _ = split_traces(doc)
    doc["certificate"] = certify(doc, _design_document(source))
    return doc
