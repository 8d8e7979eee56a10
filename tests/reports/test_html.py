"""HTML report: verdict, checks, self-containment, escaping, audit wording, simulations."""

from __future__ import annotations

import copy
import re
import sys
import types

import pytest

import reports

_SRC_HREF = re.compile(r"""\b(?:src|href)\s*=\s*["']?([^"'\s>]*)""", re.IGNORECASE)


def test_html_states_verdict_and_every_check_id(pendulum_result):
    html = reports.render_html(pendulum_result)
    assert "NOT CERTIFIED" in html
    for check in pendulum_result["certificate"]["checks"]:
        assert check["id"] in html


def test_failing_check_is_listed_before_the_families(pendulum_result):
    html = reports.render_html(pendulum_result)
    summary = html.index("did not pass")
    assert summary < html.index("poles-box.mass") < html.index("controllability.plant.v1")


def test_html_is_self_contained(mimo_result):
    html = reports.render_html(mimo_result)
    assert "CERTIFIED" in html and '<img class="figure"' in html
    assert "<script" not in html.lower()
    links = _SRC_HREF.findall(html)
    assert links, "the figures are embedded images"
    assert all(link.startswith("data:image/png;base64,") for link in links), links[:3]
    assert "@import" not in html and "url(http" not in html


def test_document_text_is_escaped(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    result["name"] = "<script>alert(1)</script>"
    result["plant"]["names"]["states"] = ["<b>phi</b>", "phi_dot"]
    check = result["certificate"]["checks"][0]
    check["title"] = '<img src="http://evil.example/x.png">'
    check["evidence"] = {"note": "<script>x</script>"}
    html = reports.render_html(result)
    assert "<script" not in html.lower()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<b>phi</b>" not in html and "&lt;b&gt;phi&lt;/b&gt;" in html
    assert '<img src="http' not in html


@pytest.mark.parametrize(("verdict", "word"), [("certified", "CERTIFIED"),
                                               ("inconclusive", "INCONCLUSIVE")])
def test_each_verdict_has_its_words_and_colour(pendulum_result, verdict, word):
    result = copy.deepcopy(pendulum_result)
    result["certificate"]["verdict"] = verdict
    html = reports.render_html(result)
    assert f'class="verdict {verdict}"' in html and f">{word}<" in html


def test_missing_certificate_says_not_checked(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    result["certificate"] = None
    html = reports.render_html(result)
    assert "NOT CHECKED" in html and "No checks recorded" in html


def test_synthesis_scope_explains_vertices_and_sampled_grids(pendulum_result):
    html = reports.render_html(pendulum_result)
    assert pendulum_result["certificate"]["scope"] in html
    assert "2 vertices" in html and "common matrix X" in html and "sampled evidence" in html


def test_audit_mode_wording_differs(audit_result):
    html = reports.render_html(audit_result)
    assert "Audit mode" in html and "common matrix X, so they hold" not in html
    assert "common Lyapunov matrix (K = M X" not in html  # no X table


def test_realized_controller_in_words(pendulum_result, mimo_result):
    position = reports.render_html(pendulum_result)
    assert "z&#39; = (−K1 + K3 K2) d − K3 z" in position and "u = z − K2 d" in position
    assert "z(0) = 0" in position
    velocity = reports.render_html(mimo_result)
    assert "g&#39; = (K3 K2 − K1) v − K3 g" in velocity and "u = K3 g − K3 K2 v" in velocity


def test_exogenous_terms_appear_when_E_is_nonzero(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    result["plant"]["E"] = [[0.5]]
    result["plant"]["S"] = [[2.0]]
    html = reports.render_html(result)
    assert "K3 K2 S⁻¹ E ω" in html and "ω&#39; = w" in html


def _fake_simulation_module(calls):
    from matplotlib.figure import Figure

    module = types.ModuleType("reports.sim_figures")

    def simulation_figures(result):
        calls.append(result["name"])
        fig = Figure()
        fig.add_subplot().plot([0, 1], [0, 1])
        return [("Step response <u>", fig)]

    module.simulation_figures = simulation_figures
    return module


def test_simulations_render_metrics_and_figures(pendulum_result, monkeypatch):
    calls: list[str] = []
    monkeypatch.setitem(sys.modules, "reports.sim_figures", _fake_simulation_module(calls))
    result = copy.deepcopy(pendulum_result)
    result["simulations"] = [{"name": "release from 45°", "metrics": {
        "peak_u": [12.34567], "u_max": None, "settling_time_s": 0.8123, "overshoot": 0.05}}]
    html = reports.render_html(result)
    assert calls == [result["name"]]
    assert "Simulation metrics" in html and "release from 45°" in html and "12.35" in html
    assert "Step response &lt;u&gt;" in html and html.count('<img class="figure"') == 2


def test_simulations_without_the_figure_module(pendulum_result, monkeypatch):
    monkeypatch.setitem(sys.modules, "reports.sim_figures", None)  # import raises ImportError
    result = copy.deepcopy(pendulum_result)
    result["simulations"] = [{"name": "s1", "metrics": {"peak_u": [1.0], "u_max": [2.0],
                                                        "settling_time_s": 1.0, "overshoot": 0.1}}]
    html = reports.render_html(result)
    # the pole map and the default initial-condition response (no run can be drawn)
    assert "Simulation metrics" in html and html.count('<img class="figure"') == 2
    assert "Default initial-condition response" in html


def test_state_feedback_baseline_renders(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    K = [[778.1146 / 62.217, 50.2633 / 62.217]]
    result["design"]["feedback"] = "state"
    result["augmented"] = {"kind": "state", "n": 2, "state_names": ["phi", "phi_dot"],
                           "vertices": result["plant"]["vertices"]}
    result["gain"] = {"K": K, "K1": [K[0][:1]], "K2": [K[0][1:]], "K3": None, "source": "synthesized"}
    result["lmi"]["X"] = [[1.0, 0.0], [0.0, 1.0]]
    result["controller"] = {"kind": "state", "Ac": [], "Bc": [], "Cc": [[]],
                            "Dc": [[-K[0][0], -K[0][1]]], "nc": 0,
                            "measurements": ["phi", "phi_dot"],
                            "measurement_kind": ["position", "velocity"], "state_names": [],
                            "initialization": {"rule": "none", "default": "none"}}
    html = reports.render_html(result)
    assert "u = −K x" in html and "Dc" in html and ">Cc<" not in html
    assert reports.render_pdf(result).startswith(b"%PDF")


def test_many_vertices_share_one_marker_style(mimo_result):
    from reports import figures

    result = copy.deepcopy(mimo_result)
    result["augmented"]["vertices"] = result["augmented"]["vertices"] * 3  # 12 vertices
    fig = figures.pole_map(result)
    labels = [str(line.get_label()) for line in fig.axes[0].get_lines()]
    assert "vertices (12)" in labels
    figures.close(fig)


def _scenario():
    import numpy as np

    t = np.linspace(0.0, 2.0, 41)
    x = [(np.exp(-3 * t) * 0.78).tolist(), (-3 * np.exp(-3 * t) * 0.78).tolist()]
    u = [(np.sin(t) * 20).tolist()]
    run = {"name": "release @ m = 0.11", "t": t.tolist(), "x": x, "u": u, "u_command": None,
           "xi": [], "omega": None, "w": None, "absolute_positions": None, "closed_loop_from": 0.0,
           "controller_kind": "position", "design_loop": {"x": x, "u": u},
           "max_abs_difference": 1e-9,
           "metrics": {"peak_u": [20.0], "u_max": [25.0], "peak_u_within_limit": True,
                       "settling_time_s": [1.3, None], "overshoot": [0.0]}}
    return {"name": "release", "runs": [run]}


def test_scenarios_with_runs_render_with_the_real_figure_module(pendulum_result):
    pytest.importorskip("reports.sim_figures")
    result = copy.deepcopy(pendulum_result)
    result["simulations"] = [_scenario()]
    html = reports.render_html(result)
    assert "release @ m = 0.11" in html and ">yes<" in html
    # every settling time names its state: phi settles in 1.3 s, phi_dot does not settle (None)
    assert re.search(r'<span>phi</span> <span class="num">1\.3</span>', html)
    assert re.search(r'<span>phi_dot</span> <span class="num">—</span>', html)
    assert html.count('<img class="figure"') >= 2
    assert "<script" not in html.lower()
    assert reports.render_pdf(result).startswith(b"%PDF")
