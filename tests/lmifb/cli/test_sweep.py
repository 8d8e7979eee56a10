"""``lmifb sweep``: every point certified or refused, identical whatever the executor, lost workers survived."""

from __future__ import annotations

import json
import os

import pytest
from _cli_helpers import EXAMPLES, run_cli

from lmifb.cli import _sweep

PENDULUM = EXAMPLES / "pendulum_position.json"


def _sweep_json(out):
    return json.loads((out / "sweep.json").read_text())


def test_ranges_and_usage_errors_name_the_option(tmp_path):
    assert _sweep.parse_range("2:12:6", "--alpha") == [2.0, 4.0, 6.0, 8.0, 10.0, 12.0]
    assert _sweep.parse_range("1,3", "--alpha") == [1.0, 3.0]
    with pytest.raises(_sweep.SweepUsageError, match="--alpha 'x:y'"):
        _sweep.parse_range("x:y", "--alpha")
    res = run_cli(["sweep", PENDULUM, "--out", tmp_path / "s"], verify=False)
    assert res.code == 2 and "give at least one axis" in res.err
    res = run_cli(["sweep", PENDULUM, "--feedback", "positions", "--out", tmp_path / "s"], verify=False)
    assert res.code == 2 and "--feedback 'positions'" in res.err
    assert not (tmp_path / "s").exists()


def test_scaled_design_scales_intervals_about_their_centre():
    design = json.loads(PENDULUM.read_text())
    lo, hi = design["plant"]["parameters"]["m"]["min"], design["plant"]["parameters"]["m"]["max"]
    doc = _sweep.scaled_design(design, {"scale_uncertainty": 2.0, "alpha": 3.0, "feedback": "velocity"})
    c, h = (lo + hi) / 2, (hi - lo) / 2
    assert doc["plant"]["parameters"]["m"] == {"min": pytest.approx(c - 2 * h), "max": pytest.approx(c + 2 * h)}
    assert doc["region"]["alpha"] == 3.0 and doc["feedback"] == "velocity"
    assert design["plant"]["parameters"]["m"]["min"] == lo   # the input is not changed


def test_every_point_is_what_lmifb_verify_says(tmp_path):
    res = run_cli(["sweep", PENDULUM, "--alpha", "1:3:2", "--feedback", "position,velocity",
                   "--workers", "1", "--out", tmp_path / "seq"], verify=False)
    assert res.code == 0, res.err
    doc = _sweep_json(tmp_path / "seq")
    assert [r["point"] for r in doc["points"]] == [
        {"alpha": 1.0, "feedback": "position"}, {"alpha": 1.0, "feedback": "velocity"},
        {"alpha": 3.0, "feedback": "position"}, {"alpha": 3.0, "feedback": "velocity"}]
    # independent: the point's own design file through lmifb-verify gives the same verdict
    design = json.loads(PENDULUM.read_text())
    point_file = tmp_path / "point.json"
    point_file.write_text(json.dumps(_sweep.scaled_design(design, doc["points"][3]["point"])))
    single = run_cli([point_file, "--json", "--no-pdf", "--no-html", "--out", tmp_path / "one"])
    assert single.json()["verdict"] == doc["points"][3]["outcome"]
    assert (tmp_path / "seq" / "sweep.html").read_text().count("<svg") >= 1


def test_local_workers_give_the_same_sweep_json_and_a_lost_worker_is_survived(tmp_path, monkeypatch):
    args = ["sweep", PENDULUM, "--alpha", "1:3:2", "--feedback", "position,velocity", "--no-html"]
    assert run_cli([*args, "--workers", "1", "--out", tmp_path / "seq"], verify=False).code == 0
    monkeypatch.setenv(_sweep._KILL_ENV, f"{tmp_path}:2")
    res = run_cli([*args, "--workers", "2", "--out", tmp_path / "par"], verify=False)
    assert res.code == 0, res.err
    assert (tmp_path / "killed-2").exists()                 # the worker of point 2 died once
    assert (tmp_path / "par" / "sweep.json").read_bytes() == (tmp_path / "seq" / "sweep.json").read_bytes()


def test_dask_local_cluster_gives_the_same_sweep_json(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    args = ["sweep", PENDULUM, "--alpha", "1:3:2", "--feedback", "position", "--no-html"]
    assert run_cli([*args, "--workers", "1", "--out", tmp_path / "seq"], verify=False).code == 0
    monkeypatch.setenv(_sweep._KILL_ENV, f"{tmp_path}:1")
    res = run_cli([*args, "--dask", "local", "--out", tmp_path / "dask"], verify=False)
    assert res.code == 0, res.err
    assert (tmp_path / "killed-1").exists()                 # a Dask worker was lost and the point retried
    assert (tmp_path / "dask" / "sweep.json").read_bytes() == (tmp_path / "seq" / "sweep.json").read_bytes()


def test_bisection_reports_a_certified_scale_next_to_a_refused_one(tmp_path):
    res = run_cli(["sweep", PENDULUM, "--bisect-uncertainty", "--bisect-max", "8", "--bisect-steps", "3",
                   "--workers", "1", "--no-html", "--out", tmp_path / "b"], verify=False)
    assert res.code == 0, res.err
    (b,) = _sweep_json(tmp_path / "b")["bisections"]
    best = b["largest_certified_scale"]
    assert best is not None and best >= 1.0                # the shipped interval itself is certified
    outcomes = dict((s, o) for s, o in b["tested"])
    assert outcomes[best] == "certified"
    if b["refused_scale"] is not None:
        assert outcomes[b["refused_scale"]] != "certified" and b["refused_scale"] > best
    # the certified intervals are the design's intervals scaled by `best`, checked independently
    design = json.loads(PENDULUM.read_text())
    row = _sweep.run_point((0, design, {"scale_uncertainty": best}))
    assert row["outcome"] == "certified"
    assert "m" in b["intervals"] and os.environ.get(_sweep._KILL_ENV) is None
