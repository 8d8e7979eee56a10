"""lmifb.simulation: run the scenarios of a design on its plain results document.

One job: integrate the *realized* controller (``Ac Bc Cc Dc`` on the measurements) and, independently,
the full-state design loop, at the plant points a scenario selects, and report both with their largest
difference and the response metrics. Equation numbers refer to the paper cited in README.md.

It reads the plain results document only (``docs/results-format.md``), never a :class:`lmifb.Design`;
the design core never imports it. Scenario *validation* is part of the core (:mod:`lmifb.scenarios`).
Modules: ``_simulate`` (:func:`simulate`, the entry point), ``_plant`` (plant points and models read from
the document), ``_integrator`` (right-hand sides and the piecewise integrator), ``_signals``
(disturbances), ``_metrics`` (settling time, overshoot, peak input).
"""

from __future__ import annotations

from ._simulate import SCHEMA, simulate

__all__ = ["SCHEMA", "simulate"]
