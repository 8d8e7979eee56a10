"""The pytest CI gate (``lmifb/pytest_plugin.py``): ``pytest --lmifb PATH`` makes every design file a test.

Equation numbers refer to the paper cited in README.md. The verdicts are those of the shipped examples
(``docs/reproduction.md``): the pendulum position design is certified, the audit of the paper's
suspension K_tv (65) is not (its slowest poles miss alpha = 6). Every run is a subprocess: numpy cannot
be imported twice in one process, which pytester's in-process runs would do.
"""

from __future__ import annotations

import json
import shutil
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FAST = ("--lmifb-no-simulate", "-p", "no:cacheprovider")
BAD = {"schema": "lmifb/design/v1", "name": "bad-parameter", "feedback": "position",
       "plant": {"parameters": {"k1": "100"}, "A": [[0, 1], ["-k1", 0]], "B": [[0], [1]], "positions": 1}}


@pytest.fixture
def designs(pytester: pytest.Pytester) -> Path:
    folder = pytester.path / "designs"
    (folder / "nested").mkdir(parents=True)
    shutil.copy(EXAMPLES / "pendulum_position.json", folder / "certified.json")
    shutil.copy(EXAMPLES / "quanser_suspension_velocity_paper_gain.json", folder / "nested" / "refuted.json")
    (folder / "bad.json").write_text(json.dumps(BAD))
    (folder / "package.json").write_text('{"name": "not a design"}')
    return folder


def test_the_entry_point_is_declared():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["entry-points"]["pytest11"] == {"lmifb.pytest_plugin": "lmifb.pytest_plugin"}


def test_certified_passes_refuted_and_bad_input_fail(pytester, designs):
    junit = pytester.path / "lmifb.xml"
    result = pytester.runpytest_subprocess("--lmifb", str(designs), f"--junitxml={junit}", *FAST)
    result.assert_outcomes(passed=1, failed=2)        # package.json is not a design
    out = result.stdout.str()
    assert "FAILED designs/nested/refuted.json::refuted" in out
    assert "poles.v1: margin -0.393" in out and "tolerance" in out      # the failing checks and margins
    assert "FAILED designs/bad.json::bad" in out
    assert '$.plant.parameters.k1: must be a number or {"min": ..., "max": ...}, got "100"' in out
    cases = {case.get("name"): case for case in ET.parse(junit).getroot().iter("testcase")}
    assert set(cases) == {"certified", "refuted", "bad"}
    assert cases["certified"].find("failure") is None and cases["refuted"].find("failure") is not None


def test_an_inconclusive_verdict_fails_unless_allowed(pytester, designs):
    only = pytester.path / "slow"
    only.mkdir()
    shutil.copy(EXAMPLES / "quanser_suspension_position.json", only / "timed_out.json")
    failed = pytester.runpytest_subprocess("--lmifb", str(only), "--lmifb-timeout", "0.001", *FAST)
    failed.assert_outcomes(failed=1)
    assert "INCONCLUSIVE" in failed.stdout.str() and "--lmifb-allow-inconclusive" in failed.stdout.str()
    skipped = pytester.runpytest_subprocess("--lmifb", str(only), "--lmifb-timeout", "0.001",
                                 "--lmifb-allow-inconclusive", "-rs", *FAST)
    skipped.assert_outcomes(skipped=1)
    assert "time limit of 0.001 s" in skipped.stdout.str()


def test_without_the_option_design_files_are_not_tests(pytester, designs):
    (designs / "test_ordinary.py").write_text("def test_ordinary():\n    assert True\n")
    result = pytester.runpytest_subprocess(str(designs), *FAST)
    result.assert_outcomes(passed=1)                 # only test_ordinary.py
    both = pytester.runpytest_subprocess(str(designs / "test_ordinary.py"), "--lmifb", str(designs / "nested"), *FAST)
    both.assert_outcomes(passed=1, failed=1)


def test_the_readme_shows_the_gate_with_the_options_the_plugin_has():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Use it as a CI gate", 1)[1].split("\n## ", 1)[0]
    source = (ROOT / "lmifb" / "pytest_plugin.py").read_text()
    options = {o for o in ("--lmifb-allow-inconclusive", "--lmifb-no-simulate", "--lmifb-timeout") if o in section}
    assert "pytest --lmifb" in section and "--junitxml" in section and "runs-on:" in section
    assert options == {"--lmifb-allow-inconclusive", "--lmifb-no-simulate", "--lmifb-timeout"}
    assert all(f'"{o}"' in source for o in options)


INCONCLUSIVE_CONFTEST = '''
import lmifb.cli._gate as gate

def _inconclusive(path, **options):
    check = {"id": "lmi.hinf.v1", "family": "lmi", "title": "LMI (12) at vertex 1", "status": "inconclusive",
             "passed": False, "margin": 1e-13, "tolerance": 3e-12, "evidence": {}}
    return {"name": "edge", "certificate": {"verdict": "inconclusive", "checks": [check], "failed": [],
                                            "inconclusive": ["lmi.hinf.v1"], "scope": ""}}

gate.check_design = _inconclusive
'''


def test_an_inconclusive_certificate_lists_the_open_checks_and_is_skipped_only_when_allowed(pytester):
    """The verdict itself is inconclusive (a margin inside its rigorous tolerance): check_design is
    replaced in the test session by one that returns such a certificate."""
    pytester.makeconftest(INCONCLUSIVE_CONFTEST)
    folder = pytester.path / "designs"
    folder.mkdir()
    shutil.copy(EXAMPLES / "pendulum_position.json", folder / "edge.json")
    failed = pytester.runpytest_subprocess("--lmifb", str(folder), *FAST)
    failed.assert_outcomes(failed=1)
    out = failed.stdout.str()
    assert "edge: INCONCLUSIVE" in out and "lmi.hinf.v1: margin 1e-13 (tolerance 3e-12)" in out
    skipped = pytester.runpytest_subprocess("--lmifb", str(folder), "--lmifb-allow-inconclusive", "-rs", *FAST)
    skipped.assert_outcomes(skipped=1)
    assert "lmi.hinf.v1: margin 1e-13" in skipped.stdout.str()
