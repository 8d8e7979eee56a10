"""Sample pairs ``(A, B)`` for the theorem audit of :mod:`proofs_check.theorems` (numpy only).

Equation and theorem numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full
State Feedback Robust Control Designs for Mechanical Systems Using Only Positions or Velocities
Output Feedback"). Size caps: ``n <= 8``, ``m <= 3``.
"""

from __future__ import annotations

import numpy as np


def default_samples(n_samples: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random pairs (n <= 8, m <= 3) and adversarial families, drawn with numpy only.

    Families, in turn: Gaussian pairs; damped spring--mass chains (canonical coordinates);
    the same scaled by 1e-3 and 1e3; rigid-body chains (det A = 0); integrator chains;
    repeated eigenvalues (Jordan blocks); nearly uncontrollable modes (B entry 1e-7).
    """
    rng = np.random.default_rng(seed)
    makers = (_gaussian, _chain, lambda r: _scaled(r, 1e-3), lambda r: _scaled(r, 1e3),
              lambda r: _chain(r, rigid=True), _integrators, _jordan, _nearly_uncontrollable)
    return [makers[k % len(makers)](rng) for k in range(n_samples)]


def _gaussian(rng):
    n, m = int(rng.integers(1, 9)), int(rng.integers(1, 4))
    return rng.normal(size=(n, n)), rng.normal(size=(n, m))


def _chain(rng, rigid=False):
    q, m = int(rng.integers(1, 5)), int(rng.integers(1, 3))
    k = rng.uniform(0.5, 20, q)
    Kmat = np.diag(k + np.append(k[1:], 0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    if rigid:
        Kmat[0, 0] -= k[0]
    masses = rng.uniform(0.5, 5, q)
    Dmat = rng.uniform(0, 0.2) * Kmat
    A = np.block([[np.zeros((q, q)), np.eye(q)], [-Kmat / masses[:, None], -Dmat / masses[:, None]]])
    F = rng.normal(size=(q, m))
    return A, np.vstack([np.zeros((q, m)), F / masses[:, None]])


def _scaled(rng, factor):
    A, B = _chain(rng)
    return factor * A, B


def _integrators(rng):
    n = int(rng.integers(1, 7))
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    return np.eye(n, k=1), B


def _jordan(rng):
    n = int(rng.integers(2, 6))
    A = rng.uniform(-2, 2) * np.eye(n) + np.eye(n, k=1)
    B = rng.normal(size=(n, int(rng.integers(1, 3))))
    return A, B


def _nearly_uncontrollable(rng):
    n = int(rng.integers(2, 6))
    A = np.diag(rng.uniform(-3, -0.1, n))
    B = rng.normal(size=(n, 1))
    B[0, 0] = 1e-7
    return A, B
