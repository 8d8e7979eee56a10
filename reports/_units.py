"""Units of the plant's signals (``plant.units`` of the results document), for axes and tables.

``plant.units`` is ``{"states": [...], "inputs": [...], "disturbances": [...], "outputs": [...]}``,
each entry a string or null; the whole object, a key or an entry may be absent, and then the label
is printed without a unit. Equation numbers refer to the paper cited in the README.
"""

from __future__ import annotations

from typing import Any


def names(result: dict[str, Any], key: str, count: int, stem: str) -> list[str]:
    """``plant.names[key]`` when it has ``count`` entries, else ``stem1, stem2, ...``."""
    found = [str(v) for v in (((result.get("plant") or {}).get("names") or {}).get(key) or [])]
    return found if len(found) == count else [f"{stem}{i + 1}" for i in range(count)]


def units(result: dict[str, Any], key: str, count: int) -> list[str | None]:
    """``plant.units[key]`` padded with None to ``count`` entries (None: no unit stated)."""
    found = ((result.get("plant") or {}).get("units") or {}).get(key) or []
    out: list[str | None] = [str(u) if isinstance(u, str) and u.strip() else None for u in found[:count]]
    return out + [None] * (count - len(out))


def labels(result: dict[str, Any], key: str, count: int, stem: str) -> list[str]:
    """``name (unit)`` for every signal of ``key`` (just the name when its unit is unknown)."""
    return [with_unit(n, u) for n, u in zip(names(result, key, count, stem),
                                             units(result, key, count), strict=True)]


def with_unit(text: str, unit: str | None) -> str:
    """``text (unit)``, or ``text`` alone when ``unit`` is None."""
    return f"{text} ({unit})" if unit else text


def shared_unit(result: dict[str, Any], key: str, count: int) -> str | None:
    """The one unit of every signal of ``key``, or None when they differ or one is unknown."""
    found = set(units(result, key, count))
    return next(iter(found)) if len(found) == 1 and None not in found else None
