"""Modal Newmark with nonlinear forces at T8, batched over trials.

Contract: :func:`modal_newmark_t8_nonlinear` integrates q'' + 2ζω q' + ω² q = φ_T8 (F − f_nl)
for unit-mass modes, where f_nl(u, v) is the sum of the effects' T8 forces at T8's
displacement u = φ_T8·q and velocity v. Average-acceleration Newmark makes the new q an
affine function of the new f_nl (and so is the quasi-static residual term), so each step reduces to one scalar equation in u per
trial, solved by Newton's method (vectorised over the batch). With no force (strength 0) it
equals the linear recursion to round-off.

Forces with memory: ``advance(u, v)``, if given, is called once per step with T8's converged
displacement and velocity (B,), after the Newton iteration and before the next step's
first force evaluation, so that the forces' states move on by exactly one step; within a
step ``t8_force`` is evaluated at the state the last ``advance`` left (its derivatives are
those at that state). A caller that only has the effects' memoryless hook
(``HumanEffect.t8_force``, as ``HumanTrunk.simulate`` calls it) needs nothing more: each run
opens a :class:`SteppingScope`, in which a stateful effect reached through that hook finds
its state (one per effect instance and run, a row per batch row) and which the run
advances with the others after each step. Outside a run there is no scope, and the hook
refuses a stateful effect.
"""

from __future__ import annotations

import contextvars
from dataclasses import replace

import numpy as np

_NEWTON_TOLERANCE_M = 1e-13
_NEWTON_MAX_ITERATIONS = 60


class SteppingScope:
    """The states of the stateful effects that one Newmark run reaches through their
    memoryless hook: each effect instance's state, created at rest on its first call."""

    def __init__(self, dt_s: float):
        self.dt_s = float(dt_s)
        self._entries: dict[int, list] = {}  # id(effect) -> [effect, context, state]

    def state_of(self, effect, context, shape):
        """(context with the step, the effect's state at the end of the last step)."""
        entry = self._entries.get(id(effect))
        if entry is None:
            if getattr(context, "dt_s", None) is None:
                context = replace(context, dt_s=self.dt_s)
            state = np.asarray(effect.initial_state(effect.strength, tuple(shape), context), dtype=float)
            entry = self._entries[id(effect)] = [effect, context, state]  # holds the effect: its id stays its own
        return entry[1], entry[2]

    def advance(self, u, v) -> None:
        for entry in self._entries.values():
            effect, context, state = entry
            entry[2] = np.asarray(effect.advance(effect.strength, u, v, context, state), dtype=float)


_SCOPE: contextvars.ContextVar[SteppingScope | None] = contextvars.ContextVar("human_newmark_scope",
                                                                             default=None)


def stepping_scope() -> SteppingScope | None:
    """The scope of the Newmark run in progress, or None outside one."""
    return _SCOPE.get()


def modal_newmark_t8_nonlinear(omega_rad_s, damping_ratio, phi_t8, force_N, dt_s, t8_force,
                               residual_flexibility=0.0, output_shape=None, output_rate=None,
                               advance=None):
    """``force_N`` (B, n_t); ``t8_force(u, v) -> (f, df/du, df/dv)`` on (B,) arrays.

    The modes (``omega_rad_s``, ``damping_ratio``, ``phi_t8``) are (n_modes,), shared by the
    batch, or (B, n_modes), one set per row (a diagnosis batches parameter sets this way);
    ``residual_flexibility`` is a scalar or (B,). T8's displacement is φ_T8·q plus
    ``residual_flexibility`` (m/N) times the net T8 force, the quasi-static share of the
    truncated modes. Returns modal displacements (B, n_modes, n_t) and the net T8 force
    F − f_nl (B, n_t).

    ``output_shape`` (same shapes as ``phi_t8``; default ``phi_t8``) weighs the modes in T8's
    displacement where that differs from how the force loads them: a fitted linear
    approximation's modes are loaded with unit participation and read out with their
    residues, which may be negative (:mod:`trunklab.datagen.diagnosis.linear_approximation`).
    ``output_rate`` (same shapes) adds each mode's velocity to T8's displacement with that
    weight (a mode (a s + b) / (s^2 + 2 zeta omega s + omega^2): a complex residue, as
    non-proportional damping gives); the caller reads it back with :func:`modal_velocity`.
    ``advance(u, v)`` moves the forces' states on after each step (module docstring).
    """
    force = np.atleast_2d(np.asarray(force_N, float))
    n_batch, n_t = force.shape
    omega = np.asarray(omega_rad_s, float)
    n_modes = omega.shape[-1]
    omega = np.broadcast_to(omega, (n_batch, n_modes))
    c = 2.0 * np.broadcast_to(np.asarray(damping_ratio, float), (n_batch, n_modes)) * omega
    phi = np.broadcast_to(np.asarray(phi_t8, float), (n_batch, n_modes))
    read = phi if output_shape is None else np.broadcast_to(np.asarray(output_shape, float),
                                                            (n_batch, n_modes))
    h = dt_s
    k_eff = omega**2 + 2.0 * c / h + 4.0 / h**2
    # The Newmark predictor q_free = (m(4/h² q + 4/h v + a) + c(2/h q + v)) / k_eff, with its
    # coefficients folded once; the load enters as net·φ/k_eff.
    from_q, from_v, from_a = (4.0 / h**2 + 2.0 * c / h) / k_eff, (4.0 / h + c) / k_eff, 1.0 / k_eff
    load_shape = phi / k_eff
    # T8 displacement per newton of net force within one step: modal part plus residual.
    rate = None if output_rate is None else np.broadcast_to(np.asarray(output_rate, float),
                                                            (n_batch, n_modes))
    gain = np.sum(read * load_shape, axis=1) + np.asarray(residual_flexibility, float)
    if rate is not None:  # v_new = 2/h (q_new - q) - v, affine in the net force too
        gain = gain + (2.0 / h) * np.sum(rate * load_shape, axis=1)
    scope = SteppingScope(dt_s)
    token = _SCOPE.set(scope)
    try:
        return _run(force, n_batch, n_t, n_modes, h, phi, read, rate, from_q, from_v, from_a, load_shape,
                    gain, t8_force, advance, scope)
    finally:
        _SCOPE.reset(token)


