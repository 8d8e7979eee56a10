"""Sample points of the simplex and of the physical parameter box: sampled *evidence*, never proof.

The proofs are the LMIs on the scope's polytope (:mod:`proofs_check.scope`); grids look for a
counterexample the proof may have missed (a bug, or a scope that does not hold). A failed sample makes
the verdict ``not-certified``; a passed grid never turns a verdict green on its own.

Both samplers always contain interior points and do not collapse as the dimension grows:

* :func:`simplex_grid` -- the centroid, the vertices, a lattice on the edges (at most a third of the
  budget) and Dirichlet(1) interior points (at least a third of the budget);
* :func:`box_samples` -- the centre, the corners (all of them up to a quarter of the budget, a random
  subset beyond), ``L`` points on each one-parameter line through the centre, and a scrambled Halton
  sequence filling the rest (at least half of the budget; :func:`scrambled_halton`).
"""

from __future__ import annotations

import itertools

import numpy as np


def simplex_grid(N: int, n_points: int, seed: int = 0) -> np.ndarray:
    """Points of the unit simplex in R^N (rows sum to 1): centroid, vertices, edges, interior."""
    eye = np.eye(N)
    if N == 1:
        return eye
    n_points = max(n_points, N + 2)
    rng = np.random.default_rng(seed)
    pairs = [(i, j) for i in range(N) for j in range(i + 1, N)]
    edge_budget = (n_points - N - 1) // 3 if N > 2 else n_points - N - 1
    per_edge = edge_budget // len(pairs)
    if per_edge:
        t = np.linspace(0, 1, per_edge + 2)[1:-1, None]
        edges = [t * eye[i] + (1 - t) * eye[j] for i, j in pairs]
    else:   # fewer edge points than edges: random edges, midpoints
        chosen = rng.choice(len(pairs), size=max(edge_budget, 0), replace=False)
        edges = [0.5 * (eye[pairs[k][0]] + eye[pairs[k][1]])[None, :] for k in chosen]
    points = np.vstack([np.full((1, N), 1.0 / N), eye, *edges]) if edges else \
        np.vstack([np.full((1, N), 1.0 / N), eye])
    interior = max(n_points - len(points), (n_points + 2) // 3) if N > 2 else 0
    if interior:
        points = np.vstack([points, rng.dirichlet(np.ones(N), interior)])
    return points


def box_samples(bounds: dict[str, tuple[float, float]], budget: int, line_points: int = 7,
                seed: int = 0) -> dict[str, np.ndarray]:
    """Points of the box ``{name: (lo, hi)}`` (fixed names have lo == hi): ``{name: values}``."""
    names = [k for k, (lo, hi) in bounds.items() if hi > lo]
    phi = len(names)
    lo = np.array([bounds[k][0] for k in names])
    hi = np.array([bounds[k][1] for k in names])
    unit = [np.full((1, phi), 0.5)]
    if phi:
        unit.append(_corners(phi, max(budget // 4, 2), seed))
        t = np.linspace(0, 1, line_points + 2)[1:-1]
        for k in range(phi):
            line = np.full((line_points, phi), 0.5)
            line[:, k] = t
            unit.append(line)
        unit.append(scrambled_halton(phi, max(budget - sum(len(u) for u in unit), budget // 2), seed))
    pts = np.vstack(unit) if phi else np.zeros((1, 0))
    values = {name: lo[i] + (hi[i] - lo[i]) * pts[:, i] for i, name in enumerate(names)}
    for name, (a, _) in bounds.items():
        if name not in values:
            values[name] = np.full(len(pts), a)
    return values


def _corners(phi: int, cap: int, seed: int) -> np.ndarray:
    if 2 ** phi <= cap:
        return np.array(list(itertools.product((0.0, 1.0), repeat=phi)))
    rng = np.random.default_rng(seed + 1)
    return rng.integers(0, 2, size=(cap, phi)).astype(float)


def _primes(k: int) -> list[int]:
    """The first ``k`` primes."""
    out: list[int] = []
    p = 2
    while len(out) < k:
        if all(p % q for q in out if q * q <= p):
            out.append(p)
        p += 1
    return out


def scrambled_halton(phi: int, count: int, seed: int = 0) -> np.ndarray:
    r"""``count`` points of the unit cube :math:`[0, 1)^\phi`: the Halton sequence (coordinate ``d`` is
    the radical inverse of the index in the ``d``-th prime base ``b``) with positional digit scrambling
    (Matousek, "On the L2-discrepancy for anchored boxes", J. Complexity 14 (1998)): digit ``j`` of
    coordinate ``d`` goes through its own random permutation of ``{0, ..., b - 1}``, for as many digits
    as a double resolves. A permutation of each digit keeps the sequence's stratification: the first
    ``b^k`` points have exactly one coordinate ``d`` in each interval ``[i / b^k, (i + 1) / b^k)``;
    the random permutations break the correlation of the plain sequence's large bases.

    Indices start at 1 (index 0 is the all-zero digit string, the same point for every dimension).
    Deterministic for a given ``seed``; numpy only (``scipy.stats.qmc`` costs ~0.35 s to import)."""
    rng = np.random.default_rng(seed)
    idx = np.arange(1, count + 1)
    out = np.empty((count, phi))
    for d, b in enumerate(_primes(phi)):
        digits = int(np.ceil(53 / np.log2(b)))
        perms = np.argsort(rng.random((digits, b)), axis=1)     # one permutation per digit position
        x, rest, scale = np.zeros(count), idx.copy(), 1.0 / b
        for j in range(digits):
            x += perms[j][rest % b] * scale
            rest //= b
            scale /= b
        out[:, d] = np.minimum(x, np.nextafter(1.0, 0.0))
    return out


__all__ = ["box_samples", "scrambled_halton", "simplex_grid"]
