"""Shared hypothesis strategies of the lmifb test suite (pure numpy, no ``lmifb`` import).

Equation numbers refer to the paper in ``../shared/paper/`` ("Implementations of Full State Feedback
Robust Control Designs for Mechanical Systems Using Only Positions or Velocities Output Feedback").

Size caps (keep them: tests are budgeted on them)

* mechanical plants: ``q <= 6`` degrees of freedom (``n = 2q <= 12``), ``m <= 3`` inputs,
  ``p <= 2`` disturbances; eigenvalues of ``M`` in ``[0.1, 10]``, of ``K`` in ``[0.1, 100]``
  (``[0, 100]`` with one rigid-body mode), of the damping ``D`` in ``[0, 10]``; entries of
  ``F``, ``E_w`` in ``[-2, 2]``; ``S`` has singular values in ``[0.5, 2]``.
* polytopic plants: 1--3 interval parameters, ``delta`` in ``[0.05, 0.5]``, ``2**Phi`` vertices.
* gains: entries in ``[-10, 10]``; regions: ``alpha <= 5``, ``radius <= 100``.
* pairs for the theorem audit: ``n <= 8``, ``m <= 3``.
* expression trees (the affinity analysis): depth ``<= 3``, 1--4 interval parameters with
  ``min`` in ``[-1.5, 1]`` and width in ``[1e-3, 1.5]``, constants in ``[-2, 2]``; denominators are
  ``c + t**2`` or ``c + cos(t)`` and ``sqrt`` arguments ``c + t**2`` with ``c >= 0.5`` (``c > 1`` for the
  cosine), so they stay away from 0 by construction; integer exponents ``0..3``, ``exp`` of a leaf
  or of a ``sin``/``cos``.
* matrices of known spectrum (the eigenvalue enclosure): ``n <= 7``, integer entries ``< 2^53`` (exact
  in binary64); eigenvalues ``-m 2^e`` (``m`` in ``1..15``, ``e <= 24``: a spread up to ``2.5e8``),
  complex pairs ``a +- i b`` of the same magnitudes, clusters ``lam, lam - 1`` next to ``|lam| >= 2^10``;
  the similarity is unimodular with unit-triangular factors of entries in ``[-2, 2]``.

Matrices are drawn from a seeded ``numpy.random.Generator`` (the seed and the dimensions are
hypothesis draws), which keeps examples reproducible under the ``ci`` profile.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


def _spd(rng, q, lo, hi, zero_modes=0):
    """Random symmetric matrix with eigenvalues log-uniform in ``[lo, hi]`` (some set to 0)."""
    Q, _ = np.linalg.qr(rng.normal(size=(q, q)))
    eig = np.exp(rng.uniform(np.log(lo), np.log(hi), q))
    eig[:zero_modes] = 0.0
    return (Q * eig) @ Q.T


def _well_conditioned(rng, q):
    U, _ = np.linalg.qr(rng.normal(size=(q, q)))
    V, _ = np.linalg.qr(rng.normal(size=(q, q)))
    return (U * rng.uniform(0.5, 2.0, q)) @ V.T


def mechanical_state_space(M, Dmp, K, F, Ew, P=None, Gamma=None):
    """State space of :math:`M\\ddot q + D\\dot q + K d = F u + E_w w_f` in coordinates ``[d; v]``.

    ``d = q - Gamma r`` are positions relative to a moving base ``r`` with :math:`\\dot r = w`,
    ``v = P q'`` are velocity-like states; hence :math:`\\dot d = S v + E w` with ``S = P^{-1}``,
    ``E = -Gamma`` (the Quanser suspension: :math:`\\dot x_2 = x_4 - w`). The disturbance vector
    is ``w`` (base velocity) and the forces ``E_w w`` act in the same channels. Canonical
    coordinates are ``P = I``, ``Gamma = 0``: ``A = [[0, I], [-M^{-1}K, -M^{-1}D]]``.
    """
    q, p = M.shape[0], Ew.shape[1]
    P = np.eye(q) if P is None else P
    Gamma = np.zeros((q, p)) if Gamma is None else Gamma
    S = np.linalg.inv(P)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((q, q)), S], [-P @ Minv @ K, -P @ Minv @ Dmp @ S]])
    B = np.vstack([np.zeros((q, F.shape[1])), P @ Minv @ F])
    H = np.vstack([-Gamma, P @ Minv @ Ew])
    return {"A": A, "B": B, "H": H, "S": S, "E": -Gamma}


@st.composite
def mechanical_plants(draw, q_max=6, m_max=3, canonical=None, rigid=False):
    """A mechanical plant ``M q'' + D q' + K q = F u + E_w w`` as a dict.

    Keys: ``A, B, H, S, E, q, m, p`` and the physical ``M, Dmp, K, F, Ew`` (``Dmp`` is the
    damping matrix). ``canonical=None`` draws either coordinate choice; ``rigid=True`` gives
    ``K`` one zero eigenvalue (a rigid-body mode, so ``det A = 0``).
    """
    q = draw(st.integers(1, q_max))
    m = draw(st.integers(1, m_max))
    p = draw(st.integers(0, 2))
    is_canonical = draw(st.booleans()) if canonical is None else canonical
    rng = np.random.default_rng(draw(SEEDS))
    M = _spd(rng, q, 0.1, 10.0)
    K = _spd(rng, q, 0.1, 100.0, zero_modes=1 if rigid else 0)
    Dmp = _spd(rng, q, 1e-2, 10.0) * (rng.uniform() < 0.9)
    F = rng.uniform(-2, 2, (q, m))
    Ew = rng.uniform(-2, 2, (q, p))
    P = Gamma = None
    if not is_canonical:
        P = _well_conditioned(rng, q)
        Gamma = rng.uniform(-1, 1, (q, p)) * (rng.uniform() < 0.7)
    plant = mechanical_state_space(M, Dmp, K, F, Ew, P, Gamma)
    plant.update({"q": q, "m": m, "p": p, "M": M, "Dmp": Dmp, "K": K, "F": F, "Ew": Ew,
                  "canonical": is_canonical})
    return plant


@st.composite
def polytopic_plants(draw, q_max=4, m_max=2, n_params=(1, 3)):
    """A plant with ``Phi`` interval parameters scaling a mass or a spring element.

    Returns ``{"vertices": [plant dicts], "box": {name: (lo, hi)}, "parameters": [names],
    "q", "m", "p"}``; vertex order is the lexicographic product of ``(lo, hi)`` over
    ``parameters``, first parameter slowest (docs/results-format.md).
    """
    q = draw(st.integers(1, q_max))
    m = draw(st.integers(1, m_max))
    p = draw(st.integers(0, 2))
    phi = draw(st.integers(*n_params))
    rng = np.random.default_rng(draw(SEEDS))
    M0, K0 = _spd(rng, q, 0.1, 10.0), _spd(rng, q, 0.1, 100.0)
    Dmp, F, Ew = _spd(rng, q, 1e-2, 10.0), rng.uniform(-2, 2, (q, m)), rng.uniform(-2, 2, (q, p))
    elements = []
    for j in range(phi):
        kind = "mass" if rng.uniform() < 0.5 else "spring"
        g = rng.normal(size=q)
        elements.append((f"{kind}{j}", kind, np.outer(g, g) / (g @ g) * rng.uniform(0.5, 5)))
    delta = rng.uniform(0.05, 0.5, phi)
    box = {name: (1 - d, 1 + d) for (name, _, _), d in zip(elements, delta, strict=True)}
    vertices = []
    for corner in itertools.product(*[(lo, hi) for lo, hi in box.values()]):
        M, K = M0.copy(), K0.copy()
        for (_, kind, Pm), scale in zip(elements, corner, strict=True):
            if kind == "mass":
                M += scale * Pm
            else:
                K += scale * Pm
        vertices.append(mechanical_state_space(M, Dmp, K, F, Ew))
    return {"vertices": vertices, "box": box, "parameters": list(box), "q": q, "m": m, "p": p}


def gains(m, n_aug):
    """Random real gains ``m x n_aug`` with entries in ``[-10, 10]`` (not necessarily stabilizing)."""
    return st.builds(lambda seed: np.random.default_rng(seed).uniform(-10, 10, (m, n_aug)), SEEDS)


@st.composite
def regions(draw, feasible=True):
    """``{"alpha", "radius", "theta_deg"}`` of Eq. (13); ``feasible=False`` gives an empty region
    (``radius <= alpha``: no point has ``Re s < -alpha`` and ``|s| < radius``)."""
    alpha = draw(st.floats(0.0, 5.0))
    theta = draw(st.one_of(st.none(), st.floats(5.0, 85.0)))
    if feasible:
        radius = draw(st.one_of(st.none(), st.floats(alpha + 1.0, 100.0)))
    else:
        radius = draw(st.floats(0.01, 1.0)) * max(alpha, 0.01)
        alpha = max(alpha, 0.01)
    return {"alpha": alpha, "radius": radius, "theta_deg": theta}


def _pbh_relative(A, B):
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    smin = [np.linalg.svd(np.hstack([A - z * np.eye(n), B]), compute_uv=False)[-1] for z in lam]
    return min(smin) / np.linalg.norm(np.hstack([A, B]), 2)


@st.composite
def controllable_pairs(draw, n_max=8, m_max=3):
    """Gaussian pairs ``(A, B)`` with a comfortable PBH margin (``> 1e-3``, computed here)."""
    n = draw(st.integers(1, n_max))
    m = draw(st.integers(1, m_max))
    rng = np.random.default_rng(draw(SEEDS))
    A = rng.normal(size=(n, n)) * draw(st.sampled_from([0.1, 1.0, 10.0]))
    B = rng.normal(size=(n, m))
    assume(_pbh_relative(A, B) >= 1e-3)
    return A, B


def _adversarial(kind, rng):
    n = int(rng.integers(2, 7))
    e_last = np.eye(n)[:, [-1]]
    if kind == "nearly-uncontrollable":
        B = rng.normal(size=(n, 1))
        B[0] = 1e-8
        return np.diag(rng.uniform(-3.0, -0.1, n)), B
    if kind == "tiny":
        return 1e-6 * (np.eye(n, k=1) - np.eye(n)), e_last * 1e-6
    if kind == "huge":
        return 1e6 * (np.eye(n, k=1) - 0.5 * np.eye(n)), e_last * 1e6
    if kind == "repeated":
        return -np.eye(n) + np.eye(n, k=1), e_last + 0.1 * rng.normal(size=(n, 1))
    if kind == "integrators":
        return np.eye(n, k=1), e_last
    if kind == "companion":
        A = np.eye(n, k=1)
        A[-1] = -rng.uniform(0.5, 3.0, n)
        return A, e_last
    raise ValueError(f"unknown adversarial family {kind!r}")


ADVERSARIAL_FAMILIES = ("nearly-uncontrollable", "tiny", "huge", "repeated", "integrators",
                        "companion")


def adversarial_pairs():
    """Pairs ``(A, B)`` from :data:`ADVERSARIAL_FAMILIES` (``n <= 6``, ``m = 1``): nearly
    uncontrollable (``B`` entry ``1e-8``), tiny/huge scaling (``1e-6`` / ``1e6``), repeated
    eigenvalues (a Jordan block), integrator chains (``det A = 0``), companion forms. All are
    controllable in exact arithmetic."""
    return st.builds(lambda kind, seed: _adversarial(kind, np.random.default_rng(seed)),
                     st.sampled_from(ADVERSARIAL_FAMILIES), SEEDS)


_LEAF_CONSTANTS = st.sampled_from(["0.5", "1", "2", "3", "-1", "-2", "pi", "0.25"])


def _leaf(names):
    parameter = st.sampled_from(names)
    return st.one_of(parameter, parameter, _LEAF_CONSTANTS)     # parameters twice as likely


def _grow(names, depth):
    """Expression strings over ``names`` of depth ``<= depth`` (caps in the module docstring)."""
    if depth == 0:
        return _leaf(names)
    sub = _grow(names, depth - 1)
    c = st.sampled_from(["0.5", "1", "2"])
    leaf_or_trig = st.one_of(_leaf(names), st.builds("{0}({1})".format, st.sampled_from(["sin", "cos"]), sub))
    return st.one_of(
        _leaf(names),
        st.builds("({0} + {1})".format, sub, sub),
        st.builds("({0} - {1})".format, sub, sub),
        st.builds("({0} * {1})".format, sub, sub),
        st.builds("(-{0})".format, sub),
        st.builds("({0} / ({1} + ({2})**2))".format, sub, c, sub),
        st.builds("({0} / (1.5 + cos({1})))".format, sub, sub),
        st.builds("({0})**{1}".format, sub, st.sampled_from(["0", "1", "2", "3"])),
        st.builds("sqrt({0} + ({1})**2)".format, c, sub),
        st.builds("{0}({1})".format, st.sampled_from(["sin", "cos"]), sub),
        st.builds("exp({0})".format, leaf_or_trig),
    )


@st.composite
def parameter_boxes(draw, n_params=(1, 4)):
    """``{name: (lo, hi)}`` with ``lo`` in ``[-1.5, 1]`` and ``hi - lo`` in ``[1e-3, 1.5]``."""
    count = draw(st.integers(*n_params))
    box = {}
    for j in range(count):
        lo = draw(st.floats(-1.5, 1.0, allow_nan=False))
        box[f"p{j}"] = (lo, lo + draw(st.floats(1e-3, 1.5, allow_nan=False)))
    return box


def expression_trees(names, max_depth=3):
    """Random expression strings of the design-file grammar over ``names`` (see the size caps)."""
    return _grow(list(names), max_depth)


def _hazardous(names, depth):
    """Expression strings whose evaluation may fail: plain division (by zero), ``sqrt`` of negatives,
    ``exp`` overflow, huge and fractional exponents, constants near the float limits."""
    leaf = st.one_of(st.sampled_from(names), st.sampled_from(["0", "1", "-2", "0.5", "1e200", "1e-200", "pi"]))
    if depth == 0:
        return leaf
    sub = _hazardous(names, depth - 1)
    return st.one_of(
        leaf,
        st.builds("({0} + {1})".format, sub, sub),
        st.builds("({0} - {1})".format, sub, sub),
        st.builds("({0} * {1})".format, sub, sub),
        st.builds("({0} / {1})".format, sub, sub),
        st.builds("(-{0})".format, sub),
        st.builds("(+{0})".format, sub),
        st.builds("({0})**{1}".format, sub, st.one_of(st.sampled_from(["0.5", "2", "3", "-1", "65"]),
                                                      st.sampled_from(names))),
        st.builds("{0}({1})".format, st.sampled_from(["sqrt", "sin", "cos", "exp"]), sub),
    )


def hazardous_expression_trees(names, max_depth=3):
    """Random expression strings of the design-file grammar over ``names`` that may fail to evaluate
    (the caps of ``expression_trees``; the denominators, roots and exponents are not guarded)."""
    return _hazardous(list(names), max_depth)


def _unit_triangular_inverse(L):
    """Inverse of a unit lower-triangular integer matrix (Python ints; exact)."""
    n = len(L)
    X = [[int(i == j) for j in range(n)] for i in range(n)]
    for i in range(n):
        for j in range(i):
            X[i] = [x - L[i][j] * y for x, y in zip(X[i], X[j], strict=True)]
    return X


def _int_matmul(X, Y):
    return [[sum(a * b for a, b in zip(row, col, strict=True)) for col in zip(*Y, strict=True)]
            for row in X]


@st.composite
def known_spectrum_matrices(draw, n_max=7, log2_spread_max=24, clusters=True, entry_max=2):
    """``(A, eigenvalues, separated)``: an integer matrix ``A = S B S^{-1}`` (exact in binary64) with
    ``S = L U`` unimodular and ``B`` block diagonal (``-m 2^e`` and ``[[a, b], [-b, a]]`` blocks), its
    exact eigenvalues, and whether they are pairwise apart by at least a tenth of their magnitude."""
    n = draw(st.integers(2, n_max))
    rng = np.random.default_rng(draw(SEEDS))
    spread = draw(st.integers(0, log2_spread_max))
    size = draw(st.integers(1, entry_max))
    blocks, eigs = [], []
    while sum(len(b) for b in blocks) < n:
        magnitude = int(rng.integers(1, 16)) << int(rng.integers(0, spread + 1))
        kind = draw(st.sampled_from(["real", "pair", "cluster"] if clusters else ["real", "pair"]))
        room = n - sum(len(b) for b in blocks)
        if kind == "pair" and room >= 2:
            b = int(rng.integers(1, 16)) << int(rng.integers(0, spread + 1))
            blocks.append([[-magnitude, b], [-b, -magnitude]])
            eigs += [complex(-magnitude, b), complex(-magnitude, -b)]
        elif kind == "cluster" and room >= 2:
            lam = -(magnitude << 10)
            blocks += [[[lam]], [[lam - 1]]]
            eigs += [complex(lam), complex(lam - 1)]
        else:
            blocks.append([[-magnitude]])
            eigs.append(complex(-magnitude))
    B = [[0] * n for _ in range(n)]
    at = 0
    for block in blocks:
        for i, row in enumerate(block):
            B[at + i][at:at + len(row)] = row
        at += len(block)
    L = [[int(rng.integers(-size, size + 1)) if j < i else int(i == j) for j in range(n)] for i in range(n)]
    U = [[int(rng.integers(-size, size + 1)) if j < i else int(i == j) for j in range(n)] for i in range(n)]
    S = _int_matmul(L, [list(r) for r in zip(*U, strict=True)])          # L U^T, both unit-triangular
    S_inv = _int_matmul([list(r) for r in zip(*_unit_triangular_inverse(U), strict=True)],
                        _unit_triangular_inverse(L))
    A = _int_matmul(_int_matmul(S, B), S_inv)
    assume(all(abs(a) < 2**53 for row in A for a in row))
    eigs = np.array(eigs)
    gaps = np.where(np.eye(n, dtype=bool), np.inf, np.abs(eigs[:, None] - eigs[None, :]))
    separated = bool(np.all(gaps >= 0.1 * np.maximum(np.abs(eigs)[:, None], np.abs(eigs)[None, :])))
    return np.array(A, dtype=float), eigs, separated
