"""The SDP solvers lmifb can ask cvxpy for, which of them are installed, and how to install the others.

Equation numbers refer to the paper cited in README.md (none are used here). Whether a solver is
installed is decided by finding its Python module, without importing it or cvxpy, so that ``--help``
and every command stay fast. A solver that is named (``--solver``, or ``solver.name`` in the design
file) but not installed is a usage error (exit 2) whose message is the install command.
"""

from __future__ import annotations

from importlib.util import find_spec

#: name -> (Python module cvxpy loads, install command)
SOLVERS: dict[str, tuple[str, str]] = {
    "CLARABEL": ("clarabel", "pip install clarabel"),
    "SCS": ("scs", "pip install scs"),
    "CVXOPT": ("cvxopt", "pip install cvxopt  (or: pip install 'lmifb[bench]')"),
    # GPL-2, an optional extra: used automatically when installed (lmifb/_solver_choice.py)
    "SDPA": ("sdpap", "pip install sdpa-python  (or: pip install 'lmifb[sdpa]'; GPL-2)"),
    "MOSEK": ("mosek", "pip install mosek  (and a MOSEK licence, https://www.mosek.com)"),
}


def is_installed(name: str) -> bool:
    """True when the solver's module can be imported."""
    return find_spec(SOLVERS[name][0]) is not None


def installed_solvers() -> list[str]:
    """The known solvers that are installed, in the order of :data:`SOLVERS`."""
    return [name for name in SOLVERS if is_installed(name)]


def unavailable(name: str) -> str | None:
    """None when ``name`` can be used, else the sentence that says why not and what to do."""
    if name not in SOLVERS:
        return f"unknown solver {name!r} (known: {', '.join(SOLVERS)})"
    if is_installed(name):
        return None
    return (f"solver {name} is not installed; install it with: {SOLVERS[name][1]} "
            f"(installed: {', '.join(installed_solvers()) or 'none'})")