def _run(force, n_batch, n_t, n_modes, h, phi, read, rate, from_q, from_v, from_a, load_shape, gain,
         t8_force, advance, scope):
    q = np.zeros((n_batch, n_modes))
    v = np.zeros_like(q)
    f_nl, _, _ = t8_force(np.zeros(n_batch), np.zeros(n_batch))
    net = np.zeros((n_t, n_batch))
    net[0] = force[:, 0] - f_nl
    a = net[0][:, None] * phi
    out = np.zeros((n_t, n_batch, n_modes))
    u_t8, v_t8 = np.zeros(n_batch), np.zeros(n_batch)
    two_over_h = 2.0 / h
    for n in range(1, n_t):
        q_free = q * from_q + v * from_v + a * from_a
        u_free = np.sum(q_free * read, axis=1)
        if rate is not None:
            u_free = u_free + np.sum(((2.0 / h) * (q_free - q) - v) * rate, axis=1)
        f_ext = force[:, n]
        u = u_free + gain * net[n - 1]  # start from the last step's net force
        # Safeguarded Newton: the residual is increasing in u for every physical effect, so
        # each evaluated point tightens a bracket, and a Newton step that leaves the bracket
        # (a steep friction law can make plain Newton cycle) is replaced by bisection.
        lower = np.full(n_batch, -np.inf)
        upper = np.full(n_batch, np.inf)
        for _ in range(_NEWTON_MAX_ITERATIONS):
            vel = two_over_h * (u - u_t8) - v_t8
            f_nl, df_du, df_dv = t8_force(u, vel)
            residual = u - u_free - gain * (f_ext - f_nl)
            lower = np.where(residual < 0.0, np.maximum(lower, u), lower)
            upper = np.where(residual > 0.0, np.minimum(upper, u), upper)
            newton = u - residual / (1.0 + gain * (df_du + two_over_h * df_dv))
            bracketed = np.isfinite(lower) & np.isfinite(upper)
            outside = bracketed & ((newton < lower) | (newton > upper))
            midpoint = 0.5 * (np.where(bracketed, lower, 0.0) + np.where(bracketed, upper, 0.0))
            u_next = np.where(outside, midpoint, newton)
            step = u_next - u
            u = u_next
            if np.max(np.abs(step)) < _NEWTON_TOLERANCE_M:
                break
        # The net force consistent with the converged T8 displacement.
        net[n] = (u - u_free) / gain
        q_new = q_free + net[n][:, None] * load_shape
        dq = q_new - q
        a = (4.0 / h**2) * dq - (4.0 / h) * v - a
        v = two_over_h * dq - v
        q = q_new
        u_t8, v_t8 = u, two_over_h * (u - u_t8) - v_t8
        if advance is not None:  # the forces' states move on to this step's solved motion
            advance(u_t8, v_t8)
        scope.advance(u_t8, v_t8)
        out[n] = q
    return np.moveaxis(out, 0, -1), net.T


def modal_velocity(modal_displacement: np.ndarray, dt_s: float) -> np.ndarray:
    """The Newmark (trapezoidal) modal velocities of modal displacements (..., n_t) from rest:
    v[n] = 2/h (q[n] - q[n-1]) - v[n-1], the recursion the integrators step."""
    from scipy.signal import lfilter

    q = np.asarray(modal_displacement, float)
    return lfilter([2.0 / dt_s, -2.0 / dt_s], [1.0, 1.0], q, axis=-1)
