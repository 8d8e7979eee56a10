"""The reproduction script end to end at low resolution (``python -m lmifb.reproduce --low-res``).

Equation numbers refer to the paper cited in README.md: the figures correspond to Figs. 7-12,
15-18 and 23-24 of Section V.
"""

from __future__ import annotations

import json

import pytest

from lmifb.reproduce import run as reproduce

FIGURES = ["fig07", "fig08", "fig09", "fig10", "fig11", "fig12", "fig15", "fig16", "fig17", "fig18",
           "fig23", "fig24"]


@pytest.fixture(scope="module")
def low_res_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("reproduce")
    code = reproduce.main(["--out", str(base / "figures"), "--low-res", "--doc", str(base / "reproduction.md")])
    return code, base


def test_writes_figures_summary_and_document(low_res_run):
    code, base = low_res_run
    assert code == 0
    summary = json.loads((base / "figures" / "summary.json").read_text())
    assert summary["low_res"] is True
    for key in FIGURES:
        png = base / "figures" / summary["figures"][key]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (base / "reproduction.md").read_text()
    assert "$" not in text.replace("$$", "")  # every placeholder substituted
    for key in FIGURES:
        assert summary["figures"][key] in text


def test_summary_numbers_are_the_ones_in_the_document(low_res_run):
    _, base = low_res_run
    summary = json.loads((base / "figures" / "summary.json").read_text())
    text = (base / "reproduction.md").read_text()
    ours = summary["examples"]["quanser_suspension_position.json"]
    assert f"{ours['gamma_lmi']:.4g}" in text
    audit = summary["examples"]["quanser_suspension_velocity_paper_gain.json"]
    assert audit["exit_code"] == 1 and "poles.v2" in audit["failed"]
    assert f"{audit['failed_margins']['poles.v2']:.4g}" in text


def test_shorten_scales_every_time_span():
    raw = {"simulations": [{"name": "s", "duration": 20.0, "initial_state": [0], "closed_loop_from": 6.0,
                            "disturbance": {"type": "chirp", "amplitude": 1, "f0": 1, "f1": 10, "duration": 20.0},
                            "samples": 5000}]}
    short = reproduce.shorten(raw, factor=0.5)["simulations"][0]
    assert (short["duration"], short["closed_loop_from"], short["disturbance"]["duration"]) == (10.0, 3.0, 10.0)
    assert short["samples"] == reproduce.LOW_RES_SAMPLES
    assert raw["simulations"][0]["duration"] == 20.0


def test_open_loop_document_applies_no_input():
    from lmifb.simulation import simulate

    raw = reproduce.read_example("quanser_suspension_position.json", low_res=True)
    doc = reproduce.run_design_file(raw, simulate_and_certify=False)["doc"]
    scenario = {"name": "chirp", "duration": 1.0, "initial_state": [0.0, 0.0, 0.0, 0.0], "samples": 50,
                "disturbance": {"type": "chirp", "amplitude": 0.002, "f0": 1.0, "f1": 10.0, "duration": 1.0}}
    run = simulate(reproduce.open_loop_document(doc), scenario)["runs"][0]
    assert max(abs(v) for v in run["u"][0]) == 0.0
    assert max(abs(v) for v in run["absolute_positions"][1]) > 0.0
