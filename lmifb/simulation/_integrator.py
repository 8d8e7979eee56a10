r"""Closed-loop right-hand sides and the piecewise integrator behind :func:`lmifb.simulation.simulate`.

Equation numbers refer to the paper cited in README.md.

Two loops are integrated for every run:

* the *realized* loop: plant plus the controller ``xi' = Ac xi + Bc y_m``, ``u = Cc xi + Dc y_m`` that
  only measures positions (Eqs. (31)-(34)) or only velocities (Fig. 5), and
* the *design* loop: the augmented plant with full-state gain ``K`` -- position ``u' = -K [x; u]``
  (Eqs. (18)-(21)), velocity ``u = -K [x; z]``, ``z' = -u`` (Eqs. (37)-(41)), state ``u = -K x`` (Eq. (5)).

Position-type disturbances. When the disturbance is the exogenous position ``omega`` (the road height
``z_r`` of Eq. (62), ``w = omega'``), a square road would make ``w`` a train of impulses. With the shifted
state :math:`\tilde x = x - H_s \omega` (constant :math:`H_s`) the impulses cancel:

.. math::

    \dot{\tilde x} = A x + B u + H w - H_s \dot\omega = A \tilde x + B u + A H \omega
    \quad (H_s = H),

and for a nonlinear model :math:`\dot x = f(x, u) + H_s w` likewise :math:`\dot{\tilde x} = f(\tilde x +
H_s\omega, u)`. Only :math:`\omega` (bounded, piecewise smooth) is needed; :math:`x = \tilde x + H_s\omega`
jumps with the road, as the physical relative positions and damper-driven velocities do. A velocity
controller measures ``w`` through ``Bc_w`` (``Dc_w`` must vanish); its state is shifted the same way,
:math:`\tilde\xi = \xi - B_{c,w}\omega`, so :math:`\dot{\tilde\xi} = A_c \xi + B_{c,v} v`. When the
disturbance is given as ``w`` itself, nothing is shifted and ``omega = integral of w`` is an extra state.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import ODEintWarning, odeint

from lmifb.errors import SolverError
from lmifb.spec import Feedback

RTOL = 1e-9
ATOL = 1e-12
METHOD = "LSODA"
_MAX_STEPS = 10**7      # steps per segment; solve_ivp has no cap, odeint's default is 500

Vector = np.ndarray
SignalFn = Callable[[object], np.ndarray]


@dataclass(frozen=True)
class PlantModel:
    """Plant at one parameter point: ``x' = rhs(x, u, w)`` and the shift matrix ``H_s`` (n x p)."""

    n: int
    q: int
    m: int
    p: int
    rhs: Callable[[Vector, Vector, Vector], Vector]
    shift: np.ndarray
    linear: bool


@dataclass(frozen=True)
class ControllerData:
    """Realized controller (contract ``controller``) plus the design gain ``K`` and the plant's ``S, E``."""

    kind: Feedback
    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    K: np.ndarray
    S: np.ndarray
    E: np.ndarray
    measured_disturbances: int

    @property
    def nc(self) -> int:
        """Number of controller states."""
        return self.Ac.shape[0]

    @property
    def q(self) -> int:
        """Number of positions."""
        return self.S.shape[0]

    def design_states(self) -> int:
        """Extra states of the design loop: ``u`` (position) or ``z`` (velocity), none for state."""
        return 0 if self.kind is Feedback.STATE else self.K.shape[0]


@dataclass(frozen=True)
class Segment:
    """A time interval without jumps: the disturbance restricted to it (``constant``: its value when
    the disturbance is constant on the interval, which lets a linear loop be propagated exactly)."""

    a: float
    b: float
    signal: SignalFn
    constant: np.ndarray | None = None
    waveform: tuple[np.ndarray, Callable[[float], float]] | None = None   # Signal.waveform


@dataclass(frozen=True)
class LoopSetup:
    """What the right-hand sides share: plant, controller, disturbance mode and actuator limit."""

    plant: PlantModel
    ctrl: ControllerData
    position_mode: bool
    u_max: np.ndarray | None

    def omega_w(self, t, y: np.ndarray, signal: SignalFn) -> tuple[np.ndarray, np.ndarray]:
        """``(omega, w)`` at ``t`` (scalar or array) for a loop whose last ``p`` states hold ``omega``."""
        p = self.plant.p
        if self.position_mode:
            omega = signal(t)
            return omega, np.zeros_like(omega)
        return y[y.shape[0] - p:], signal(t)

    def clip(self, u: np.ndarray) -> np.ndarray:
        """Actuator saturation (identity without limits)."""
        if self.u_max is None:
            return u
        limit = self.u_max if u.ndim == 1 else self.u_max[:, None]
        return np.clip(u, -limit, limit)

    def extra(self) -> int:
        """Number of ``omega`` states appended to every loop (``p`` when ``w`` is given, else 0)."""
        return 0 if self.position_mode else self.plant.p


