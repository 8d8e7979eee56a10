"""Every exit code of ``lmifb-verify`` (0 certified, 1 not certified / infeasible, 2 bad input, 3
inconclusive, 4 outputs not writable), in-process and through the installed console scripts.

Equation numbers refer to the paper cited in README.md; the pendulum is Eqs. (55)-(58).
"""

from __future__ import annotations

import os
import stat

import pytest
from _cli_helpers import EXAMPLES, FAST, exact_pendulum, mutated, run_cli, run_script, write_design

PENDULUM = EXAMPLES / "pendulum_position.json"


def test_certified_example_exits_0(tmp_path):
    res = run_cli([PENDULUM, "--out", tmp_path / "out", *FAST])
    assert res.code == 0, res.err
    assert "pendulum-position: CERTIFIED" in res.out
    assert "Traceback" not in res.err


def test_console_script_certified_exits_0(tmp_path):
    res = run_script("lmifb-verify", [PENDULUM, "--out", tmp_path / "out", "--quiet", *FAST])
    assert res.code == 0, res.err
    assert res.out.strip() == "pendulum-position: certified"


@pytest.mark.parametrize("K", [[[-100.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]]])
def test_destabilizing_audit_gain_exits_1(tmp_path, K):
    design = write_design(tmp_path, mutated("pendulum_position", gain={"K": K, "source": "test"}))
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 1, res.err
    assert "NOT-CERTIFIED" in res.out and "FAILED: poles.v1" in res.out
    assert (tmp_path / "out" / "results.json").is_file()   # a refuted design is still written


def test_infeasible_region_exits_1(tmp_path):
    region = {"alpha": 39, "radius": 40, "theta_deg": 1}
    design = write_design(tmp_path, exact_pendulum(region=region))   # exact corners: proved
    res = run_cli([design, "--out", tmp_path / "out", *FAST])
    assert res.code == 1
    assert "infeasible" in res.err and "Theorems 1-2" in res.err
    # an infeasible design is still written, with its diagnosis (test_infeasible_outputs.py)
    assert '"kind": "infeasible"' in (tmp_path / "out" / "results.json").read_text()


def test_bad_input_exits_2(tmp_path):
    res = run_cli([write_design(tmp_path, '{"schema": '), "--out", tmp_path / "out"])
    assert res.code == 2 and "invalid JSON at line 1" in res.err


@pytest.mark.parametrize("argv", [["--no-such-option"], [], ["x.json", "--solver", "NOPE"],
                                  ["x.json", "--timeout", "soon"]])
def test_usage_errors_exit_2(argv):
    res = run_cli(argv)
    assert res.code == 2 and "usage: lmifb-verify" in res.err


def test_unknown_example_and_missing_file_exit_2(tmp_path):
    assert run_cli(["example", "no-such-example"], verify=False).code == 2
    res = run_cli([tmp_path / "missing.json", "--out", tmp_path / "out"])
    assert res.code == 2 and "cannot read file" in res.err


def test_timeout_exits_3_without_output(tmp_path):
    res = run_cli([PENDULUM, "--out", tmp_path / "out", "--timeout", "0.001", *FAST])
    assert res.code == 3
    assert "--timeout of 0.001 s" in res.err and "Traceback" not in res.err
    assert not (tmp_path / "out").exists()


def test_console_script_timeout_exits_3(tmp_path):
    res = run_script("lmifb-verify", [PENDULUM, "--out", tmp_path / "out", "--timeout", "0.001", *FAST])
    assert res.code == 3 and "nothing certified" in res.err and "Traceback" not in res.err


def test_parent_is_a_file_exits_4_and_still_prints_the_verdict(tmp_path):
    (tmp_path / "file").write_text("not a folder")
    res = run_cli([PENDULUM, "--out", tmp_path / "file" / "out", *FAST])
    assert res.code == 4
    assert "pendulum-position: CERTIFIED" in res.out and "outputs:" not in res.out
    assert "cannot write outputs" in res.err
    assert (tmp_path / "file").read_text() == "not a folder"


def test_parent_is_a_file_json_reports_out_null(tmp_path):
    (tmp_path / "file").write_text("x")
    res = run_cli([PENDULUM, "--out", tmp_path / "file" / "out", "--json", *FAST])
    payload = res.json()
    assert res.code == 4 and payload["exit_code"] == 4
    assert payload["verdict"] == "certified" and payload["out"] is None


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root ignores directory modes")
def test_read_only_parent_exits_4(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        res = run_cli([PENDULUM, "--out", ro / "out", *FAST])
    finally:
        ro.chmod(stat.S_IRWXU)
    assert res.code == 4 and "CERTIFIED" in res.out and "cannot write outputs" in res.err


def test_read_only_filesystem_exits_4(tmp_path):
    target = "/proc/lmifb-out"   # procfs refuses mkdir even for root
    if os.path.exists(target) or not os.path.isdir("/proc"):
        pytest.skip("no procfs")
    res = run_cli([PENDULUM, "--out", target, *FAST])
    assert res.code == 4 and "CERTIFIED" in res.out


def test_foreign_folder_is_not_replaced_exits_4(tmp_path):
    """``--out`` naming a user's folder (no MANIFEST.json) must not swap it away and delete it."""
    mine = tmp_path / "project"
    mine.mkdir()
    (mine / "notes.txt").write_text("precious")
    res = run_cli([PENDULUM, "--out", mine, *FAST])
    assert res.code == 4 and "not an lmifb output folder" in res.err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert (mine / "notes.txt").read_text() == "precious"


def test_existing_file_as_out_is_not_replaced_exits_4(tmp_path):
    target = tmp_path / "results"
    target.write_text("keep me")
    res = run_cli([PENDULUM, "--out", target, *FAST])
    assert res.code == 4 and "is not a folder" in res.err
    assert target.read_text() == "keep me"


def test_lmifb_run_subcommand_matches_lmifb_verify(tmp_path):
    res = run_cli(["run", PENDULUM, "--out", tmp_path / "out", "--quiet", *FAST], verify=False)
    assert res.code == 0 and res.out.strip() == "pendulum-position: certified"
