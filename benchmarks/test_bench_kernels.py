"""Tasks 3-6: DPP re-solve, exact H-infinity norm vs AB13DD, gridded eigenvalues, exact LDL^T."""

from __future__ import annotations

import os

import kernels
import pytest
from conftest import save


def test_dpp_sweep(benchmark):
    save("dpp", "suspension", benchmark.pedantic(kernels.dpp_sweep, rounds=1, iterations=1))


def test_hinf_vs_ab13dd(benchmark):
    """``HINF_BASELINE_REV=<git revision>`` also times the checker of that revision (same run)."""
    save("hinf", "suite", benchmark.pedantic(
        kernels.hinf_cases, kwargs={"baseline_rev": os.environ.get("HINF_BASELINE_REV")}, rounds=1,
        iterations=1))


def test_hinf_certificate_cost(benchmark):
    """The H-infinity work of one certificate (4 vertices with their grid checks, 50 simplex points);
    ``HINF_BASELINE_REV`` as above."""
    save("hinf", "certificate", benchmark.pedantic(
        kernels.hinf_certificate_cost, kwargs={"baseline_rev": os.environ.get("HINF_BASELINE_REV")},
        rounds=1, iterations=1))


@pytest.mark.parametrize("n", [5, 20, 60])
def test_grid_eigs(benchmark, n):
    save("grid", str(n), benchmark.pedantic(kernels.grid_eigs, args=(n,), rounds=1, iterations=1))


@pytest.mark.parametrize("n", [5, 11, 21, 41])
def test_exact_ldl(benchmark, n):
    save("exact", str(n), benchmark.pedantic(kernels.exact_ldl, args=(n,), rounds=1, iterations=1))
