"""The plant, the gains and the realized controller as tables and sentences for the report.

Equation numbers refer to the paper in ``../shared/paper/``; the document format is
``docs/results-format.md``. Matrices are shown with about five significant digits.
"""

from __future__ import annotations

import re
from typing import Any

from reports import _units
from reports._format import matrix_table, number

#: At most this many vertices are printed in full; the rest are summarized.
MAX_VERTICES_SHOWN = 8


def _names(plant: dict[str, Any], key: str) -> list[str]:
    """``plant.names[key]`` as strings (empty list when absent)."""
    return [str(v) for v in ((plant.get("names") or {}).get(key) or [])]


def plant_section(result: dict[str, Any]) -> dict[str, Any]:
    """Dimensions, names, parameters, kinematic structure and vertex matrices of the plant."""
    plant = result["plant"]
    states = _names(plant, "states")
    q = int(plant["q"])
    vertices = plant.get("vertices", [])
    return {
        "dims": {k: int(plant[k]) for k in ("n", "q", "m", "p", "ny")},
        "n_vertices": len(vertices),
        "names": {k: ", ".join(_units.labels(result, k, len(_names(plant, k)), "")) or "—"
                  for k in ("states", "inputs", "disturbances", "outputs")},
        "parameters": parameter_rows(plant.get("parametric"), result),
        "canonical": bool(plant.get("canonical")),
        "S": matrix_table("S", plant.get("S"), states[:q], states[q:],
                          "d′ = S v + E w (kinematic structure)"),
        "E": matrix_table("E", plant.get("E"), states[:q], _names(plant, "disturbances")),
        "vertices": [_vertex(plant, i, v, checker_corner(result, i))
                     for i, v in enumerate(vertices[:MAX_VERTICES_SHOWN])],
        "hidden_vertices": max(len(vertices) - MAX_VERTICES_SHOWN, 0),
    }


def checker_coordinates(result: dict[str, Any]) -> list[dict[str, Any]] | None:
    """The polytope coordinates the checker derived (certificate check ``scope.enclosure``), or None."""
    for c in (result.get("certificate") or {}).get("checks", []):
        if c.get("id") == "scope.enclosure" and c.get("status") == "pass":
            return list((c.get("evidence") or {}).get("coordinates") or [])
    return None


def _affinity_words(name: str, coords: list[dict[str, Any]] | None) -> str:
    """How the checker covers a parameter: multi-affine, or lifted through which atoms (never the
    designer's stored flag: that is a claim, not a proof)."""
    if coords is None:
        return "—"
    atoms = [c["expression"] for c in coords if c.get("kind") == "lifted"
             and re.search(rf"\b{re.escape(name)}\b", str(c.get("expression", "")))]
    if atoms:
        return "no: lifted as " + ", ".join(atoms[:3])
    return "yes" if any(c.get("kind") == "parameter" and c.get("name") == name for c in coords) else "—"


def parameter_rows(parametric: dict[str, Any] | None, result: dict[str, Any] | None = None
                   ) -> list[dict[str, str]]:
    """Physical parameters: name, interval or value, and how the checker covers it."""
    if not parametric:
        return []
    coords = checker_coordinates(result or {})
    rows = []
    for name, spec in (parametric.get("parameters") or {}).items():
        if "value" in spec:
            span, kind = number(spec["value"]), "fixed"
        else:
            span, kind = f"[{number(spec.get('min'))}, {number(spec.get('max'))}]", "interval"
        rows.append({"name": str(name), "span": span, "kind": kind,
                     "affine": _affinity_words(str(name), coords) if kind == "interval" else "—"})
    return rows


def checker_corner(result: dict[str, Any], index: int) -> dict[str, float]:
    """The coordinate corner of stored vertex ``index`` as the checker derived it: only when the
    checker found the stored vertices to be its own corners in the same order (lexicographic, first
    coordinate slowest, min before max); otherwise no label (a stored corner is a claim, not a fact)."""
    coords = checker_coordinates(result)
    same = any(c.get("id") == "consistency.scope-vertices" and c.get("status") == "pass"
               and (c.get("evidence") or {}).get("same_order") is True
               for c in (result.get("certificate") or {}).get("checks", []))
    if not coords or not same or index >= 2 ** len(coords):
        return {}
    bits = [(index >> (len(coords) - 1 - k)) & 1 for k in range(len(coords))]
    return {str(c.get("expression", c.get("name"))): float(c["max"] if b else c["min"])
            for c, b in zip(coords, bits, strict=True)}


def _vertex(plant: dict[str, Any], index: int, vertex: dict[str, Any],
            corner: dict[str, float]) -> dict[str, Any]:
    """One vertex's matrices, labelled with its parameter corner when the plant is parametric."""
    states, inputs = _names(plant, "states"), _names(plant, "inputs")
    dist, outs = _names(plant, "disturbances"), _names(plant, "outputs")
    shapes = {"A": (states, states), "B": (states, inputs), "H": (states, dist),
              "C": (outs, states), "D": (outs, inputs), "G": (outs, dist)}
    tables = [matrix_table(f"{key}{_sub(index + 1)}", vertex.get(key), *shapes[key])
              for key in shapes if key in vertex]
    return {"title": f"Vertex {index + 1}",
            "corner": ", ".join(_corner_words(k, v) for k, v in corner.items()),
            "tables": [t for t in tables if not t["empty"]]}


def _corner_words(name: str, value: Any) -> str:
    """``k = v``; a lifted reciprocal ``1/(p)`` also names the parameter value it stands for."""
    words = f"{name} = {number(value)}"
    if name.startswith("1/(") and name.endswith(")") and name[3:-1].isidentifier() and float(value):
        words += f" ({name[3:-1]} = {number(1.0 / float(value))})"
    return words


