"""COMPleib mechanical examples -> lmifb design dicts (benchmark task 2).

Equation numbers refer to the paper cited in README.md. ``data/compleib-mechanical.json`` is a copy
of ``../shared/benchmarks/compleib-mechanical.json`` (COMPleib r1.1, F. Leibfritz). Each example
``x' = A x + B1 w + B u, z = C1 x + D11 w + D12 u`` becomes a polytopic plant of Eq. (3) with two
vertices: the stiffness part ``A[q:, :q]`` scaled by 0.9 and 1.1 (a +-10 % interval), ``H = B1``,
``C = C1``, ``D = D12``, ``G = D11``. The objective is hinf with the half-plane ``alpha`` of
:data:`ALPHA` (a small decay rate, below the slowest open-loop mode where the plant is stable).

Run ``python benchmarks/compleib.py OUTDIR`` to write the 33 design files (11 examples x 3 feedbacks).
:func:`records` is benchmark task 2: every feedback for n < 40 (60 s per design), position feedback
for n >= 40 (120 s per design, the target of the scale issue), lmifb as shipped and the naive baseline
side by side; the other feedbacks at n >= 40 are recorded as skipped (the budget of ``make bench``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "compleib-mechanical.json"
FEEDBACKS = ("position", "velocity", "state")
STIFFNESS_INTERVAL = (0.9, 1.1)
ALPHA = {"NN2": 0.05, "MFP": 0.01, "TMD": 0.001, "DLR1": 0.001, "CSE1": 0.001, "CM1": 0.001,
         "DLR2": 0.001, "DLR3": 0.001, "LAH": 0.001, "CSE2": 0.001, "CM2": 0.001}


def examples() -> dict[str, dict[str, Any]]:
    return json.loads(DATA.read_text())["examples"]


def design_dict(name: str, feedback: str, example: dict[str, Any] | None = None) -> dict[str, Any]:
    """The design (schema ``lmifb/design/v1``, explicit vertices) of one example and feedback."""
    ex = example or examples()[name]
    A = np.array(ex["A"], dtype=float)
    q = int(ex["positions"])
    vertices = []
    for factor in STIFFNESS_INTERVAL:
        Av = A.copy()
        Av[q:, :q] *= factor
        vertices.append({"A": Av.tolist(), "B": ex["B"], "H": ex["B1"], "C": ex["C1"],
                         "D": ex["D12"], "G": ex["D11"]})
    return {"schema": "lmifb/design/v1", "name": f"compleib-{name}-{feedback}",
            "description": f"COMPleib {name}: stiffness part of A within +-10 %, B1 -> H, C1/D12 -> output",
            "plant": {"vertices": vertices, "positions": q},
            "feedback": feedback, "region": {"alpha": ALPHA[name]}, "objective": "hinf"}


LARGE_N, LARGE_CAP_S, CAP_S = 40, 120.0, 60.0
SETTINGS = ("lmifb-default", "naive-clarabel")


def records(name: str) -> list[dict[str, Any]]:
    """Benchmark records of one example (certified by proofs_check in :func:`cases.capped_record`)."""
    from cases import capped_record

    n = examples()[name]["n"]
    out = []
    for fb in FEEDBACKS:
        for setting in SETTINGS:
            if n >= LARGE_N and fb != "position":
                rec: dict[str, Any] = {"status": "skipped", "verdict": "not-run",
                                       "why": f"n >= {LARGE_N}: position feedback only (budget of make bench)"}
            else:
                rec = capped_record(design_dict(name, fb), setting, LARGE_CAP_S if n >= LARGE_N else CAP_S)
            rec.pop("traceback", None)
            rec.update(example=name, n=n, feedback=fb, setting=setting, alpha=ALPHA[name])
            out.append(rec)
    return out


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "compleib-designs")
    out.mkdir(parents=True, exist_ok=True)
    for name in examples():
        for fb in FEEDBACKS:
            (out / f"{name}_{fb}.json").write_text(json.dumps(design_dict(name, fb), indent=1) + "\n")
    print(f"wrote {3 * len(examples())} design files to {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
