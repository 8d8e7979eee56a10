"""The CLI prints the gain's size and the gain bound that shaped the design (issue 11, "sane gains")."""

from __future__ import annotations

import json

import numpy as np
from _cli_helpers import EXAMPLES, FAST, run_cli


def test_the_verdict_names_the_gain_and_its_bound(tmp_path):
    res = run_cli([EXAMPLES / "pendulum_position.json", "--out", tmp_path / "out", *FAST])
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    K = np.array(doc["gain"]["K"], dtype=float)
    line = next(s for s in res.out.splitlines() if "gain ||K||" in s)
    assert f"{np.linalg.norm(K, 2):.3g}" in line        # the 2-norm of the stored gain, computed here
    bound = doc["conditioning"]["gain_bound"]
    assert (f"r_b = {bound:.4g}" in line) if bound is not None else ("no gain bound" in line)
    assert "not a claim" in line or "no gain bound" in line


def test_an_audit_without_lyapunov_matrix_prints_no_cond_x(tmp_path):
    res = run_cli([EXAMPLES / "pendulum_position_paper_gain.json", "--out", tmp_path / "out", *FAST])
    assert "Traceback" not in res.err and "internal error" not in res.err
    assert all("cond(X)" not in s for s in res.out.splitlines() if "gain ||K||" in s)


def _hint_case(objective="feasible", source="synthesized", reason="the error bound 0.00493 exceeds "
               "0.001: too ill-conditioned for this comparison to decide", cid="equivalence.tf.v1",
               status="inconclusive"):
    from lmifb.cli._run import _hint_lines

    doc = {"design": {"objective": objective}, "gain": {"source": source},
           "conditioning": {"gain_norm": 72343.3}}
    check = {"id": cid, "status": status, "evidence": {"reason": reason}}
    cert = {"checks": [check], "inconclusive": [cid] if status == "inconclusive" else [], "failed": []}
    return _hint_lines(doc, cert)


def test_an_ill_conditioned_comparison_suggests_the_smallest_gain():
    (line,) = _hint_case()
    assert "||K|| = 7.23e+04" in line and '"objective": "min-gain"' in line


def test_no_hint_where_it_would_not_help():
    assert _hint_case(objective="min-gain") == []                  # already the smallest gain
    assert _hint_case(source="audit") == []                         # a given gain: nothing to design
    assert _hint_case(reason="the transfer functions differ") == []  # not a conditioning problem
    assert _hint_case(cid="poles.v1") == []                          # not the loop comparison
    assert _hint_case(status="pass") == []
