"""Figures: pole map and sigma plot, checked against independent numpy computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reports import figures


def _vertex_markers(fig):
    ax = fig.axes[0]
    return [line for line in ax.get_lines() if str(line.get_label()).startswith("vertex")]


def test_pole_map_markers_are_the_closed_loop_eigenvalues(pendulum_result):
    fig = figures.pole_map(pendulum_result)
    K = np.array(pendulum_result["gain"]["K"])
    for line, vertex in zip(_vertex_markers(fig), pendulum_result["plant"]["vertices"], strict=True):
        A, B = np.array(vertex["A"]), np.array(vertex["B"])
        A_tp = np.block([[A, B], [np.zeros((1, 3))]])           # Eq. (19)
        B_tp = np.array([[0.0], [0.0], [1.0]])                   # Eq. (20)
        expected = np.sort_complex(np.linalg.eigvals(A_tp - B_tp @ K))
        shown = np.sort_complex(line.get_xdata() + 1j * line.get_ydata())
        np.testing.assert_allclose(shown, expected, rtol=1e-9)
    figures.close(fig)


def test_pole_map_cloud_interpolates_between_vertices(pendulum_result):
    fig = figures.pole_map(pendulum_result)
    cloud = next(line for line in fig.axes[0].get_lines()
                 if str(line.get_label()).startswith("polytope"))
    assert 400 <= len(cloud.get_xdata()) // 3 <= 600
    # midpoint of the simplex: b = mean of the two input gains
    A = np.array([[0, 1, 0], [-19.6, 0, (36.3636 + 44.4444) / 2], [0, 0, 0]])
    mid = np.linalg.eigvals(A - np.array([[0], [0], [1.0]]) @ np.array(pendulum_result["gain"]["K"]))
    points = cloud.get_xdata() + 1j * cloud.get_ydata()
    assert all(np.min(np.abs(points - s)) < 0.5 for s in mid)
    figures.close(fig)


@pytest.mark.parametrize("region", [
    {"alpha": 2.0, "radius": None, "theta_deg": None},
    {"alpha": None, "radius": 10.0, "theta_deg": None},
    {"alpha": 1.0, "radius": 10.0, "theta_deg": 30.0},
    {"alpha": None, "radius": None, "theta_deg": 60.0},
])
def test_region_polygon_lies_inside_the_region(region):
    polygon = np.array(figures.region_polygon(region, (-20.0, 5.0, -15.0, 15.0)))
    x, y = polygon[:, 0], polygon[:, 1]
    eps = 1e-9
    assert np.all(x <= -(region["alpha"] or 0.0) + eps)
    if region["radius"]:
        assert np.all(np.hypot(x, y) <= region["radius"] + eps)
    if region["theta_deg"]:
        assert np.all(np.abs(y) <= -x * math.tan(math.radians(region["theta_deg"])) + eps)
    assert len(polygon) >= 3


def test_no_sigma_plot_without_disturbance(pendulum_result):
    assert pendulum_result["plant"]["p"] == 0
    assert figures.sigma_plot(pendulum_result) is None
    fig = figures.pole_map(pendulum_result)
    assert figures.figure_to_png(fig, 60).startswith(b"\x89PNG")
    figures.close(fig)


def test_mimo_sigma_plot_matches_an_independent_frequency_response(mimo_result):
    fig = figures.sigma_plot(mimo_result)
    curves = [line for line in fig.axes[0].get_lines() if str(line.get_label()).startswith("vertex")]
    assert len(curves) == 4
    K = np.array(mimo_result["gain"]["K"])
    vertex = mimo_result["augmented"]["vertices"][2]
    A, B, H = (np.array(vertex[k]) for k in ("A", "B", "H"))
    C, D, G = (np.array(vertex[k]) for k in ("C", "D", "G"))
    omega, shown = curves[2].get_xdata(), curves[2].get_ydata()
    for k in range(0, len(omega), 37):
        T = (C - D @ K) @ np.linalg.inv(1j * omega[k] * np.eye(6) - (A - B @ K)) @ H + G
        assert shown[k] == pytest.approx(np.linalg.svd(T, compute_uv=False)[0], rel=1e-9)
    gamma_lines = [line for line in fig.axes[0].get_lines() if "γ" in str(line.get_label())]
    assert gamma_lines and gamma_lines[0].get_ydata()[0] == pytest.approx(0.1428)
    figures.close(fig)


def test_mimo_pole_map_and_svg(mimo_result):
    fig = figures.pole_map(mimo_result)
    assert len(_vertex_markers(fig)) == 4
    svg = figures.figure_to_svg(fig)
    figures.close(fig)
    assert svg.startswith("<svg") and "<!DOCTYPE" not in svg and "<script" not in svg
