"""Every output lmifb writes can be read back by ``lmifb verify`` and ``lmifb report`` (issue 12).

Equation numbers refer to the paper cited in README.md. results.json is the certificate and stays well
under 1 MB; the simulation traces live in ``simulations.npz`` (no pickle), referenced from results.json
with their sha256 and listed in MANIFEST.json (docs/results-format.md).
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile

import numpy as np
import pytest
from _cli_helpers import EXAMPLE_NAMES, EXAMPLES, run_cli

from lmifb.cli import _outputs
from lmifb.cli._traces import TRACES_FILE, split_traces
from reports.traces import TracesError, attach_traces, load_result_folder

ONE_MB = 1_000_000


@pytest.fixture(scope="module")
def simulated_runs(tmp_path_factory):
    """``name -> (exit code, output folder)`` of every shipped example, simulations included."""
    root = tmp_path_factory.mktemp("simulated")
    runs = {}
    for name in EXAMPLE_NAMES:
        out = root / name
        res = run_cli([EXAMPLES / f"{name}.json", "--out", out, "--no-pdf", "--no-html", "--quiet"])
        runs[name] = (res.code, out, res.err)
    return runs


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_every_example_output_is_small_and_reads_back(simulated_runs, name, tmp_path):
    code, out, err = simulated_runs[name]
    assert code in (0, 1), err
    size = (out / "results.json").stat().st_size
    assert size < ONE_MB, f"{name}: results.json is {size} bytes"
    assert _outputs.is_complete(out)
    doc = json.loads((out / "results.json").read_text())
    if doc["simulations"]:
        manifest = json.loads((out / "MANIFEST.json").read_text())["files"]
        blob = (out / TRACES_FILE).read_bytes()
        assert manifest[TRACES_FILE]["sha256"] == hashlib.sha256(blob).hexdigest()
        assert all(run["traces"]["sha256"] == manifest[TRACES_FILE]["sha256"] for run in doc["simulations"])
        assert "t" not in doc["simulations"][0] and "metrics" in doc["simulations"][0]
    again = run_cli(["verify", out / "results.json"], verify=False)
    assert again.code == code, again.err
    report = run_cli(["report", out / "results.json", "--no-pdf"], verify=False)
    assert report.code == 0, report.err
    assert _outputs.is_complete(out)       # the report was added through the one writer


def test_the_report_of_a_read_back_folder_draws_the_simulations(simulated_runs):
    import reports
    from reports.sim_figures import simulation_figures

    _, out, _ = simulated_runs["pendulum_position"]
    slim = json.loads((out / "results.json").read_text())
    doc = load_result_folder(out)
    run = doc["simulations"][0]
    assert len(run["t"]) == len(run["x"][0]) > 100 and "x" in run["design_loop"]
    assert simulation_figures(slim) == [] and simulation_figures(doc)   # the figures need the traces
    with_traces = reports.render_reports(doc, pdf=False)["report.html"]
    without = reports.render_reports(slim, pdf=False)["report.html"]
    assert with_traces.count(b"<figure") > without.count(b"<figure")


def test_the_npz_holds_no_pickles_and_only_float_arrays(simulated_runs):
    _, out, _ = simulated_runs["quanser_suspension_position"]
    with np.load(out / TRACES_FILE, allow_pickle=False) as npz:
        assert npz.files and all(npz[k].dtype == np.float64 for k in npz.files)
    with zipfile.ZipFile(out / TRACES_FILE) as archive:
        assert all(name.endswith(".npy") for name in archive.namelist())


def _doc_with_runs():
    rng = np.random.default_rng(0)
    run = {"name": "r @ vertex 1", "t": [0.0, 0.5, 1.0], "x": rng.normal(size=(2, 3)).tolist(),
           "u": [[1.0, 2.0, 3.0]], "u_command": None, "xi": [], "omega": None, "w": None,
           "absolute_positions": None, "design_loop": {"x": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], "u": [[0.1, 0.2, 0.3]]},
           "max_abs_difference": 0.0, "metrics": {"peak_u": [3.0]}}
    return {"name": "d", "simulations": [run, dict(run, name="second", u_command=[[9.0, 8.0, 7.0]])]}


def test_split_then_attach_gives_back_every_run_exactly():
    doc = _doc_with_runs()
    slim, blob = split_traces(doc)
    assert blob is not None and slim["simulations"][0]["u_command"] is None
    assert set(slim["simulations"][1]) == {"name", "omega", "w", "absolute_positions", "max_abs_difference",
                                           "metrics", "traces"}
    assert attach_traces(slim, blob=blob) == doc
    assert split_traces({"simulations": None}) == ({"simulations": None}, None)


def test_traces_of_another_run_are_refused(tmp_path):
    slim, blob = split_traces(_doc_with_runs())
    other = io.BytesIO()
    np.savez_compressed(other, **{"0/t": np.zeros(3)})
    with pytest.raises(TracesError, match="sha256 differs"):
        attach_traces(slim, blob=other.getvalue())
    (tmp_path / TRACES_FILE).write_bytes(b"not a zip")
    forged = json.loads(json.dumps(slim))
    for run in forged["simulations"]:
        run["traces"]["sha256"] = hashlib.sha256(b"not a zip").hexdigest()
    with pytest.raises(TracesError, match="not a readable npz"):
        attach_traces(forged, tmp_path)
    assert attach_traces(slim, tmp_path / "absent") is slim       # no file: metrics only, no figures


def test_report_of_a_folder_with_foreign_traces_is_bad_input(simulated_runs, tmp_path):
    _, out, _ = simulated_runs["pendulum_velocity"]
    folder = tmp_path / "copy"
    folder.mkdir()
    (folder / "results.json").write_bytes((out / "results.json").read_bytes())
    other = io.BytesIO()
    np.savez_compressed(other, **{"0/t": np.zeros(3)})
    (folder / TRACES_FILE).write_bytes(other.getvalue())
    res = run_cli(["report", folder / "results.json", "--no-pdf"], verify=False)
    assert res.code == 2 and "sha256 differs" in res.err
