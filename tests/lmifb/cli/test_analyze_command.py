"""``lmifb analyze``: the table, the JSON object and the exit codes of a worst-case analysis.

Equation numbers refer to the paper cited in README.md.
"""

from __future__ import annotations

import json

from lmifb.analysis import Bound, WorstCase
from lmifb.cli._analyze import outcome
from lmifb.cli._outcomes import Outcome

from ._cli_helpers import EXAMPLES, run_cli


def test_analyze_a_design_file_prints_a_certified_table() -> None:
    out = run_cli(["analyze", str(EXAMPLES / "pendulum_position.json"), "--starts", "4"], verify=False)
    assert out.code == 0, out.err
    assert "decay-rate" in out.out and "spectral-radius" in out.out
    assert "verdict: certified (exit 0)" in out.out


def test_analyze_json_is_one_object(tmp_path) -> None:
    out = run_cli(["analyze", str(EXAMPLES / "pendulum_position.json"), "--starts", "4", "--json"],
                  verify=False)
    doc = json.loads(out.out)
    assert doc["verdict"] == "certified" and doc["exit_code"] == 0
    assert WorstCase.from_json({k: v for k, v in doc.items() if k not in ("verdict", "exit_code")})


def test_analyze_bad_input_is_exit_2(tmp_path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert run_cli(["analyze", str(bad)], verify=False).code == 2
    assert run_cli(["analyze", str(tmp_path / "missing.json")], verify=False).code == 2


def _case(sampled: float, pd: float | None, spec: float | None) -> WorstCase:
    b = Bound("hinf", "hinf", True, sampled, {}, None, pd, spec)
    return WorstCase("x", "position", "box", (b,))


def test_outcomes_of_an_analysis() -> None:
    assert outcome(_case(0.1, 0.11, 0.12)) is Outcome.CERTIFIED
    assert outcome(_case(0.13, 0.14, 0.12)) is Outcome.NOT_CERTIFIED    # a sampled counterexample
    assert outcome(_case(0.1, 0.13, 0.12)) is Outcome.INCONCLUSIVE      # proved, but not the claim
    assert outcome(_case(0.1, None, None)) is Outcome.INCONCLUSIVE      # nothing proved
