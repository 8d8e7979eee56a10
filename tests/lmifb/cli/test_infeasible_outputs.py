"""An infeasible design still writes its output folder: results.json (lmifb/infeasible/v1), the report.

Equation numbers refer to the paper cited in README.md: the pendulum of Section V-A (with exact binary64
data, ``_cli_helpers.EXACT_PENDULUM_PLANT``: infeasibility is proved only at exact corners) has no
common Lyapunov matrix for alpha = 10 < |s| < r = 10.5 (LMIs (14)-(15)). The folder is read back with
``lmifb verify`` (same exit code; a tampered certificate is not reported as proved) and ``lmifb
report``; its MANIFEST.json lists every file with its sha256.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from _cli_helpers import ROOT, exact_pendulum, run_cli, write_design

import lmifb.diagnosis
import lmifb.synthesis
from lmifb.cli import _outputs

REGION = {"alpha": 10, "radius": 10.5}
SCHEMA = json.loads((ROOT / "lmifb" / "schemas" / "infeasible-v1.json").read_text())


@pytest.fixture(scope="module")
def proved(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    tmp = tmp_path_factory.mktemp("infeasible")
    design = write_design(tmp, exact_pendulum(region=REGION))
    res = run_cli([design, "--out", tmp / "out", "--no-pdf", "--no-simulate"])
    return res, tmp / "out"


def test_the_folder_is_written_and_complete(proved: tuple) -> None:
    res, out = proved
    assert res.code == 1, res.err
    assert "infeasible (proved: dual certificate verified)" in res.err
    assert sorted(p.name for p in out.iterdir()) == ["MANIFEST.json", "report.html", "results.json"]
    assert _outputs.is_complete(out)
    doc = json.loads((out / "results.json").read_text())
    jsonschema.Draft202012Validator(SCHEMA).validate(doc)
    assert (doc["schema"], doc["kind"], doc["status"]) == ("lmifb/infeasible/v1", "infeasible", "proved")
    assert doc["certificate"]["verdict"] == "not-certified"
    assert doc["infeasibility"]["dual_certificate"]["region"] == {"alpha": 10.0, "radius": 10.5,
                                                                  "theta_deg": None}
    assert doc["plant"]["vertices"] and doc["design"]["region"]["alpha"] == 10
    assert "relax alpha to ≤" in res.out and "relax r to ≥" in res.out


def test_the_report_says_what_to_relax(proved: tuple) -> None:
    html = (proved[1] / "report.html").read_text()
    assert "INFEASIBLE — proved by dual certificate" in html and "NOT CERTIFIED" not in html
    assert "alpha = 10 [LMI (14)] alone at all vertices" in html
    assert "relax alpha to ≤" in html and "relax r to ≥" in html


def test_verify_reads_it_back_with_the_same_exit_code(proved: tuple) -> None:
    res = run_cli(["verify", proved[1] / "results.json", "--json"], verify=False)
    assert res.code == 1, res.err
    payload = res.json()
    assert payload["verdict"] == "not-certified" and payload["status"] == "proved"
    assert "infeasibility.proof" not in payload["failed"]


def test_report_renders_it_through_the_one_writer(proved: tuple) -> None:
    out = proved[1]
    res = run_cli(["report", out / "results.json"], verify=False)
    assert res.code == 0, res.err
    assert _outputs.is_complete(out)
    assert (out / "report.pdf").read_bytes().startswith(b"%PDF")
    assert "INFEASIBLE — proved by dual certificate" in (out / "report.html").read_text()


def _tampered(proved: tuple, tmp_path: Path, change) -> Path:
    doc = json.loads((proved[1] / "results.json").read_text())
    change(doc["infeasibility"]["dual_certificate"])
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc))
    return path


def _negate(cert: dict) -> None:
    c = cert["certificate"]
    c["Z0"] = (-np.array(c["Z0"])).tolist()
    for block in c["blocks"]:
        block["Z"] = (-np.array(block["Z"])).tolist()


def _other_region(cert: dict) -> None:
    cert["region"] = {"alpha": 10.0, "radius": 10.25, "theta_deg": None}   # another (also empty-ish) problem


@pytest.mark.parametrize("change", [_negate, _other_region])
def test_a_tampered_certificate_is_not_proved(proved: tuple, tmp_path: Path, change) -> None:
    path = _tampered(proved, tmp_path, change)
    res = run_cli(["verify", path], verify=False)
    assert res.code == 3, res.err
    assert "NOT CERTIFIED" in res.out and "proved by dual certificate" not in res.out
    res = run_cli(["report", path, "--no-pdf"], verify=False)
    assert res.code == 0 and "NOT CERTIFIED" in (tmp_path / "report.html").read_text()


def test_unproved_infeasibility_writes_a_not_certified_folder(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(lmifb.synthesis, "find_certificate", lambda *a, **k: None)
    monkeypatch.setattr(lmifb.diagnosis, "BUDGET_S", 0.0)       # the design probe only: fast
    design = write_design(tmp_path, exact_pendulum(region=REGION))
    res = run_cli([design, "--out", tmp_path / "out", "--no-pdf", "--no-simulate", "--json"])
    assert res.code == 3, res.err
    payload = res.json()
    assert (payload["verdict"], payload["status"]) == ("inconclusive", "not-proved")
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["infeasibility"]["dual_certificate"] is None and doc["diagnosis"]["probes"]
    html = (tmp_path / "out" / "report.html").read_text()
    assert "NOT CERTIFIED — solver reported infeasibility without proof" in html
    assert run_cli(["verify", tmp_path / "out" / "results.json"], verify=False).code == 3


def test_verify_with_the_design_file_binds_the_document_to_it(proved: tuple, tmp_path: Path) -> None:
    results = proved[1] / "results.json"
    same = write_design(tmp_path, exact_pendulum(region=REGION), "same.json")
    res = run_cli(["verify", results, "--design", same, "--json"], verify=False)
    assert res.code == 1 and res.json()["failed"] == [], res.err
    assert {"scope.binding", "consistency.scope-vertices"} <= {c["id"] for c in res.json()["checks"]}
    other = write_design(tmp_path, exact_pendulum(region={"alpha": 10, "radius": 10.4}), "other.json")
    res = run_cli(["verify", results, "--design", other, "--json"], verify=False)
    assert res.code == 3 and "scope.binding" in res.json()["failed"]


def test_swapped_plant_vertices_are_caught_by_the_design_file(proved: tuple, tmp_path: Path) -> None:
    """The stored plant and the certificate's plant changed together (so the certificate is still bound
    to the document): the vertices the checker derives from the design file itself differ."""
    doc = json.loads((proved[1] / "results.json").read_text())
    for vertices in (doc["plant"]["vertices"], doc["infeasibility"]["dual_certificate"]["plant"]["vertices"]):
        vertices[0]["B"] = (2 * np.array(vertices[0]["B"])).tolist()
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc))
    design = write_design(tmp_path, exact_pendulum(region=REGION), "design.json")
    res = run_cli(["verify", path, "--design", design, "--json"], verify=False)
    assert res.code == 3 and "consistency.scope-vertices" in res.json()["failed"]


def test_a_malformed_infeasible_document_is_bad_input(tmp_path: Path) -> None:
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"schema": "lmifb/infeasible/v1", "name": "x"}))
    res = run_cli(["verify", path], verify=False)
    assert res.code == 2 and "$.design: missing" in res.err
    res = run_cli(["report", path], verify=False)
    assert res.code == 2 and "$.design: missing" in res.err
