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


def frequency_grid(loops: list[dict[str, np.ndarray]], points: int = 200,
                   extra: list[float] | tuple[float, ...] = ()) -> np.ndarray:
    """Frequencies (rad/s) for the σ plot: DC, then log-spaced around the eigenvalue magnitudes.

    The grid starts at ``ω = 0``, spans one decade below and above the closed-loop eigenvalue
    magnitudes (and below every frequency of ``extra``), and contains the damped frequencies
    ``|Im λ|`` of the eigenvalues (where lightly damped resonances peak) and every frequency of
    ``extra`` exactly (the certificate's peak frequencies), sorted and without duplicates.
    """
    eigs = np.concatenate([*vertex_eigenvalues(loops), np.zeros(0)])
    mags = np.abs(eigs)
    wanted = np.asarray([float(w) for w in extra if np.isfinite(w) and w > 0.0])
    positive = np.concatenate([mags[mags > 1e-9], wanted])
    low, high = (positive.min(), positive.max()) if positive.size else (1.0, 1.0)
    base = np.logspace(np.floor(np.log10(low)) - 1, np.ceil(np.log10(high)) + 1, points)
    resonances = np.abs(eigs.imag)
    resonances = resonances[(resonances > base[0]) & (resonances < base[-1])]
    return np.unique(np.concatenate([[0.0], base, resonances, wanted]))


def structural_floor(result: dict[str, Any]) -> float | None:
    """Lower bound on γ for velocity feedback: the largest open-loop DC gain over the vertices.

    With velocity feedback the integrator ``z' = -u`` forces ``u = 0`` at DC, so the closed loop's DC
    gain ``w -> y`` is the plant's, :math:`G_i - C_i A_i^{-1} H_i` (``A_i`` is invertible, Remark 3),
    and no gain can bring the H-infinity norm below :math:`\\max_i \\bar\\sigma(G_i - C_i A_i^{-1} H_i)`.

    Returns
    -------
    float or None
        None unless the design uses velocity feedback and has ``p > 0`` and ``ny > 0`` (or an ``A_i``
        is singular).
    """
    plant = result.get("plant") or {}
    kind = (result.get("design") or {}).get("feedback")
    n, p, ny = (int(plant.get(k, 0)) for k in ("n", "p", "ny"))
    if kind != "velocity" or p == 0 or ny == 0:
        return None
    worst = 0.0
    for vertex in plant.get("vertices") or []:
        A, H = _matrix(vertex["A"], n, n), _matrix(vertex["H"], n, p)
        C, G = _matrix(vertex["C"], ny, n), _matrix(vertex["G"], ny, p)
        try:
            dc = G - C @ np.linalg.solve(A, H)
        except np.linalg.LinAlgError:
            return None
        worst = max(worst, float(np.linalg.norm(dc, 2)))
    return worst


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
