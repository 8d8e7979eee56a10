"""The one place the report reads ``result["simulations"]`` (tables, summary and figures).

An entry is one run or a scenario whose ``runs`` list holds them (``docs/results-format.md``). Runs
whose time series live in a sibling traces file carry their metrics only until
:func:`reports.traces.attach_traces` puts the arrays back; such runs appear in the tables and are not
drawn. Equation numbers refer to the paper cited in the README.
"""

from __future__ import annotations

from typing import Any


def runs_with_metrics(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Every simulated run, with or without its time series."""
    runs: list[dict[str, Any]] = []
    for entry in result.get("simulations") or []:
        if isinstance(entry, dict) and isinstance(entry.get("runs"), list):
            runs.extend(run for run in entry["runs"] if isinstance(run, dict))
        elif isinstance(entry, dict):
            runs.append(entry)
    return runs


def runs_with_traces(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs that carry their time series (``t``, ``x``, ``u``): the ones that can be drawn."""
    return [run for run in runs_with_metrics(result)
            if all(run.get(key) is not None for key in ("t", "x", "u"))]
