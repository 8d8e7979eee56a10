"""``lmifb sweep`` re-uses one compiled LMI problem per worker for region sweeps: the same verdicts and
gamma (within the solver's tolerance) as a plain ``synthesize`` per point; a failed re-solve falls back."""

from __future__ import annotations

import json

import pytest
from _cli_helpers import EXAMPLES

import proofs_check
from lmifb import synthesize
from lmifb.cli import _sweep, _sweep_reuse
from lmifb.design_file import load_design

SUSPENSION = EXAMPLES / "quanser_suspension_position.json"
PENDULUM = EXAMPLES / "pendulum_position.json"
# a fresh synthesize centres its answer within 1 % of the optimum of mu = gamma^2 (gamma within 0.5 %);
# the re-use keeps the optimum itself, solved in the reference point's coordinates: it may be lower by
# that much, or higher by the solver's accuracy in those coordinates (measured: up to 0.2 %)
GAMMA_RTOL = 5e-3


def _fresh(design: dict, point: dict) -> tuple[str, float | None]:
    """Verdict and gamma of the point through the public API: synthesize, then proofs_check."""
    doc = _sweep.scaled_design(design, point)
    result = synthesize(load_design(doc)).to_json()
    verdict = proofs_check.verify(json.loads(json.dumps(result)), design=doc).verdict
    return getattr(verdict, "value", verdict), (result.get("lmi") or {}).get("gamma")


def test_reference_points_group_by_everything_but_the_region():
    points = _sweep.sweep_points({"alpha": [1.0, 2.0, 3.0], "feedback": ["position", "velocity"]})
    refs = _sweep_reuse.reference_points(points)
    assert refs == [{"alpha": 2.0, "feedback": "position"}, {"alpha": 2.0, "feedback": "velocity"}] * 3
    assert _sweep_reuse.reference_points([{"alpha": 1.0, "feedback": "state"}]) == [None]


def test_an_alpha_sweep_on_one_problem_gives_the_verdicts_and_gamma_of_fresh_designs():
    design = json.loads(SUSPENSION.read_text())
    points = _sweep.sweep_points({"alpha": [4.0, 6.0, 8.0]})
    _sweep_reuse.clear()
    rows = _sweep.run_tasks(_sweep.sweep_tasks(design, points), _sweep.run_point, 1, None, lambda d, t: None)
    shared = [p for p in _sweep_reuse._CACHE.values() if p is not None]
    assert len(shared) == 1                       # one compiled problem served every point
    for row, point in zip(rows, points, strict=True):
        verdict, gamma = _fresh(design, point)
        assert row["outcome"] == verdict == "certified"
        assert row["gamma"] == pytest.approx(gamma, rel=GAMMA_RTOL)


def test_a_point_whose_re_solve_fails_is_designed_fresh(monkeypatch):
    design = json.loads(PENDULUM.read_text())
    point = {"alpha": 3.0}
    fresh_row = _sweep.run_point((0, design, point))      # no reference: the path without re-use

    def not_optimal(self, *args, **kwargs):
        raise _sweep_reuse.NotOptimal("solver_error: injected")

    _sweep_reuse.clear()
    (_, _, task), = _sweep.sweep_tasks(design, [{"alpha": 1.0}, point, {"alpha": 5.0}])[1:2]
    assert task["_reference"] == {"alpha": 3.0}
    assert _sweep_reuse.shared_problem(_sweep.scaled_design(design, task["_reference"])) is not None   # compiled, re-usable
    monkeypatch.setattr(_sweep_reuse.SweepProblem, "solve", not_optimal)
    assert _sweep.run_point((0, design, task)) == fresh_row
    _sweep_reuse.clear()
