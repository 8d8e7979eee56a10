"""Every shipped example runs through ``lmifb-verify`` and ends with its documented exit code.

Equation numbers refer to the paper cited in README.md. ``EXPECTED_EXIT`` is the table of
``docs/reproduction.md`` ("Verdict of every shipped example"); the audit of the paper's K_tv (65) fails
the pole checks of the region alpha = 6 (slowest pole -5.93 / -5.61), hence exit code 1.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from lmifb.cli import verify_main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

EXPECTED_EXIT = {
    "mimo_building_position.json": 0,
    "mimo_building_velocity.json": 0,
    "pendulum_position.json": 0,
    "pendulum_position_paper_gain.json": 0,
    "pendulum_upright_position.json": 0,
    "pendulum_velocity.json": 0,
    "pendulum_velocity_paper_gain.json": 0,
    "quanser_suspension_position.json": 0,
    "quanser_suspension_position_paper_gain.json": 0,
    "quanser_suspension_velocity.json": 0,
    "quanser_suspension_velocity_paper_gain.json": 1,
}


def test_every_example_has_an_expected_exit_code():
    assert sorted(p.name for p in EXAMPLES.glob("*.json")) == sorted(EXPECTED_EXIT)


def test_documented_exit_codes_match_the_table():
    text = (ROOT / "docs" / "reproduction.md").read_text()
    documented = {m.group(1): int(m.group(2))
                  for m in re.finditer(r"^\| `examples/([^`]+)` \| [^|]+ \| [^|]+ \| (\d) \|", text, re.M)}
    assert documented == EXPECTED_EXIT


@pytest.mark.parametrize("name", sorted(EXPECTED_EXIT))
def test_example_exit_code(name, tmp_path, capsys):
    out = tmp_path / "out"
    code = verify_main([str(EXAMPLES / name), "--out", str(out), "--no-pdf", "--no-html", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert code == EXPECTED_EXIT[name], payload.get("failed")
    assert payload["exit_code"] == code
    results = json.loads((out / "results.json").read_text())
    for run in results["simulations"] or []:
        # realized position-only / velocity-only loop == full-state design loop (linear plants exactly,
        # the nonlinear pendulum too, since the controller sees the same signals)
        assert run["max_abs_difference"] < 1e-5, run["name"]


def test_audit_examples_carry_the_published_gains():
    published = {
        "pendulum_position_paper_gain.json": [778.1146, 50.2633, 62.2170],
        "pendulum_velocity_paper_gain.json": [7.1160, 0.4215, -11.2841],
        "quanser_suspension_position_paper_gain.json": [1e4 * v for v in (-4.4522, 5.6958, 0.1018, 0.0560, 0.0072)],
        "quanser_suspension_velocity_paper_gain.json": [-223.8343, 384.0248, 42.6896, -25.8383, -2.7703],
    }
    regions = {"pendulum_position": (2, 40), "pendulum_velocity": (0.3, 40),
               "quanser_suspension_position": (8, 48), "quanser_suspension_velocity": (6, 45)}
    for name, gain in published.items():
        doc = json.loads((EXAMPLES / name).read_text())
        assert doc["gain"]["K"][0] == pytest.approx(gain, rel=1e-12)
        region = regions[name.removesuffix("_paper_gain.json")]
        assert (doc["region"]["alpha"], doc["region"]["radius"]) == region
