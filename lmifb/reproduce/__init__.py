"""lmifb.reproduce: reproduce Section V of the paper -- designs, audits of the published gains, figures.

One job: run every shipped example as ``lmifb-verify`` does, plus the open-loop runs and the suspension
output study, and write the figures, ``summary.json`` and ``docs/reproduction.md``
(``python -m lmifb.reproduce``, ``make reproduce``). Equation and figure numbers refer to the paper
cited in README.md. It uses public APIs only: the design core, :mod:`lmifb.simulation`,
:mod:`proofs_check` and the outcome table of :mod:`lmifb.cli`. Modules: :mod:`~lmifb.reproduce.run`
(the run and the entry point), ``_figures`` (matplotlib, lazily), ``_document`` and ``_template`` (the
markdown document).
"""

from __future__ import annotations

from .run import main, run_all, run_design_file

__all__ = ["main", "run_all", "run_design_file"]
