"""Which SDP solvers :func:`lmifb.synthesize` asks, and in which order, when the design names none.

Equation numbers refer to the paper in ``../shared/paper/`` (none are used here). Clarabel is the
default and a hard dependency. SDPA (``sdpa-python``, GPL-2) is an optional extra
(``pip install 'lmifb[sdpa]'``) that is used automatically when it is installed:

* for an augmented system of :data:`SDPA_FIRST_SIZE` states or more SDPA is asked first, Clarabel
  second. Measured side by side on the mass chains (one actuator at the end, 2 vertices, H-inf and
  alpha = 0.02, benchmarks/NOTES.md "Solver choice"): at n_aug = 11 both certify, SDPA in 3.2 s
  against 4.4 s (position feedback; gamma 1.00001 against 1.0052) and in 4.0 s against 28.6 s
  (velocity feedback); at n_aug = 21 Clarabel runs through its whole retry chain of scalings without a
  usable optimum for more than 90 s, SDPA certifies in 31 s;
* below that size Clarabel is asked first and SDPA is the first fallback (every shipped example has
  n_aug <= 8 and is designed by Clarabel, as before);
* SCS stays the last fallback.

Whichever solver answers, the answer goes through the synthesis self-check and proofs_check; the
solver report's note says which solver was asked, in which order, and why. A solver named explicitly
(``synthesize(spec, solver=...)``, ``--solver``) or a ``solver.name`` other than Clarabel in the
design file is used alone.
"""

from __future__ import annotations

from ._sdpa import sdpa_installed

#: augmented state dimension from which SDPA (when installed) is asked before Clarabel
SDPA_FIRST_SIZE = 10


def solver_order(requested: str | None, configured: str, n_aug: int) -> list[str]:
    """The solvers to try in turn: ``[requested]`` when one is named, else the automatic order."""
    if requested is not None:
        return [requested]
    if configured != "CLARABEL":
        return [configured]
    if not sdpa_installed():
        return ["CLARABEL", "SCS"]
    if n_aug >= SDPA_FIRST_SIZE:
        return ["SDPA", "CLARABEL", "SCS"]
    return ["CLARABEL", "SDPA", "SCS"]


def order_note(order: list[str], used: str, failures: list[str], n_aug: int) -> str | None:
    """The solver report's note on the choice (``None`` when a single solver was asked and answered)."""
    parts = []
    if len(order) > 1 and order[0] == "SDPA":
        parts.append(f"SDPA first: n_aug = {n_aug} >= {SDPA_FIRST_SIZE} and sdpa-python is installed")
    parts += [f"fallback after {f}" for f in failures]
    if not parts and used == order[0]:
        return None
    return "; ".join(parts)
