"""Input limits ``|u_i(t)| <= u_max_i`` over a stated set: the invariant-ellipsoid LMIs.

Equation numbers refer to the paper cited in README.md; the argument is in ``docs/proofs.md``, section
"Input limits". With the common Lyapunov matrix ``X`` of Theorems 1-2 and ``V(x) = x^T X^-1 x`` on the
augmented state of the design loop (Eq. (6)), LMI (12) gives ``V' <= mu |w|^2`` and the region LMIs
``V' < 0``, so ``V(x(t)) <= V(x(0)) + mu W`` for every disturbance with ``||w||_2^2 <= W``. With
``W > 0`` the level is normalized to ``rho = rho_0 + mu W = 1``; then, linear in ``(X, M, mu)``:

.. math::

    V(c) \\le 1 - \\mu W \\ \\text{for every initial state } c:\\quad
    \\begin{bmatrix} 1 - \\mu W & c^T \\\\ c & X \\end{bmatrix} \\succeq 0
    \\ \\text{(corners of the box)},\\ \\text{or}\\
    \\begin{bmatrix} \\mathrm{diag}(\\tau) & E_b \\\\ E_b^T & X \\end{bmatrix} \\succeq 0,\\
    \\textstyle\\sum_j \\tau_j \\le 1 - \\mu W

(``E_b = diag(b) [I 0]``: the S-procedure with diagonal multipliers, a sufficient condition used when the
box has more than :data:`MAX_CORNERS` corners), and ``|u_i| <= u_max_i`` on ``{V <= 1}``:

.. math::

    \\text{position: } X_{n+i,\\,n+i} \\le u_{\\max,i}^2 \\ (u \\text{ is a state}), \\qquad
    \\text{velocity, state: } \\begin{bmatrix} u_{\\max,i}^2 & M_i \\\\ M_i^T & X \\end{bmatrix}
    \\succeq 0 \\ (u = -K x,\\ K X = M).

Without a disturbance (``W = 0``) the level stays free: with ``sigma = 1 / rho_0`` a variable, the corners
are ``[[sigma, sigma c^T], [sigma c, X]] >= 0`` (``c^T X^-1 c <= 1 / sigma``), the S-procedure
``[[diag(tau), sigma E_b], [sigma E_b^T, X]] >= 0``, ``sum tau <= sigma``, and the inputs
``F_i X F_i^T <= sigma u_max_i^2``: linear and homogeneous in ``(sigma, X, M)``, so the limits do not fix
the scale of ``X`` and cost nothing when they are not active (:func:`_levels`).

The initial augmented state is ``[x(0); 0]``: position feedback starts with ``u(0) = 0`` (controller
state ``z(0) = K2 S^-1 (d(0) - E omega(0))``, Eq. (33)), velocity feedback with ``z(0) = 0``
(``g(0) = -K1 d(0)``, Fig. 5). Every builder takes the data in the coordinates of the given ``X``
(the solver's scaled coordinates: :meth:`InputLimitSet.in_coordinates`) and works on cvxpy expressions.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..spec import DesignSpec, Feedback

MAX_CORNERS = 16        # up to 5 nonzero bounds: the exact corner LMIs; beyond, the S-procedure LMI
BACKOFF = 1e-3          # relative margin of every limit constraint (the checker then proves a strict bound)


@dataclass(frozen=True)
class InputLimitSet:
    """The input limits of a design with their set, in given coordinates ``x = T x_hat`` scaled by ``kappa``.

    ``rows`` is ``E_b T^-T / sqrt(kappa)`` (one row per nonzero bound ``b_j``: ``b_j e_j`` of the plant
    state, mapped), ``input_rows[i]`` is ``T[n+i, :]`` (position feedback: ``u_i = x[n+i]``).
    """

    u_max: tuple[float, ...]
    feedback: Feedback
    n: int
    rows: np.ndarray
    energy: float
    input_rows: np.ndarray
    kappa: float = 1.0
    mu_factor: float = 1.0          # mu = mu_factor * mu_hat

    def in_coordinates(self, T: np.ndarray, kappa: float, mu_factor: float) -> InputLimitSet:
        """The same limits for ``X = kappa T X_hat T^T``, ``M = kappa M_hat T^T``, ``mu = mu_factor mu_hat``."""
        rows = np.linalg.solve(T, self.rows.T).T / np.sqrt(kappa)       # E_b T^-T / sqrt(kappa)
        return InputLimitSet(self.u_max, self.feedback, self.n, rows, self.energy, T[self.n:, :],
                             kappa, mu_factor)


def input_limit_set(spec: DesignSpec) -> InputLimitSet | None:
    """The limits of ``spec`` in the original coordinates, or None when no set is stated (then
    ``u_max`` only drives the simulations and nothing about it is claimed)."""
    if spec.u_max is None or (spec.initial_state is None and spec.disturbance_energy is None):
        return None
    n, n_aug = spec.plant.n, spec.n_aug
    box = np.zeros(n) if spec.initial_state is None else np.asarray(spec.initial_state, dtype=float)
    rows = np.array([b * np.eye(n_aug)[j] for j, b in enumerate(box) if b > 0]).reshape(-1, n_aug)
    return InputLimitSet(tuple(spec.u_max), spec.feedback, n, rows, float(spec.disturbance_energy or 0.0),
                         np.eye(n_aug)[n:, :])


def _levels(limits: InputLimitSet, mu: Any, cp: Any) -> tuple[Any, Any, Any]:
    """``(s, level, input_level)``: the corners ``s c`` must satisfy ``V(s c) <= s level`` and the inputs
    ``F_i X F_i^T <= input_level u_max^2``. Without a disturbance the level is free: ``s = level =
    input_level = sigma = 1 / rho_0`` (``[[sigma, sigma c^T], [sigma c, X]] >= 0`` is ``c^T X^-1 c <=
    1 / sigma``, linear in ``(sigma, X)``), so the limits do not fix the scale of ``X``. With ``W > 0``,
    ``rho = rho_0 + mu W = 1``: ``s = 1``, ``level = 1 - mu W``, ``input_level = 1``."""
    if limits.energy == 0 or mu is None:
        sigma = cp.Variable(nonneg=True, name="sigma_limits")
        return sigma, sigma, sigma
    return 1.0, 1.0 - BACKOFF - limits.energy * limits.mu_factor * mu, 1.0


def _scalar(value: Any, cp: Any) -> Any:
    return np.array([[value]]) if isinstance(value, float) else cp.reshape(value, (1, 1), order="C")


def corner_blocks(c: np.ndarray, X: Any, s: Any, level: Any) -> list[list[Any]]:
    """``[[level, s c^T], [s c, X]] >= 0``: ``V(c) <= level / s^2`` (``1 / sigma`` or ``1 - mu W``)."""
    import cvxpy as cp

    return [[_scalar(level, cp), s * c[None, :]], [s * c[:, None], X]]


def box_blocks(limits: InputLimitSet, X: Any, s: Any, tau: Any) -> list[list[Any]]:
    """``[[diag(tau), s E_b], [s E_b^T, X]] >= 0``: ``s^2 V(x) <= sum tau`` on the whole box (S-procedure)."""
    import cvxpy as cp

    return [[cp.diag(tau), s * limits.rows], [s * limits.rows.T, X]]


def input_blocks(limits: InputLimitSet, i: int, X: Any, M: Any, input_level: Any) -> list[list[Any]]:
    """``[[input_level u_max_i^2 / kappa, M_i], [M_i^T, X]] >= 0`` (velocity, state feedback: ``u = -K x``)."""
    import cvxpy as cp

    a = np.sqrt(limits.kappa) / (limits.u_max[i] * (1.0 - BACKOFF))
    return [[_scalar(input_level, cp), a * M[i:i + 1, :]], [a * M[i:i + 1, :].T, X]]


def constraints(limits: InputLimitSet, X: Any, M: Any, mu: Any) -> list[Any]:
    """Every input-limit constraint for the cvxpy variables ``X, M, mu`` of the given coordinates."""
    import cvxpy as cp

    k = limits.rows.shape[0]
    if k == 0 and (limits.energy == 0 or mu is None):
        return []                                   # x(0) = 0 and w = 0: u = 0, nothing to constrain
    s, level, input_level = _levels(limits, mu, cp)
    out = []
    if k and 2 ** (k - 1) <= MAX_CORNERS:
        for signs in itertools.product((1.0, -1.0), repeat=k - 1):
            c = limits.rows.T @ np.array((1.0,) + signs)
            out.append(cp.bmat(corner_blocks(c, X, s, level)) >> 0)
    elif k:
        tau = cp.Variable(k, nonneg=True, name="tau_box")
        out += [cp.sum(tau) <= level, cp.bmat(box_blocks(limits, X, s, tau)) >> 0]
    else:
        out.append(level >= 0)
    for i in range(len(limits.u_max)):
        if limits.feedback is Feedback.POSITION:               # u_i is a state: X_{n+i,n+i} <= u_max^2
            r = limits.input_rows[i]
            a2 = limits.kappa / (limits.u_max[i] * (1.0 - BACKOFF)) ** 2
            out.append(a2 * (r @ X @ r) <= input_level)
        else:
            out.append(cp.bmat(input_blocks(limits, i, X, M, input_level)) >> 0)
    return out
