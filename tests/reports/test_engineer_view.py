"""What an engineer reads (issue 12): units, the sigma plot's range, gamma and its floor, margins
relative to their tolerance, default responses, vertex numbering, open-loop overlays, the summary.

Every expectation is computed here with numpy/scipy (matrix exponentials, SVDs, an ODE solver), never
by calling the code under test a second way. Equation numbers refer to the paper cited in the README.
"""

from __future__ import annotations

import copy
import io
import re

import numpy as np
import pypdf
import pytest
import scipy.integrate
import scipy.linalg

import reports
from reports import _content, _plant_point, _responses, _summary, _units, figures, sim_figures


def _closed_loop(result, i):
    v = result["augmented"]["vertices"][i]
    K = np.atleast_2d(np.array(result["gain"]["K"], dtype=float))
    A, B = np.array(v["A"], dtype=float), np.array(v["B"], dtype=float)
    return A - B @ K


def _with_peak_evidence(result):
    """mimo_result with hinf.v* evidence: the peak of each vertex found on a dense grid here."""
    out = copy.deepcopy(result)
    K = np.array(out["gain"]["K"])
    omegas = np.concatenate([[0.0], np.logspace(-2, 3, 20000)])
    for i, v in enumerate(out["augmented"]["vertices"]):
        A = np.array(v["A"]) - np.array(v["B"]) @ K
        C = np.array(v["C"]) - np.array(v["D"]) @ K
        H, G = np.array(v["H"]), np.array(v["G"])
        s = [np.linalg.svd(C @ np.linalg.solve(1j * w * np.eye(6) - A, H) + G, compute_uv=False)[0]
             for w in omegas]
        k = int(np.argmax(s))
        check = next(c for c in out["certificate"]["checks"] if c["id"] == f"hinf.v{i + 1}")
        check["evidence"] = {"norm": s[k], "frequency": float(omegas[k])}
    return out


