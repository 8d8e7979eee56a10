"""Closed-loop matrices, polytope samples and frequency responses for the report's figures.

This is *rendering*, not verification: the certificate written by ``proofs_check`` is the only
evidence the report states as proved. Equation numbers refer to the paper in ``../shared/paper/``.

At vertex ``i`` the design closed loop is (Eq. (6))

.. math::

    A_{cl} = A_{aug,i} - B_{aug,i} K, \\quad H_{cl} = H_{aug,i}, \\quad
    C_{cl} = C_{aug,i} - D_{aug,i} K, \\quad G_{cl} = G_i,

and on the polytope, :math:`A_{cl}(\\beta) = \\sum_i \\beta_i A_{cl,i}` with :math:`\\beta` on the unit
simplex (Eq. (4)), because the vertex data enter affinely and ``K`` is fixed.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _matrix(rows: Any, n_rows: int, n_cols: int) -> np.ndarray:
    """A float array of shape ``(n_rows, n_cols)`` from a nested list (empty lists allowed)."""
    if n_rows == 0 or n_cols == 0:
        return np.zeros((n_rows, n_cols))
    return np.asarray(rows, dtype=float).reshape(n_rows, n_cols)


def closed_loops(result: dict[str, Any]) -> list[dict[str, np.ndarray]]:
    """The design closed loop ``(A, H, C, G)`` at every vertex of ``augmented.vertices``.

    Parameters
    ----------
    result : dict
        A results document (``docs/results-format.md``).

    Returns
    -------
    list of dict
        One ``{"A", "H", "C", "G"}`` dict of arrays per vertex, in vertex order.
    """
    plant, aug = result["plant"], result["augmented"]
    n_aug, m = int(aug["n"]), int(plant["m"])
    p, ny = int(plant["p"]), int(plant["ny"])
    K = _matrix(result["gain"]["K"], m, n_aug)
    loops = []
    for vertex in aug["vertices"]:
        A = _matrix(vertex["A"], n_aug, n_aug)
        B = _matrix(vertex["B"], n_aug, m)
        C = _matrix(vertex.get("C", []), ny, n_aug)
        D = _matrix(vertex.get("D", []), ny, m)
        loops.append({"A": A - B @ K, "H": _matrix(vertex.get("H", []), n_aug, p),
                      "C": C - D @ K, "G": _matrix(vertex.get("G", []), ny, p)})
    return loops


def simplex_samples(n_vertices: int, count: int = 500, seed: int = 0) -> np.ndarray:
    """About ``count`` points of the unit simplex (rows sum to one), including its vertices.

    Two vertices are gridded evenly; more are sampled from a flat Dirichlet distribution with a
    fixed seed so that the figure is reproducible.
    """
    if n_vertices <= 1:
        return np.ones((1, max(n_vertices, 1)))
    if n_vertices == 2:
        t = np.linspace(0.0, 1.0, count)
        return np.column_stack([1.0 - t, t])
    rng = np.random.default_rng(seed)
    inner = rng.dirichlet(np.ones(n_vertices), size=max(count - n_vertices, 1))
    return np.vstack([np.eye(n_vertices), inner])


def polytope_eigenvalues(loops: list[dict[str, np.ndarray]], count: int = 500) -> np.ndarray:
    """Eigenvalues of :math:`A_{cl}(\\beta)` over a sample of the simplex (flattened, complex)."""
    stack = np.stack([loop["A"] for loop in loops])
    if stack.shape[1] == 0:
        return np.zeros(0, dtype=complex)
    betas = simplex_samples(len(loops), count)
    mixed = np.einsum("sk,kij->sij", betas, stack)
    return np.linalg.eigvals(mixed).ravel()


def vertex_eigenvalues(loops: list[dict[str, np.ndarray]]) -> list[np.ndarray]:
    """Eigenvalues of :math:`A_{cl,i}` for every vertex ``i``."""
    return [np.linalg.eigvals(loop["A"]) if loop["A"].size else np.zeros(0) for loop in loops]


def frequency_grid(loops: list[dict[str, np.ndarray]], points: int = 400) -> np.ndarray:
    """Log-spaced frequencies (rad/s) one decade around the closed-loop eigenvalue magnitudes."""
    mags = np.concatenate([np.abs(e) for e in vertex_eigenvalues(loops)] + [np.zeros(0)])
    mags = mags[mags > 1e-9]
    low, high = (mags.min(), mags.max()) if mags.size else (1.0, 1.0)
    return np.logspace(np.floor(np.log10(low)) - 1, np.ceil(np.log10(high)) + 1, points)


def sigma_max(loop: dict[str, np.ndarray], omega: np.ndarray) -> np.ndarray:
    """Largest singular value of :math:`C (j\\omega I - A)^{-1} H + G` at each frequency.

    Parameters
    ----------
    loop : dict
        ``{"A", "H", "C", "G"}`` arrays of one closed loop.
    omega : ndarray
        Frequencies in rad/s.

    Returns
    -------
    ndarray
        ``sigma_max`` per frequency (``inf`` where ``j omega`` is an eigenvalue).
    """
    A, H, C, G = loop["A"], loop["H"], loop["C"], loop["G"]
    n = A.shape[0]
    pencil = 1j * omega[:, None, None] * np.eye(n) - A
    with np.errstate(all="ignore"):
        try:
            response = C @ np.linalg.solve(pencil, np.broadcast_to(H, (omega.size, *H.shape)))
        except np.linalg.LinAlgError:
            return np.full(omega.size, np.inf)
    return np.linalg.norm(response + G, ord=2, axis=(1, 2))
