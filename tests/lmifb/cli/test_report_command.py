"""``lmifb report RESULTS.json``: renders the reports of a stored result; malformed input is exit 2."""

from __future__ import annotations

import io
import json

import pypdf
from _cli_helpers import run_cli


def test_report_renders_html_and_pdf_of_a_stored_result(tmp_path, certified_folder):
    res = run_cli(["report", certified_folder / "results.json", "--out", tmp_path / "rep"], verify=False)
    assert res.code == 0, res.err
    doc = json.loads((certified_folder / "results.json").read_text())
    html = (tmp_path / "rep" / "report.html").read_text()
    # the report re-verifies (no design file here, so no scope.binding check)
    assert all(c["id"] in html for c in doc["certificate"]["checks"] if c["id"] != "scope.binding")
    pdf = pypdf.PdfReader(io.BytesIO((tmp_path / "rep" / "report.pdf").read_bytes()))
    assert "CERTIFIED" in "".join(p.extract_text() for p in pdf.pages).upper()


def _forged(certified_folder, tmp_path):
    """A results file whose gain was corrupted but whose stored certificate still says certified."""
    doc = json.loads((certified_folder / "results.json").read_text())
    doc["gain"]["K"] = [[-v for v in row] for row in doc["gain"]["K"]]
    path = tmp_path / "forged.json"
    path.write_text(json.dumps(doc))
    return path


def test_report_of_a_forged_certificate_re_verifies(tmp_path, certified_folder):
    """Issue 10.5: the stored 'certified' of a forged file is not rendered as certified."""
    res = run_cli(["report", _forged(certified_folder, tmp_path), "--out", tmp_path / "rep",
                   "--no-pdf"], verify=False)
    assert res.code == 0, res.err
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "NOT CERTIFIED" in html and "Every check passed" not in html


def test_report_of_the_stored_certificate_says_so(tmp_path, certified_folder):
    res = run_cli(["report", _forged(certified_folder, tmp_path), "--out", tmp_path / "rep",
                   "--no-pdf", "--stored"], verify=False)
    assert res.code == 0, res.err
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "NOT RE-VERIFIED" in html and "Every check passed" not in html


def test_report_of_a_malformed_result_is_bad_input(tmp_path):
    bad = tmp_path / "results.json"
    bad.write_text(json.dumps({"schema": "lmifb/result/v1", "name": "x"}))
    res = run_cli(["report", bad, "--out", tmp_path / "rep"], verify=False)
    assert res.code == 2 and "$.design" in res.err and "Traceback" not in res.err
    assert not (tmp_path / "rep").exists()
