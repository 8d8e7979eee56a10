"""Injected faults: the solver raises, is inaccurate, or returns 'optimal' with a corrupted X or M; a
solver that hangs past ``--timeout``; a bug inside lmifb. None of them may end certified or with a
traceback, and the output says why.

Equation numbers refer to the paper cited in README.md; the LMIs are (14)-(15) of Theorem 2 on the
pendulum, Eqs. (55)-(58).
"""

from __future__ import annotations

import time
from dataclasses import replace

import cvxpy
import numpy as np
import pytest
from _cli_helpers import EXAMPLES, FAST, run_cli

from lmifb import _problem, synthesis

PENDULUM = EXAMPLES / "pendulum_position.json"
REAL_SOLVE = _problem.LmiProblem.solve


def _patch_solve(monkeypatch, corrupt):
    def solve(self, region, solver="CLARABEL", timeout_s=None, backoff=0.01):
        return corrupt(REAL_SOLVE(self, region, solver, timeout_s, backoff))
    monkeypatch.setattr(_problem.LmiProblem, "solve", solve)


def _run(tmp_path, *extra):
    out = tmp_path / "out"
    res = run_cli([PENDULUM, "--out", out, *FAST, *extra])
    assert "Traceback" not in res.err
    return res, out


def _every_solver_raises(monkeypatch, message):
    """cvxpy's solvers and SDPA (called through sdpap by lmifb._sdpa, not through cvxpy) all raise."""
    def boom(*args, **kwargs):
        raise cvxpy.error.SolverError(message)
    monkeypatch.setattr(cvxpy.Problem, "solve", boom)
    monkeypatch.setattr(_problem, "solve_sdpa", boom)


def test_solver_raises_exits_3_and_says_why(tmp_path, monkeypatch):
    _every_solver_raises(monkeypatch, "injected: solver crashed")
    res, out = _run(tmp_path)
    assert res.code == 3
    assert "did not return a usable optimum" in res.err and "injected: solver crashed" in res.err
    assert not out.exists()


def test_solver_raises_json_mode(tmp_path, monkeypatch):
    _every_solver_raises(monkeypatch, "injected")
    res, _ = _run(tmp_path, "--json")
    payload = res.json()
    assert res.code == 3 and payload["verdict"] == "inconclusive" and "injected" in payload["error"]


def test_optimal_inaccurate_exits_3(tmp_path, monkeypatch):
    _patch_solve(monkeypatch, lambda raw: replace(raw, status="optimal_inaccurate"))
    res, out = _run(tmp_path)
    assert res.code == 3 and "optimal_inaccurate" in res.err and "not certified" in res.err
    assert not out.exists()


def _shift_x(raw):
    lam = np.linalg.eigvalsh(raw.X)[0]
    return replace(raw, X=raw.X - 1.5 * lam * np.eye(len(raw.X)))


def _negate_m(raw):
    return replace(raw, M=-raw.M)


def _perturb_m(raw):
    rng = np.random.default_rng(0)
    return replace(raw, M=raw.M + 50 * np.abs(raw.M).max() * rng.standard_normal(raw.M.shape))


CORRUPTIONS = {"X-shifted-by-minus-delta-I": (_shift_x, "X is not positive definite"),
               "M-negated": (_negate_m, "is violated"), "M-perturbed": (_perturb_m, "is violated")}


@pytest.mark.parametrize("kind", sorted(CORRUPTIONS))
def test_corrupted_optimal_is_caught_by_the_self_check(tmp_path, monkeypatch, kind):
    corrupt, needle = CORRUPTIONS[kind]
    _patch_solve(monkeypatch, corrupt)
    res, out = _run(tmp_path)
    assert res.code in (1, 3) and "CERTIFIED:" not in res.out
    assert needle in res.err and "solver returned 'optimal'" in res.err


@pytest.mark.parametrize("kind", sorted(CORRUPTIONS))
def test_corrupted_optimal_is_refuted_by_proofs_check_without_the_self_check(tmp_path, monkeypatch, kind):
    """Second line of defence: with lmifb's self-check disabled, the independent checker refuses."""
    corrupt, _ = CORRUPTIONS[kind]
    _patch_solve(monkeypatch, corrupt)
    monkeypatch.setattr(synthesis, "_self_check", lambda *args: -1.0)
    res, out = _run(tmp_path, "--json")
    payload = res.json()
    assert res.code in (1, 3) and payload["verdict"] in ("not-certified", "inconclusive")
    assert any(c.startswith(("lmi.", "poles")) for c in payload["failed"] + payload["inconclusive"])


def test_hanging_solver_is_stopped_by_timeout(tmp_path, monkeypatch):
    def hang(self, *args, **kwargs):
        time.sleep(30)
    monkeypatch.setattr(cvxpy.Problem, "solve", hang)
    res, out = _run(tmp_path, "--timeout", "0.3")
    assert res.code == 3 and "stopped after the --timeout of 0.3 s" in res.err
    assert not out.exists()


def test_timeout_is_not_swallowed_by_broad_except(tmp_path, monkeypatch):
    """The deadline fires inside code that catches ``Exception`` (as the infeasibility diagnosis does)."""
    def hang_then_swallow(self, *args, **kwargs):
        try:
            time.sleep(30)
        except Exception:  # noqa: BLE001 - the point of the test
            return None
    monkeypatch.setattr(cvxpy.Problem, "solve", hang_then_swallow)
    res, _ = _run(tmp_path, "--timeout", "0.3")
    assert res.code == 3 and "--timeout" in res.err


def test_internal_bug_is_exit_3_with_a_one_line_message(tmp_path, monkeypatch):
    import lmifb.cli._run

    def buggy(doc, design=None):
        raise KeyError("injected")
    monkeypatch.setattr(lmifb.cli._run, "certify", buggy)
    res, out = _run(tmp_path, "--json")
    assert res.code == 3 and "internal error" in res.err and "KeyError" in res.err
    assert res.json()["verdict"] == "inconclusive" and not out.exists()


def test_internal_bug_traceback_on_request(tmp_path, monkeypatch):
    import lmifb.cli._run

    monkeypatch.setattr(lmifb.cli._run, "certify", lambda doc, design=None: 1 / 0)
    monkeypatch.setenv("LMIFB_DEBUG", "1")
    res = run_cli([PENDULUM, "--out", tmp_path / "out", *FAST])
    assert res.code == 3 and "Traceback" in res.err and "ZeroDivisionError" in res.err