def measurements(setup: LoopSetup, x: np.ndarray, omega: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The measurement vector ``y_m`` of the contract: position ``[d; omega]``, velocity ``[v; w]``,
    state ``x`` (works on one sample or on columns of samples)."""
    ctrl, q = setup.ctrl, setup.ctrl.q
    if ctrl.kind is Feedback.STATE:
        return x
    extra = ctrl.measured_disturbances
    if ctrl.kind is Feedback.POSITION:
        return np.concatenate([x[:q], omega[:extra]], axis=0)
    return np.concatenate([x[q:], w[:extra]], axis=0)


def controller_shift(setup: LoopSetup) -> np.ndarray:
    """``Bc_w`` (nc x p) when a velocity controller sees a position-type disturbance, else zeros."""
    ctrl = setup.ctrl
    shift = np.zeros((ctrl.nc, setup.plant.p))
    if setup.position_mode and ctrl.kind is Feedback.VELOCITY and ctrl.measured_disturbances:
        shift[:, : ctrl.measured_disturbances] = ctrl.Bc[:, ctrl.q:]
    return shift


def realized_rhs(setup: LoopSetup) -> Callable[[float, np.ndarray, SignalFn], np.ndarray]:
    """Right-hand side of ``[x~; xi~; omega?]`` for the realized controller (module docstring)."""
    plant, ctrl = setup.plant, setup.ctrl
    n, nc, xi_shift = plant.n, ctrl.nc, controller_shift(setup)

    def rhs(t: float, y: np.ndarray, signal: SignalFn) -> np.ndarray:
        omega, w = setup.omega_w(t, y, signal)
        x = y[:n] + plant.shift @ omega
        xi = y[n:n + nc] + xi_shift @ omega
        y_m = measurements(setup, x, omega, w)
        u = setup.clip(ctrl.Cc @ xi + ctrl.Dc @ y_m)
        parts = [plant.rhs(x, u, w), ctrl.Ac @ xi + ctrl.Bc @ y_m]
        return np.concatenate(parts + ([w] if setup.extra() else []))

    return rhs


def design_input(ctrl: ControllerData, x: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Commanded input of the design loop: position ``u = c``; velocity ``u = -K [x; z]``, Eq. (39);
    state ``u = -K x``, Eq. (5)."""
    if ctrl.kind is Feedback.POSITION:
        return c
    if ctrl.kind is Feedback.VELOCITY:
        return -ctrl.K @ np.concatenate([x, c], axis=0)
    return -ctrl.K @ x


def design_rhs(setup: LoopSetup) -> Callable[[float, np.ndarray, SignalFn], np.ndarray]:
    """Right-hand side of ``[x~; c; omega?]`` with ``c = u`` (Eq. (18)) or ``c = z`` (Eq. (37))."""
    plant, ctrl = setup.plant, setup.ctrl
    n, nd = plant.n, ctrl.design_states()

    def rhs(t: float, y: np.ndarray, signal: SignalFn) -> np.ndarray:
        omega, w = setup.omega_w(t, y, signal)
        x = y[:n] + plant.shift @ omega
        c = y[n:n + nd]
        u = design_input(ctrl, x, c)
        if ctrl.kind is Feedback.POSITION:
            c_dot = -ctrl.K @ np.concatenate([x, c])  # Eq. (18)
        else:
            c_dot = -u if ctrl.kind is Feedback.VELOCITY else c  # z' = -u (Fig. 4)
        parts = [plant.rhs(x, setup.clip(u), w), c_dot]
        return np.concatenate(parts + ([w] if setup.extra() else []))

    return rhs


def open_loop_rhs(setup: LoopSetup) -> Callable[[float, np.ndarray, SignalFn], np.ndarray]:
    """Right-hand side of ``[x~; omega?]`` with ``u = 0`` (before the controller is switched on)."""
    plant = setup.plant
    zero_u = np.zeros(plant.m)

    def rhs(t: float, y: np.ndarray, signal: SignalFn) -> np.ndarray:
        omega, w = setup.omega_w(t, y, signal)
        x = y[: plant.n] + plant.shift @ omega
        return np.concatenate([plant.rhs(x, zero_u, w)] + ([w] if setup.extra() else []))

    return rhs


def linear_form(rhs, dim: int, p: int) -> tuple[np.ndarray, np.ndarray]:
    """``(F, G)`` with ``rhs(t, y, s) = F y + G s(t)`` for a loop that is affine in its state and in
    the disturbance (linear plant, no saturation): the right-hand side itself, probed at unit vectors,
    so the loop equations are written once (above) and only evaluated here."""
    def constant(value: np.ndarray) -> SignalFn:
        return lambda t: value

    zero_y, zero_s = np.zeros(dim), np.zeros(p)
    base = rhs(0.0, zero_y, constant(zero_s))
    F = np.column_stack([rhs(0.0, e, constant(zero_s)) - base for e in np.eye(dim)]) if dim else np.zeros((0, 0))
    G = np.column_stack([rhs(0.0, zero_y, constant(e)) - base for e in np.eye(p)]) if p else np.zeros((dim, 0))
    return F.reshape(dim, dim), G.reshape(dim, p)


def _propagate_constant(F: np.ndarray, g: np.ndarray, y: np.ndarray, a: float, times: np.ndarray
                        ) -> np.ndarray:
    """Exact samples of ``y' = F y + g`` (``g`` constant) from ``y(a)`` at increasing ``times``:
    ``[y(t+h); 1] = expm([[F, g], [0, 0]] h) [y(t); 1]``, one matrix exponential per distinct step
    (a uniform grid has one, up to rounding of its times, merged at 1e-15 of the span)."""
    from scipy.linalg import expm

    dim = y.size
    Z = np.zeros((dim + 1, dim + 1))
    Z[:dim, :dim], Z[:dim, dim] = F, g
    steps = np.diff(np.concatenate([[a], times]))
    span = max(float(times[-1] - a), 1e-300) if times.size else 1.0
    keys = np.round(steps / span * 1e15)
    maps = {key: expm(Z * steps[np.argmax(keys == key)]) for key in np.unique(keys)}
    out, state = np.empty((dim, times.size)), np.append(y, 1.0)
    for j, key in enumerate(keys):
        state = maps[key] @ state
        out[:, j] = state[:dim]
    return out


def _odeint_samples(rhs, linear, y: np.ndarray, seg: Segment, times: np.ndarray):
    """``odeint`` on one segment from ``times[0] = seg.a``: ``(samples (T x dim), info)``."""
    if linear is not None:
        F, G = linear
        if seg.waveform is not None:        # G s(t) = (G amplitude) wave(t)
            g, wave = G @ seg.waveform[0], seg.waveform[1]

            def fun(t: float, state: np.ndarray) -> np.ndarray:
                return F @ state + g * wave(t)
        else:
            signal = seg.signal

            def fun(t: float, state: np.ndarray) -> np.ndarray:
                return F @ state + G @ signal(t)

        return odeint(fun, y, times, Dfun=lambda t, state: F, tfirst=True, rtol=RTOL, atol=ATOL,
                      mxstep=_MAX_STEPS, full_output=True)
    return odeint(lambda t, state, s=seg.signal: rhs(t, state, s), y, times, tfirst=True,
                  rtol=RTOL, atol=ATOL, mxstep=_MAX_STEPS, full_output=True)


def _segment_samples(rhs, linear, y: np.ndarray, seg: Segment, t_eval: np.ndarray) -> np.ndarray:
    """``y`` at ``t_eval`` (the last one is ``seg.b``) on one segment: exactly for a linear loop and a
    constant disturbance, else by LSODA (with the Jacobian ``F`` for a linear loop).

    LSODA runs through ``odeint``: ODEPACK's own driver integrates the whole segment and interpolates
    at ``t_eval`` with its Nordsieck history, calling back only for the right-hand side (``solve_ivp``'s
    LSODA is the same code driven one step at a time from Python, several times the cost)."""
    if linear is not None and seg.constant is not None:
        F, G = linear
        return _propagate_constant(F, G @ seg.constant, y, seg.a, t_eval)
    times = np.concatenate([[seg.a], t_eval])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # a failure is raised below with ODEPACK's message; its warning would only repeat it
        warnings.simplefilter("ignore", ODEintWarning)
        out, info = _odeint_samples(rhs, linear, y, seg, times)
    if info["message"] != "Integration successful." or not np.all(np.isfinite(out)):
        raise SolverError(f"ODE integration failed on [{seg.a:g}, {seg.b:g}] s: {info['message']}",
                          status="ode-failed")
    return out[1:].T


def integrate(rhs, y0: np.ndarray, segments: list[Segment], grid: np.ndarray,
              include_end: bool, linear: tuple[np.ndarray, np.ndarray] | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate segment by segment (jumps fall on boundaries), sampling at the ``grid`` points.

    A grid point on a boundary belongs to the later segment (right limit); the end point of the last
    segment is sampled only if ``include_end``. ``linear``: the loop's :func:`linear_form`, when it is
    affine. Returns ``(samples (dim x T), segment index per sample, final state)``.
    """
    y, blocks, owners = np.asarray(y0, dtype=float), [], []
    for k, seg in enumerate(segments):
        last = include_end and k == len(segments) - 1
        inside = (grid >= seg.a) & ((grid <= seg.b) if last else (grid < seg.b))
        points = grid[inside]
        t_eval = points if points.size and points[-1] >= seg.b else np.append(points, seg.b)
        samples = _segment_samples(rhs, linear, y, seg, t_eval)
        y = samples[:, -1]
        blocks.append(samples[:, : points.size])
        owners.append(np.full(points.size, k))
    dim = np.asarray(y0).size
    samples = np.hstack(blocks) if blocks else np.zeros((dim, 0))
    return samples, np.concatenate(owners) if owners else np.zeros(0, int), y


def signal_samples(segments: list[Segment], owners: np.ndarray, times: np.ndarray, p: int) -> np.ndarray:
    """The disturbance at sampled times, each taken on the segment that owns the sample (p x T)."""
    out = np.zeros((p, times.size))
    for k, seg in enumerate(segments):
        mask = owners == k
        if mask.any():
            out[:, mask] = seg.signal(times[mask])
    return out