def test_labels_carry_units_and_survive_their_absence(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    assert _units.labels(result, "states", 2, "x") == ["phi", "phi_dot"]  # no plant.units at all
    result["plant"]["units"] = {"states": ["rad", None], "inputs": ["N m"]}
    assert _units.labels(result, "states", 2, "x") == ["phi (rad)", "phi_dot"]
    assert _units.labels(result, "inputs", 1, "u") == ["tau (N m)"]
    assert _units.labels(result, "disturbances", 0, "w") == []
    result["plant"]["units"] = None
    assert reports.render_html(result).startswith("<!DOCTYPE html>")


def test_sigma_grid_starts_at_dc_and_holds_the_exact_peak(mimo_result):
    result = _with_peak_evidence(mimo_result)
    fig = figures.sigma_plot(result)
    curves = [line for line in fig.axes[0].get_lines() if str(line.get_label()).startswith("vertex")]
    for i, line in enumerate(curves):
        omega, sigma = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        assert omega[0] == 0.0
        evidence = next(c["evidence"] for c in result["certificate"]["checks"]
                        if c["id"] == f"hinf.v{i + 1}")
        assert evidence["frequency"] in omega
        # the legend's peak is the dense-grid peak computed above (to the label's 4 digits)
        assert f"peak {evidence['norm']:.4g}" in line.get_label()
        assert sigma.max() == pytest.approx(evidence["norm"], rel=1e-9)
    figures.close(fig)


def test_min_gain_caption_names_no_gamma_line(mimo_result):
    result = copy.deepcopy(mimo_result)
    result["lmi"]["gamma"] = result["lmi"]["mu"] = None
    result["design"]["feedback"] = "state"  # no velocity floor either
    fig = figures.sigma_plot(result)
    assert not [line for line in fig.axes[0].get_lines() if "γ" in str(line.get_label())]
    assert "No γ line" in figures.sigma_caption(result)
    figures.close(fig)


def test_audit_mode_shows_the_certified_gamma(audit_result):
    result = copy.deepcopy(audit_result)
    result["certificate"]["checks"].append({
        "id": "lyapunov.hinf", "family": "lyapunov", "title": "bounded real lemma", "status": "pass",
        "passed": True, "margin": 1e-3, "tolerance": 1e-11, "evidence": {"gamma_certified": 0.1004}})
    assert "γ = 0.1004 certified for the given gain" in _content.header(result)["gamma_words"]
    assert "not applicable" not in _content.header(result)["gamma_words"]
    failed = copy.deepcopy(result)
    failed["certificate"]["checks"][-1]["status"] = "fail"
    assert "0.1004" not in _content.header(failed)["gamma_words"]  # only a passed check is a proof


def test_structural_floor_is_the_open_loop_dc_gain_and_the_closed_loop_meets_it(mimo_result):
    floor = reports.structural_floor(mimo_result)
    dc = []
    for v, av in zip(mimo_result["plant"]["vertices"], mimo_result["augmented"]["vertices"], strict=True):
        A, H, C, G = (np.array(v[k], dtype=float) for k in ("A", "H", "C", "G"))
        dc.append(np.linalg.svd(G - C @ np.linalg.inv(A) @ H, compute_uv=False)[0])
        # velocity feedback: the closed loop's DC gain equals the plant's (the integrator forces u = 0)
        K = np.array(mimo_result["gain"]["K"])
        A_cl = np.array(av["A"]) - np.array(av["B"]) @ K
        C_cl = np.array(av["C"]) - np.array(av["D"]) @ K
        closed = G - C_cl @ np.linalg.solve(A_cl, np.array(av["H"]))
        assert np.linalg.svd(closed, compute_uv=False)[0] == pytest.approx(dc[-1], rel=1e-8)
    assert floor == pytest.approx(max(dc), rel=1e-12)
    assert "structural floor γ ≥" in _content.header(mimo_result)["gamma_words"]
    position = copy.deepcopy(mimo_result)
    position["design"]["feedback"] = "position"
    assert reports.structural_floor(position) is None


def test_margins_are_read_relative_to_their_own_tolerance():
    checks = [{"id": "a", "family": "lmi", "margin": 1e-3, "tolerance": 1e-12},   # 1e9 x tol
              {"id": "b", "family": "lmi", "margin": 5.0, "tolerance": 1.0},      # 5 x tol: worst
              {"id": "c", "family": "consistency", "margin": 1e-12, "tolerance": 0.0}]
    rows = {r["family"]: r for r in _summary.family_margins(checks)}
    assert rows["lmi"]["id"] == "b" and rows["lmi"]["ratio"] == "5× tol"
    assert rows["consistency"]["ratio"] == "∞× tol"
    assert _summary.ratio_words(_summary.relative_margin({"margin": -2e-9, "tolerance": 1e-9})) \
        == "−2× tol"


def test_check_table_shows_ratio_and_raw_values_on_demand(pendulum_result):
    html = reports.render_html(pendulum_result)
    # poles-box.mass: margin -0.07, tolerance 1e-10 -> -7e8 x tol; raw values inside <details>
    assert "−7e8× tol" in html
    assert re.search(r"<details><summary>−7e8× tol</summary><div class=\"raw\">margin −7\.00e−2", html)


def test_default_initial_condition_response_is_the_matrix_exponential(pendulum_result):
    data = _responses.responses(pendulum_result)
    K2, S = pendulum_result["gain"]["K2"][0][0], 1.0
    x0 = np.array([1.0, 0.0, -K2 / S])  # d(0) = 1, z(0) = 0 -> u(0) = -K2 S^-1 d(0) (Eq. (28))
    for i, trajectory in enumerate(data["initial"]):
        A_cl = _closed_loop(pendulum_result, i)
        for k in (0, 57, 200, 400):
            expected = scipy.linalg.expm(A_cl * data["t"][k]) @ x0
            np.testing.assert_allclose(trajectory[:, k], expected, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(data["u_initial"][i][0], trajectory[2])  # u is the 3rd state
    assert data["step"] is None  # p = 0


def test_default_step_response_reaches_the_dc_gain(mimo_result):
    data = _responses.responses(mimo_result)
    for i, trajectory in enumerate(data["step"]):
        v = mimo_result["augmented"]["vertices"][i]
        A_cl, H = _closed_loop(mimo_result, i), np.array(v["H"], dtype=float)
        t = data["t"][-1]
        # x(t) = A^-1 (e^{At} - I) H for a unit step from rest
        expected = np.linalg.solve(A_cl, (scipy.linalg.expm(A_cl * t) - np.eye(6)) @ H[:, 0])
        np.testing.assert_allclose(trajectory[:, -1], expected, rtol=1e-6, atol=1e-10)
    found = reports.render_html(mimo_result)
    assert "Default initial-condition response" in found and "Default disturbance-step response" in found


def _suspension_like(parametric=True):
    """A one-coordinate lifted plant (1/M) with two vertices, vertex 1 at the heavier mass."""
    masses = (2.0, 1.0)  # vertex 0: 1/M = 0.5 (heavier), vertex 1: 1/M = 1.0
    vertices = []
    for M in masses:
        A = np.array([[0.0, 1.0], [-100.0 / M, -2.0 / M]])
        vertices.append({"A": A.tolist(), "B": [[0.0], [1.0 / M]], "H": [[-1.0], [2.0 / M]],
                         "C": [], "D": [], "G": []})
    plant = {"n": 2, "q": 1, "m": 1, "p": 1, "ny": 0, "vertices": vertices, "S": [[1.0]], "E": [[-1.0]],
             "names": {"states": ["z", "dz"], "inputs": ["F"], "disturbances": ["dzr"], "outputs": []}}
    if parametric:
        plant["parametric"] = {
            "parameters": {"M": {"min": 1.0, "max": 2.0}, "k": {"value": 100.0}},
            "coordinates": [{"name": "1/(M)", "kind": "lifted", "expression": "1/(M)",
                             "min": 0.5, "max": 1.0}],
            "vertex_coordinates": [{"1/(M)": 0.5}, {"1/(M)": 1.0}]}
    return {"plant": plant}


def test_run_names_number_vertices_from_one_by_their_plant_point():
    result = _suspension_like()
    # the simulator's "vertex 0" was the corner M = 1.0, which is vertex 2 of the plant section
    run = {"name": "road @ vertex 0", "plant_point": {"M": 1.0, "k": 100.0}}
    assert _plant_point.display_name(result, run) == "road @ vertex 2"
    run = {"name": "road @ vertex 1", "plant_point": {"M": 2.0, "k": 100.0}}
    assert _plant_point.display_name(result, run) == "road @ vertex 1"
    plain = _suspension_like(parametric=False)
    assert _plant_point.display_name(plain, {"name": "s @ vertex 0", "plant_point": {"vertex": 0}}) \
        == "s @ vertex 1"
    centre = {"name": "chirp @ box centre", "plant_point": {"M": 1.5, "k": 100.0}}
    assert _plant_point.display_name(result, centre) == "chirp @ box centre"


def test_plant_at_a_point_interpolates_the_lifted_coordinate():
    result = _suspension_like()
    plant = _plant_point.plant_at(result, {"M": 1.6, "k": 100.0})
    np.testing.assert_allclose(plant["A"], [[0.0, 1.0], [-100.0 / 1.6, -2.0 / 1.6]], rtol=1e-12)
    np.testing.assert_allclose(plant["H"], [[-1.0], [2.0 / 1.6]], rtol=1e-12)
    with pytest.raises(ValueError, match="unsupported"):
        _plant_point.evaluate("__import__('os')", {})


def test_open_loop_overlay_solves_the_plant_with_u_zero():
    result = _suspension_like()
    t = np.linspace(0.0, 3.0, 3001)
    road = 0.01 * np.sin(2.0 * np.pi * t)  # exogenous position omega; w = omega'
    run = {"name": "sine @ box centre", "plant_point": {"M": 1.5, "k": 100.0}, "plant_model": "linear",
           "t": t.tolist(), "x": [[0.0] * t.size, [0.0] * t.size], "u": [[0.0] * t.size], "w": None,
           "omega": [road.tolist()]}
    opened = sim_figures.open_loop(result, run)
    A = np.array([[0.0, 1.0], [-100.0 / 1.5, -2.0 / 1.5]])
    H = np.array([-1.0, 2.0 / 1.5])

    def rhs(time, x):
        return A @ x + H * 0.01 * 2.0 * np.pi * np.cos(2.0 * np.pi * time)

    solved = scipy.integrate.solve_ivp(rhs, (0.0, 3.0), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(opened, solved.y, atol=2e-5 * np.abs(solved.y).max())


def test_envelope_bounds_the_trace_and_dense_means_sustained():
    t = np.linspace(0.0, 25.0, 10001)
    chirp = np.sin(2.0 * np.pi * (1.0 + 0.18 * t) * t)
    middle, lower, upper = sim_figures.envelope(t, chirp)
    assert middle.size <= 101 and np.all(lower <= upper)
    assert lower.min() == chirp.min() and upper.max() == chirp.max()
    assert sim_figures.is_dense(chirp)
    ringing = np.exp(-3.0 * (t % 2.5)) * np.sin(2.0 * np.pi * 8.0 * t)  # decays between steps
    assert not sim_figures.is_dense(ringing)


def test_summary_states_the_worst_pole_of_each_vertex(pendulum_result):
    rows = _summary.pole_rows(pendulum_result)
    assert [r["vertex"] for r in rows] == ["vertex 1", "vertex 2"]
    for i, row in enumerate(rows):
        slowest = np.linalg.eigvals(_closed_loop(pendulum_result, i)).real.max()
        assert f"slowest Re s = {slowest:.4g}".replace("-", "−") in row["text"]
        assert row["inside"] == ("inside" if slowest < -2.0 else "OUTSIDE")
    html = reports.render_html(pendulum_result)
    assert "In short" in html and "Worst closed-loop pole per vertex" in html


def _pdf_text(pdf: bytes) -> str:
    return "\n".join(page.extract_text() for page in pypdf.PdfReader(io.BytesIO(pdf)).pages)


def test_pdf_simulation_metrics_are_a_table(pendulum_result, monkeypatch):
    result = copy.deepcopy(pendulum_result)
    result["simulations"] = [{"name": "square-road-0.02m @ vertex 2", "metrics": {
        "peak_u": [22.58], "u_max": [39.2], "peak_u_within_limit": True,
        "settling_time_s": [0.41, 0.385], "overshoot": [0.5576]}}]
    text = _pdf_text(reports.render_pdf(result))
    assert "vertexpeak" not in text.replace(" ", "")
    assert "phi: 0.41" in text and "phi_dot: 0.385" in text and "phi: 0.5576" in text
    assert "margin / tol" in text


def test_vertex_titles_name_their_corner_in_the_parameter_too():
    from reports import _matrices

    result = _suspension_like()
    result["plant"].update({"S": [[1.0]], "E": [[-1.0]]})
    # the corners are the checker's (its scope.enclosure coordinates, vertices in its own order)
    coords = result["plant"]["parametric"]["coordinates"]
    result["certificate"] = {"checks": [
        {"id": "scope.enclosure", "status": "pass", "evidence": {"coordinates": coords}},
        {"id": "consistency.scope-vertices", "status": "pass", "evidence": {"same_order": True}}]}
    corners = [v["corner"] for v in _matrices.plant_section(result)["vertices"]]
    assert corners == ["1/(M) = 0.5 (M = 2)", "1/(M) = 1 (M = 1)"]
    # without the checker's word (or with the vertices in another order) no corner is claimed
    result["certificate"]["checks"][1]["evidence"]["same_order"] = False
    assert [v["corner"] for v in _matrices.plant_section(result)["vertices"]] == ["", ""]


def test_default_responses_of_an_unstable_loop_stay_finite(pendulum_result):
    result = copy.deepcopy(pendulum_result)
    result["gain"]["K"] = [[-10.0, -10.0, 1.0]]  # positive feedback: a closed-loop pole near +18.5
    assert max(np.linalg.eigvals(_closed_loop(result, 0)).real) > 0
    data = _responses.responses(result)
    assert all(np.all(np.isfinite(x)) for x in data["initial"])
    assert reports.render_html(result).startswith("<!DOCTYPE html>")
