"""Number, matrix and text formatting shared by the HTML and PDF renderers.

The report renders the plain data of a ``results.json`` document (format in
``docs/results-format.md``); equation numbers refer to the paper in ``../shared/paper/``
("Implementations of Full State Feedback Robust Control Designs for Mechanical Systems Using Only
Positions or Velocities Output Feedback"). Nothing here verifies anything: it only turns numbers
into short, readable strings.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

#: Replacement of characters the PDF core fonts cannot draw (used only as a fallback).
_ASCII_WORDS = {
    "γ": "gamma", "μ": "mu", "∞": "inf", "≤": "<=", "≥": ">=", "→": "->", "⇒": "=>",
    "α": "alpha", "β": "beta", "θ": "theta", "σ": "sigma", "ω": "omega", "λ": "lambda",
    "−": "-", "×": "x", "·": "*", "⁻¹": "^-1", "′": "'", "—": "-", "–": "-", "…": "...",
}


def number(value: Any, digits: int = 5) -> str:
    """Format a number with about ``digits`` significant digits.

    Parameters
    ----------
    value : float, int, str or None
        A JSON number, or one of the non-finite spellings ``"inf"``, ``"-inf"``, ``None``.
    digits : int
        Significant digits; scientific notation is used when the magnitude needs it.

    Returns
    -------
    str
        ``"0"`` for exact zero, ``"—"`` for a missing value, ``"∞"`` / ``"−∞"`` for infinities.
    """
    x = to_float(value)
    if x is None:
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    text = f"{x:.{digits}g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent)}"
    return text.replace("-", "−")


def scientific(value: Any, digits: int = 3) -> str:
    """Format a margin or tolerance in scientific notation with ``digits`` significant digits."""
    x = to_float(value)
    if x is None or math.isinf(x):
        return number(value)
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}".replace("-", "−")


def to_float(value: Any) -> float | None:
    """Read a JSON number, accepting the checker's ``"inf"`` / ``"-inf"`` / ``null`` spellings."""
    if value is None:
        return None
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(x) else x


def matrix_table(label: str, rows: Any, row_names: Sequence[str] | None = None,
                 col_names: Sequence[str] | None = None, note: str = "") -> dict[str, Any]:
    """Describe a matrix as a small table of formatted cells.

    Parameters
    ----------
    label : str
        Name shown above the table (``"K"``, ``"A_1"`` ...).
    rows : list of list of float or None
        Row-major nested list; ``[]`` (zero rows) and ``[[], []]`` (zero columns) are allowed.
    row_names, col_names : sequence of str, optional
        Labels used only when their length matches the matrix shape.
    note : str
        A short caption (what the matrix is, which equation).

    Returns
    -------
    dict
        ``label, note, shape, cells, row_names, col_names, empty``.
    """
    data = [list(r) for r in (rows or [])]
    n_rows = len(data)
    n_cols = len(data[0]) if data else 0
    cells = [[number(v) for v in r] for r in data]
    return {
        "label": label, "note": note, "shape": f"{n_rows} × {n_cols}", "cells": cells,
        "row_names": list(row_names) if row_names is not None and len(row_names) == n_rows else None,
        "col_names": list(col_names) if col_names is not None and len(col_names) == n_cols else None,
        "empty": n_rows == 0 or n_cols == 0,
    }


def evidence_summary(evidence: Any, limit: int = 160) -> str:
    """A one-line, truncated JSON rendering of a check's evidence (escaped later by the template)."""
    if not evidence:
        return ""
    if isinstance(evidence, dict):
        parts = [f"{key}={_compact(val)}" for key, val in evidence.items()]
        text = "; ".join(parts)
    else:
        text = _compact(evidence)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _compact(value: Any) -> str:
    """Short text for one evidence value: numbers with 4 digits, containers as compact JSON."""
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, (int, float)):
        return number(value, 4)
    if isinstance(value, str):
        return value
    return json.dumps(_round(value), separators=(",", ":"), ensure_ascii=False)


def _round(value: Any) -> Any:
    """Round floats inside nested containers to 4 significant digits for display."""
    if isinstance(value, float):
        return float(f"{value:.4g}") if math.isfinite(value) else str(value)
    if isinstance(value, dict):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_round(v) for v in value]
    return value


def ascii_text(text: str) -> str:
    """Replace non-latin-1 symbols by ASCII words (fallback when no Unicode font is available)."""
    for symbol, word in _ASCII_WORDS.items():
        text = text.replace(symbol, word)
    return text.encode("latin-1", "replace").decode("latin-1")
