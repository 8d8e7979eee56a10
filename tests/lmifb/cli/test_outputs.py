"""What ``lmifb-verify`` writes and prints: results.json against its schema (``lmifb/schemas/
result-v1.json``, docs/results-format.md), the ``--json`` object, controller.mat, re-verification from
the file alone, a tampered file, light imports of ``lmifb schema``/``--help``, and the atomic folder.

Equation numbers refer to the paper cited in README.md.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import scipy.io
from _cli_helpers import EXAMPLE_NAMES, EXAMPLES, FAST, ROOT, leftovers, run_cli, run_script

from lmifb.cli import _outputs

SCHEMA = json.loads((ROOT / "lmifb" / "schemas" / "result-v1.json").read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
HEAVY = ("cvxpy", "control", "matplotlib")


def _schema_errors(doc):
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message[:200]}" for e in VALIDATOR.iter_errors(doc)]


def test_result_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_every_example_results_json_validates(example_runs, name):
    run = example_runs[name]
    assert run["outcome"].code in (0, 1, 3), run["outcome"].err
    if run["outcome"].code == 3 and run["payload"]["checks"] == []:
        pytest.skip(f"{name}: solver inconclusive, nothing written ({run['payload']['error'][:80]})")
    doc = json.loads((run["out"] / "results.json").read_text())
    assert _schema_errors(doc) == []
    assert _outputs.is_complete(run["out"])


def test_results_json_with_simulations_validates(tmp_path):
    """The shipped pendulum examples carry (nonlinear) simulation scenarios; the runs validate too."""
    res = run_cli([EXAMPLES / "pendulum_velocity.json", "--out", tmp_path / "out", "--no-pdf", "--no-html"])
    assert res.code == 0, res.err
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["simulations"], "expected simulation runs"
    assert _schema_errors(doc) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_every_example_with_simulations_and_reports_validates(tmp_path, name):
    res = run_cli([EXAMPLES / f"{name}.json", "--out", tmp_path / "out"])
    if not (tmp_path / "out").exists():
        pytest.skip(f"{name}: exit {res.code}, nothing written")
    assert _schema_errors(json.loads((tmp_path / "out" / "results.json").read_text())) == []
    assert _outputs.is_complete(tmp_path / "out")


def test_schema_validation_catches_a_broken_document(certified_folder):
    doc = json.loads((certified_folder / "results.json").read_text())
    doc["gain"]["K"] = [["not a number"]]
    doc["certificate"]["verdict"] = "probably"
    del doc["plant"]
    errors = _schema_errors(doc)
    assert any(e.startswith("gain/K") for e in errors) and any("verdict" in e for e in errors)
    assert any("'plant' is a required property" in e for e in errors)


def test_lmifb_schema_result_prints_the_shipped_schema():
    res = run_cli(["schema", "--result"], verify=False)
    assert res.code == 0 and json.loads(res.out) == SCHEMA
    design = run_cli(["schema"], verify=False)
    assert json.loads(design.out)["$id"] == "lmifb/design/v1"


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_json_mode_prints_one_object_with_the_certificate_checks(example_runs, name):
    run = example_runs[name]
    lines = [ln for ln in run["outcome"].out.splitlines() if ln.strip()]
    assert len(lines) == 1, run["outcome"].out[:500]
    payload = json.loads(lines[0])
    assert payload["exit_code"] == run["outcome"].code
    if payload["checks"]:
        cert = json.loads((run["out"] / "results.json").read_text())["certificate"]
        assert payload["checks"] == cert["checks"] and payload["verdict"] == cert["verdict"]
        assert payload["failed"] == cert["failed"] and payload["inconclusive"] == cert["inconclusive"]
    assert "CERTIFIED" not in run["outcome"].err.upper().replace("NOT-CERTIFIED", "")


def test_json_mode_on_bad_input_is_one_object_and_logs_go_to_stderr(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "lmifb/design/v1", "name": "x"}')
    res = run_cli([bad, "--out", tmp_path / "out", "--json"])
    assert res.code == 2
    payload = json.loads(res.out)            # exactly one object: json.loads rejects trailing data
    assert payload["verdict"] == "bad-input" and payload["exit_code"] == 2 and payload["checks"] == []
    assert "'plant' is a required property" in payload["error"] and "plant" in res.err


def test_controller_mat_holds_the_gain_of_results_json(certified_folder):
    doc = json.loads((certified_folder / "results.json").read_text())
    mat = scipy.io.loadmat(certified_folder / "controller.mat")
    np.testing.assert_array_equal(mat["K"], np.array(doc["gain"]["K"]))
    for key in ("Ac", "Bc", "Cc", "Dc"):
        np.testing.assert_array_equal(mat[key], np.atleast_2d(np.array(doc["controller"][key])))


def test_reverify_reproduces_the_verdict(certified_folder):
    doc = json.loads((certified_folder / "results.json").read_text())
    res = run_cli(["verify", certified_folder / "results.json", "--json"], verify=False)
    assert res.code == 0
    payload = res.json()
    assert payload["verdict"] == doc["certificate"]["verdict"] == "certified"
    # without the design file there is nothing to bind to: every stored check but scope.binding
    stored = [c["id"] for c in doc["certificate"]["checks"]]
    assert "scope.binding" in stored
    assert [c["id"] for c in payload["checks"]] == [c for c in stored if c != "scope.binding"]


def test_reverify_with_the_design_binds_it(certified_folder):
    """Issue 10.6: `lmifb verify results.json --design design.json` checks the binding."""
    from _cli_helpers import EXAMPLES

    doc = json.loads((certified_folder / "results.json").read_text())
    res = run_cli(["verify", certified_folder / "results.json", "--json", "--design",
                   EXAMPLES / "pendulum_position.json"], verify=False)
    assert res.code == 0 and [c["id"] for c in res.json()["checks"]] == \
        [c["id"] for c in doc["certificate"]["checks"]]
    other = run_cli(["verify", certified_folder / "results.json", "--json", "--design",
                     EXAMPLES / "pendulum_velocity.json"], verify=False)
    assert other.code == 1 and "scope.binding" in other.json()["failed"]


def test_reverify_console_script(certified_folder):
    res = run_script("lmifb", ["verify", certified_folder / "results.json"])
    assert res.code == 0 and "pendulum-position: CERTIFIED" in res.out


@pytest.mark.parametrize("tamper", ["negate-K", "scale-K", "shift-X"])
def test_tampered_results_json_is_not_certified(certified_folder, tmp_path, tamper):
    doc = json.loads((certified_folder / "results.json").read_text())
    if tamper == "negate-K":
        doc["gain"]["K"] = (-np.array(doc["gain"]["K"])).tolist()
    elif tamper == "scale-K":
        doc["gain"]["K"] = (0.01 * np.array(doc["gain"]["K"])).tolist()
    else:
        X = np.array(doc["lmi"]["X"])
        doc["lmi"]["X"] = (X - 1.01 * np.linalg.eigvalsh(X)[0] * np.eye(len(X))).tolist()
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc))
    res = run_cli(["verify", path, "--json"], verify=False)
    payload = res.json()
    assert res.code in (1, 3) and payload["verdict"] != "certified"
    assert payload["failed"] or payload["inconclusive"]


def test_reverify_of_garbage_exits_2(tmp_path):
    path = tmp_path / "results.json"
    path.write_text("[1, 2, 3]")
    res = run_cli(["verify", path], verify=False)
    assert res.code == 2 and "must be a JSON object" in res.err and "Traceback" not in res.err


@pytest.mark.parametrize("argv", [["schema"], ["schema", "--result"], ["--help"], ["example"]])
def test_light_subcommands_do_not_import_the_numerical_stack(argv):
    res = run_script("lmifb", argv, python_flags=("-X", "importtime"))
    assert res.code == 0, res.err[-2000:]
    imported = {line.split("|")[-1].strip().split(".")[0] for line in res.err.splitlines()
                if line.startswith("import time:")}
    assert not imported & set(HEAVY), sorted(imported & set(HEAVY))


def test_verify_help_does_not_import_the_numerical_stack():
    res = run_script("lmifb-verify", ["--help"], python_flags=("-X", "importtime"))
    assert res.code == 0 and "exit codes:" in res.out
    assert not any(f" {m}" in line.split("|")[-1] for line in res.err.splitlines() for m in HEAVY)


def _previous_run(tmp_path: Path, certified_folder: Path) -> tuple[Path, bytes]:
    out = tmp_path / "out"
    shutil.copytree(certified_folder, out)
    assert _outputs.is_complete(out)
    return out, (out / "MANIFEST.json").read_bytes()


def test_failure_mid_write_keeps_the_previous_outputs(tmp_path, certified_folder, monkeypatch):
    out, manifest = _previous_run(tmp_path, certified_folder)
    real, written = _outputs._write_file, []

    def flaky(path, data):
        if len(written) == 1:
            raise OSError(28, "No space left on device")
        written.append(path.name)
        real(path, data)

    monkeypatch.setattr(_outputs, "_write_file", flaky)
    res = run_cli([EXAMPLES / "pendulum_velocity.json", "--out", out, *FAST])
    assert written == ["results.json"]
    assert res.code == 4 and "No space left on device" in res.err and "CERTIFIED" in res.out
    assert (out / "MANIFEST.json").read_bytes() == manifest and _outputs.is_complete(out)
    assert leftovers(tmp_path) == []


def test_renderer_failure_keeps_the_previous_outputs(tmp_path, certified_folder, monkeypatch):
    import reports

    out, manifest = _previous_run(tmp_path, certified_folder)

    def broken(doc, *args, **kwargs):
        raise RuntimeError("renderer exploded")

    monkeypatch.setattr(reports, "render_reports", broken)
    res = run_cli([EXAMPLES / "pendulum_velocity.json", "--out", out, "--no-pdf", "--no-simulate"])
    assert res.code == 3 and "renderer exploded" in res.err and "Traceback" not in res.err
    assert (out / "MANIFEST.json").read_bytes() == manifest and _outputs.is_complete(out)
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("stage", ["write", "swap"])
def test_interrupt_during_write_or_swap_leaves_one_complete_set(tmp_path, certified_folder, monkeypatch,
                                                                 stage):
    import os

    out, manifest = _previous_run(tmp_path, certified_folder)
    if stage == "write":
        def interrupted(path, data):
            raise KeyboardInterrupt
        monkeypatch.setattr(_outputs, "_write_file", interrupted)
    else:
        real_replace, calls = os.replace, []

        def replace(src, dst):
            calls.append(dst)
            if len(calls) == 2:            # out -> .old done; interrupted before .tmp -> out
                raise KeyboardInterrupt
            real_replace(src, dst)
        monkeypatch.setattr(_outputs.os, "replace", replace)
    res = run_cli([EXAMPLES / "pendulum_velocity.json", "--out", out, *FAST])
    assert res.code == 130 and "interrupted" in res.err
    assert (out / "MANIFEST.json").read_bytes() == manifest and _outputs.is_complete(out)
    assert leftovers(tmp_path) == []


def test_second_run_replaces_the_whole_set(tmp_path, certified_folder):
    out, manifest = _previous_run(tmp_path, certified_folder)
    (out / "stale.txt").write_text("from an older version")
    res = run_cli([EXAMPLES / "pendulum_velocity.json", "--out", out, *FAST])
    assert res.code == 0
    assert (out / "MANIFEST.json").read_bytes() != manifest and _outputs.is_complete(out)
    assert not (out / "stale.txt").exists()
    assert json.loads((out / "results.json").read_text())["name"] == "pendulum-velocity"
    assert leftovers(tmp_path) == []


def _signal_run(out: Path, sig: int, delay: float) -> int:
    import signal as _signal  # noqa: F401 - documents that sig is a signal number
    import subprocess
    import sys
    import time

    from _cli_helpers import BIN

    proc = subprocess.Popen([sys.executable, str(BIN / "lmifb-verify"), str(EXAMPLES / "pendulum_velocity.json"),
                             "--out", str(out), "--no-pdf", "--no-simulate", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    time.sleep(delay)
    proc.send_signal(sig)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return proc.returncode


def test_sigterm_and_sigint_at_random_moments_never_leave_a_mix(tmp_path, certified_folder):
    """Signals at random delays (seeded) during a run that replaces a previous complete output: the
    folder is afterwards the previous set or the new set (MANIFEST hashes match), nothing else."""
    import random
    import signal

    out, previous = _previous_run(tmp_path, certified_folder)
    rng = random.Random(20261214)
    seen = set()
    for k in range(8):
        delay = rng.uniform(0.2, 4.0) if k < 6 else rng.uniform(0.0, 0.2)
        if k:   # every run replaces the same previous complete set (a finished run would leave its own)
            shutil.rmtree(out)
            shutil.copytree(certified_folder, out)
        code = _signal_run(out, signal.SIGTERM if k % 2 else signal.SIGINT, delay)
        assert code in (0, 130, -signal.SIGTERM, -signal.SIGINT, 1), code
        assert _outputs.is_complete(out), f"incomplete after signal at {delay:.2f} s (exit {code})"
        name = json.loads((out / "results.json").read_text())["name"]
        assert name in ("pendulum-position", "pendulum-velocity")
        assert ((out / "MANIFEST.json").read_bytes() == previous) == (name == "pendulum-position")
        assert leftovers(tmp_path) == [], f"leftovers after signal at {delay:.2f} s"
        seen.add(name)
    # the runs signalled within 0.2 s of their start (still importing) are interrupted before any swap
    assert "pendulum-position" in seen


def test_omitted_output_block_is_written_as_zero_expressions(tmp_path):
    """Found by the fuzzer: output.G omitted (zero) left parametric.expressions without G, and
    proofs_check's box sampling crashed on it. The defaulted block is now written out."""
    from _cli_helpers import mutated, write_design

    doc = mutated("quanser_suspension_velocity", simulations=None)
    del doc["output"]["G"]
    res = run_cli([write_design(tmp_path, doc), "--out", tmp_path / "out", *FAST])
    assert res.code == 0, res.err
    expressions = json.loads((tmp_path / "out" / "results.json").read_text())["plant"]["parametric"]["expressions"]
    assert expressions["G"] == [["0.0"]] * len(doc["output"]["C"])   # ny x p zeros, p = 1
