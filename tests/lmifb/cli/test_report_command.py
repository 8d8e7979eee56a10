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
    assert all(c["id"] in html for c in doc["certificate"]["checks"])
    pdf = pypdf.PdfReader(io.BytesIO((tmp_path / "rep" / "report.pdf").read_bytes()))
    assert "CERTIFIED" in "".join(p.extract_text() for p in pdf.pages).upper()


def test_report_of_a_malformed_result_is_bad_input(tmp_path):
    bad = tmp_path / "results.json"
    bad.write_text(json.dumps({"schema": "lmifb/result/v1", "name": "x"}))
    res = run_cli(["report", bad, "--out", tmp_path / "rep"], verify=False)
    assert res.code == 2 and "$.design" in res.err and "Traceback" not in res.err
    assert not (tmp_path / "rep").exists()
