"""lmifb.cli: the command line, the one place that wires lmifb, proofs_check and reports together.

One job: turn a command (``lmifb-verify DESIGN.json``, ``lmifb COMMAND``) into files and an exit code.
Equation numbers refer to the paper cited in README.md. The flow of one run is drawn in
``docs/architecture.md``. Modules: ``_commands`` (parsers, the entry points :func:`main` and
:func:`verify_main`), ``_run`` (design -> simulate -> certify -> render -> write; the only module that
imports the core, :mod:`proofs_check` and :mod:`reports`), ``_outputs`` (the one output writer),
``_matfile`` (controller.mat), ``_solvers`` (which SDP solvers are installed), ``_outcomes`` (the one table outcome -> exit code, and the one map from
exceptions to outcomes).
"""

from __future__ import annotations

from ._commands import main, verify_main
from ._outcomes import EXIT_CODE, Outcome, exit_code, outcome_of

__all__ = ["EXIT_CODE", "Outcome", "exit_code", "main", "outcome_of", "verify_main"]
