"""Fixtures of the CLI tests: every shipped example run once through ``lmifb-verify --json``.

Equation numbers refer to the paper cited in README.md.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from _cli_helpers import EXAMPLE_NAMES, EXAMPLES, FAST, run_cli


@pytest.fixture(scope="session")
def example_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """``name -> {"outcome", "out" (folder), "payload" (the --json object)}`` for every example."""
    root = tmp_path_factory.mktemp("examples")
    runs = {}
    for name in EXAMPLE_NAMES:
        out = root / name
        outcome = run_cli([EXAMPLES / f"{name}.json", "--out", out, "--json", *FAST])
        runs[name] = {"outcome": outcome, "out": out, "payload": json.loads(outcome.out)}
    return runs


@pytest.fixture(scope="session")
def certified_folder(example_runs: dict[str, dict]) -> Path:
    """Output folder of the pendulum position example (certified)."""
    run = example_runs["pendulum_position"]
    assert run["outcome"].code == 0, run["outcome"].err
    return run["out"]
