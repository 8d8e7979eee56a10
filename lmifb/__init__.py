"""lmifb: verification-first robust LMI control of uncertain mechanical systems.

Equation numbers throughout refer to the paper cited in README.md. The top level is the design core
(model -> augmentation -> LMIs -> solution -> realization -> result); the subpackages
:mod:`lmifb.simulation`, :mod:`lmifb.cli` and :mod:`lmifb.reproduce` use it and the core never imports
them (``docs/architecture.md``). Heavy dependencies (cvxpy, python-control, matplotlib) are imported
lazily.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import AssumptionError, DesignFileError, InfeasibleError, LmifbError, SolverError
from .model import PlantVertex, PolytopicPlant, plant_from_statespace, plant_from_vertices
from .spec import DesignSpec, Feedback, Objective, Region, SolverOptions

__version__ = "0.1.0"

_LAZY = {
    "load_design": ("design_file", "load_design"),
    "synthesize": ("synthesis", "synthesize"),
    "audit": ("synthesis", "audit"),
    "design": ("pipeline", "design"),
    "realize": ("realization", "realize"),
    "realize_position_feedback": ("realization", "realize_position_feedback"),
    "realize_velocity_feedback": ("realization", "realize_velocity_feedback"),
    "realize_state_feedback": ("realization", "realize_state_feedback"),
    "augment_for_position_feedback": ("augment", "augment_for_position_feedback"),
    "augment_for_velocity_feedback": ("augment", "augment_for_velocity_feedback"),
    "Design": ("result", "Design"),
    "RealizedController": ("realization", "RealizedController"),
    "LmiProblem": ("synthesis", "LmiProblem"),
    "analyze": ("analysis", "analyze"),
    "WorstCase": ("analysis", "WorstCase"),
}

__all__ = [
    "AssumptionError",
    "Design",
    "DesignFileError",
    "DesignSpec",
    "Feedback",
    "InfeasibleError",
    "LmiProblem",
    "LmifbError",
    "Objective",
    "PlantVertex",
    "PolytopicPlant",
    "RealizedController",
    "Region",
    "SolverError",
    "SolverOptions",
    "WorstCase",
    "__version__",
    "analyze",
    "audit",
    "augment_for_position_feedback",
    "augment_for_velocity_feedback",
    "design",
    "load_design",
    "plant_from_statespace",
    "plant_from_vertices",
    "realize",
    "realize_position_feedback",
    "realize_state_feedback",
    "realize_velocity_feedback",
    "synthesize",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'lmifb' has no attribute {name!r}")