def _sub(index: int) -> str:
    """Unicode subscript digits (``12`` -> ``₁₂``)."""
    return str(index).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


def matrix_section(result: dict[str, Any]) -> list[dict[str, Any]]:
    """K, K1 K2 K3, X and the realized controller matrices, in that order."""
    plant, gain = result["plant"], result.get("gain") or {}
    aug_states = [str(s) for s in (result.get("augmented") or {}).get("state_names", [])]
    inputs, states, q = _names(plant, "inputs"), _names(plant, "states"), int(plant["q"])
    tables = [matrix_table("K", gain.get("K"), inputs, aug_states, _gain_note(result))]
    for key, cols in (("K1", states[:q]), ("K2", states[q:]), ("K3", inputs)):
        if gain.get(key) is not None:
            tables.append(matrix_table(key, gain[key], inputs, cols))
    lmi = result.get("lmi") or {}
    if lmi.get("X") is not None:
        tables.append(matrix_table("X", lmi["X"], aug_states, aug_states,
                                   "common Lyapunov matrix (K = M X⁻¹)"))
    tables.extend(_controller_tables(result))
    return [t for t in tables if t["cells"] or t["label"] == "K"]


def _gain_note(result: dict[str, Any]) -> str:
    """Which equation the gain K realizes."""
    kind = (result.get("design") or {}).get("feedback")
    return {"position": "K_tp = [K1 K2 K3] (Eq. (21))",
            "velocity": "K_tv = [K3 K1, K3 K2, −K3] (Eq. (41))",
            "state": "u = −K x (Eq. (5))"}.get(str(kind), "")


def _controller_tables(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Ac, Bc, Cc, Dc of the realized controller ξ′ = Ac ξ + Bc y_m, u = Cc ξ + Dc y_m."""
    ctrl = result.get("controller") or {}
    xi = [str(s) for s in ctrl.get("state_names", [])]
    meas = [str(s) for s in ctrl.get("measurements", [])]
    inputs = _names(result["plant"], "inputs")
    shapes = {"Ac": (xi, xi), "Bc": (xi, meas), "Cc": (inputs, xi), "Dc": (inputs, meas)}
    tables = [matrix_table(key, ctrl.get(key), *shapes[key], "realized controller")
              for key in shapes if ctrl.get(key) is not None]
    return [t for t in tables if not t["empty"]]  # state feedback has no controller state


def controller_words(result: dict[str, Any]) -> dict[str, Any]:
    """The realized controller in words: measurements, integrators, initialization, equations."""
    ctrl = result.get("controller") or {}
    plant = result["plant"]
    kind = ctrl.get("kind") or (result.get("design") or {}).get("feedback")
    kinds = ctrl.get("measurement_kind") or []
    measured = [{"name": str(n), "kind": str(kinds[i]) if i < len(kinds) else "—"}
                for i, n in enumerate(ctrl.get("measurements") or [])]
    init = ctrl.get("initialization") or {}
    return {"kind": str(kind), "measured": measured,
            "integrators": _integrator_words(kind, ctrl, int(plant["m"]), _has_exogenous(plant),
                                             _is_identity(plant.get("S"))),
            "equations": equations(kind, _has_exogenous(plant), _is_identity(plant.get("S"))),
            "init_rule": str(init.get("rule", "not stated")),
            "init_default": str(init.get("default", "not stated"))}


def _integrator_words(kind: str | None, ctrl: dict[str, Any], m: int, exogenous: bool,
                      identity_s: bool) -> str:
    """What the controller's integrator states are."""
    names = ", ".join(str(s) for s in ctrl.get("state_names", [])) or "none"
    if kind == "position":
        L = "K2" if identity_s else "K2 S⁻¹"
        d = "(d − E ω)" if exogenous else "d"
        return (f"{m} integrator state(s) z ({names}): z = u + {L} {d}, the control input plus a "
                f"position correction (Eq. (28){'' if identity_s and not exogenous else ', generalized'}).")
    if kind == "velocity":
        return (f"{m} integrator state(s) g ({names}): g = z − K1 d, where z is the integral of "
                f"the control input (Fig. 5).")
    return "none: a static gain on the full state."


def equations(kind: str | None, exogenous: bool, identity_s: bool) -> list[str]:
    """The controller's equations as plain text (position: Eqs. (31)-(34); velocity: Fig. 5)."""
    L = "K2" if identity_s else "K2 S⁻¹"
    if kind == "position":
        lines = [f"z' = (−K1 + K3 {L}) d − K3 z" + (f" − K3 {L} E ω" if exogenous else ""),
                 f"u = z − {L} d" + (f" + {L} E ω" if exogenous else "")]
        return lines + (["ω' = w   (ω is the measured exogenous position)"] if exogenous else [])
    if kind == "velocity":
        s_term = "K1" if identity_s else "K1 S"
        return [f"g' = (K3 K2 − {s_term}) v − K3 g" + (" − K1 E w" if exogenous else ""),
                "u = K3 g − K3 K2 v"]
    return ["u = −K x"]


def _has_exogenous(plant: dict[str, Any]) -> bool:
    """True when ``E != 0``: the realized controller then also measures the exogenous signal."""
    return any(abs(float(v)) > 0 for row in (plant.get("E") or []) for v in row)


def _is_identity(S: Any) -> bool:
    """True when ``S`` is the identity (canonical coordinates)."""
    rows = S or []
    return all(float(v) == (1.0 if i == j else 0.0)
               for i, row in enumerate(rows) for j, v in enumerate(row))
