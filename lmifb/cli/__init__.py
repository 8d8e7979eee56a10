"""lmifb.cli: the command line, the one place that wires lmifb, proofs_check and reports together.

One job: turn a command (``lmifb-verify DESIGN.json``, ``lmifb COMMAND``) into files and an exit code.
Equation numbers refer to the paper cited in README.md. The flow of one run is drawn in
``docs/architecture.md``. Modules: ``_commands`` (parsers, the entry points :func:`main` and
:func:`verify_main`), ``_run`` (design -> simulate -> certify -> render -> write; the only module that
imports the core, :mod:`proofs_check` and :mod:`reports`), ``_outputs`` (the one output writer),
``_matfile`` (controller.mat), ``_traces`` (simulation traces -> simulations.npz), ``_gate``
(:func:`check_design`, one design checked for the pytest plugin), ``_solvers`` (which SDP solvers are installed), ``_outcomes`` (the one table outcome -> exit code, and the one map from
exceptions to outcomes).
"""

from __future__ import annotations

from typing import Any

from ._commands import main, main_entry, verify_entry, verify_main
from ._outcomes import EXIT_CODE, Outcome, exit_code, outcome_of

__all__ = ["EXIT_CODE", "Outcome", "check_design", "exit_code", "is_design_file", "main", "main_entry",
           "outcome_of", "verify_entry", "verify_main"]


def __getattr__(name: str) -> Any:
    """``check_design`` and ``is_design_file`` (:mod:`lmifb.cli._gate`, for the pytest plugin) are
    imported on first use, so that ``lmifb --help`` stays light."""
    if name in ("check_design", "is_design_file"):
        from . import _gate

        return getattr(_gate, name)
    raise AttributeError(f"module 'lmifb.cli' has no attribute {name!r}")
