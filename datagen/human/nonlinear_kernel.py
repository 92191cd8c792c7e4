"""The modal Newmark with T8 forces of the library's closed-form effects, compiled.

Contract: :func:`t8_response(rows..., kinds, strengths, parameters, stiffness)` returns T8's
displacement (B, n_t) for B independent rows, each with its own modes (unit-mass modes
loaded by ``phi`` and read out by ``read`` and ``rate``, a residual flexibility) and a sum
of up to ``kinds.shape[1]`` effect terms. It is the recursion of
:func:`trunklab.datagen.human.nonlinear.modal_newmark_t8_nonlinear` (same predictor, same
safeguarded Newton iteration on T8's displacement, same tolerance), row by row in compiled
code instead of vectorised over rows in Python: a diagnosis refits many candidates with
finite-difference Jacobians, and the Python loop's cost is its per-step overhead.

The terms are the library's effects in closed form (codes :data:`SOFTENING` ...); an effect
says which it is with ``kernel_term`` (:mod:`trunklab.datagen.effects.human`). A test holds
every memoryless kind to the effect's own ``force_with_derivatives`` through the Python
recursion. Effects without a code (plug-ins) take the Python path.

Three kinds carry state from step to step (the Python path carries a stateful effect's own
state, :mod:`trunklab.datagen.effects.human`):

- :data:`RELAXATION` (parameter: time constant tau): a Maxwell branch from T8 to ground, a
  spring s k in series with a dashpot s k tau, whose force obeys f' + f / tau = s k u';
  trapezoidal in time like the rest, so f_n is affine in u_n with slope s k / (1 + h / 2 tau).
- :data:`DELAYED_FEEDBACK` (parameter: latency d): a restoring force s k u(t - d), T8's own
  past displacement the delay line, interpolated linearly between samples.
- :data:`DAHL` (parameter: presliding displacement z_c): Dahl's friction s w, the state w =
  z / z_c following dw/du = (1 - sign(du) w) / z_c, exact for a motion monotonic within the
  step: w_n = sgn + (w_{n-1} - sgn) exp(-|u_n - u_{n-1}| / z_c)
  (:class:`trunklab.datagen.effects.human.DahlFriction`, which a test holds this to).
"""

from __future__ import annotations

import numpy as np
from numba import njit

NONE, SOFTENING, STIFFENING, QUADRATIC_DAMPING, FRICTION, RELAXATION, DELAYED_FEEDBACK, DAHL = range(8)
_TOLERANCE_M = 1e-13
_MAX_ITERATIONS = 60


@njit(cache=True)
def _force(kinds, strengths, parameters, k, u, v, state, u_last, history, n, h):
    """(force, d/du, d/dv) of every term at step ``n``; ``state`` holds each stateful term's
    state at the last step (a relaxation's force, a Dahl loop's w), ``history`` T8's
    displacement so far."""
    f = 0.0
    d_du = 0.0
    d_dv = 0.0
    for j in range(kinds.size):
        kind, s, p = kinds[j], strengths[j], parameters[j]
        if kind == RELAXATION:
            slope = s * k / (1.0 + h / (2.0 * p))
            f += ((1.0 - h / (2.0 * p)) * state[j]) / (1.0 + h / (2.0 * p)) + slope * (u - u_last)
            d_du += slope
            continue
        if kind == DELAYED_FEEDBACK:
            # u(t - d) interpolated linearly between samples, so that the force is smooth in
            # the latency (a fit's finite differences see a slope, not a staircase).
            steps = p / h
            lag = int(np.floor(steps))
            w = steps - lag  # weight of the older sample
            newer = u if lag == 0 else (history[n - lag] if n - lag >= 0 else 0.0)
            older = history[n - lag - 1] if n - lag - 1 >= 0 else 0.0
            f += s * k * ((1.0 - w) * newer + w * older)
            if lag == 0:
                d_du += s * k * (1.0 - w)
            continue
        if kind == DAHL:
            du = u - u_last
            sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
            decay = np.exp(-abs(du) / p)
            f += s * (sgn + (state[j] - sgn) * decay)
            d_du += s * decay * (1.0 - sgn * state[j]) / p
            continue
        if kind == SOFTENING:
            denom = p * p + u * u
            f -= s * k * u**3 / denom
            d_du -= s * k * u * u * (3.0 * p * p + u * u) / denom**2
        elif kind == STIFFENING:
            f += s * k * u**3 / (p * p)
            d_du += 3.0 * s * k * u * u / (p * p)
        elif kind == QUADRATIC_DAMPING:
            f += s * v * abs(v)
            d_dv += 2.0 * s * abs(v)
        elif kind == FRICTION:
            t = np.tanh(v / p)
            f += s * t
            d_dv += s * (1.0 - t * t) / p
    return f, d_du, d_dv


@njit(cache=True)
def _commit(kinds, strengths, parameters, k, u, u_last, state, h):
    """Each stateful term's state at the converged step, for the next one (a relaxation's
    force, a Dahl loop's w)."""
    for j in range(kinds.size):
        if kinds[j] == RELAXATION:
            s, p = strengths[j], parameters[j]
            state[j] = (((1.0 - h / (2.0 * p)) * state[j]) + s * k * (u - u_last)) / (1.0 + h / (2.0 * p))
        elif kinds[j] == DAHL:
            du = u - u_last
            sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
            state[j] = sgn + (state[j] - sgn) * np.exp(-abs(du) / parameters[j])


@njit(cache=True)
def t8_response(omega, zeta, phi, read, rate, flexibility, force, dt, kinds, strengths, parameters,
                stiffness):
    """(B, n_t) T8 displacement; modes (B, m), ``flexibility`` and ``stiffness`` (B,),
    ``force`` (B, n_t), terms (B, n_terms)."""
    n_batch, n_t = force.shape
    n_modes = omega.shape[1]
    h = dt
    out = np.zeros((n_batch, n_t))
    for b in range(n_batch):
        c = 2.0 * zeta[b] * omega[b]
        k_eff = omega[b] ** 2 + 2.0 * c / h + 4.0 / h**2
        from_q = (4.0 / h**2 + 2.0 * c / h) / k_eff
        from_v = (4.0 / h + c) / k_eff
        from_a = 1.0 / k_eff
        load = phi[b] / k_eff
        gain = flexibility[b]
        for i in range(n_modes):
            gain += (read[b, i] + (2.0 / h) * rate[b, i]) * load[i]
        q = np.zeros(n_modes)
        v = np.zeros(n_modes)
        state = np.zeros(kinds.shape[1])
        f0, _, _ = _force(kinds[b], strengths[b], parameters[b], stiffness[b], 0.0, 0.0, state, 0.0,
                          out[b], 0, h)
        net = force[b, 0] - f0
        a = net * phi[b]
        out[b, 0] = flexibility[b] * net
        u_t8 = 0.0
        v_t8 = 0.0
        q_free = np.zeros(n_modes)
        for n in range(1, n_t):
            u_free = 0.0
            for i in range(n_modes):
                q_free[i] = q[i] * from_q[i] + v[i] * from_v[i] + a[i] * from_a[i]
                u_free += q_free[i] * read[b, i] + ((2.0 / h) * (q_free[i] - q[i]) - v[i]) * rate[b, i]
            f_ext = force[b, n]
            u = u_free + gain * net
            lower, upper = -np.inf, np.inf
            for _ in range(_MAX_ITERATIONS):
                vel = (2.0 / h) * (u - u_t8) - v_t8
                f, d_du, d_dv = _force(kinds[b], strengths[b], parameters[b], stiffness[b], u, vel, state,
                                       u_t8, out[b], n, h)
                residual = u - u_free - gain * (f_ext - f)
                if residual < 0.0:
                    lower = max(lower, u)
                elif residual > 0.0:
                    upper = min(upper, u)
                newton = u - residual / (1.0 + gain * (d_du + (2.0 / h) * d_dv))
                if np.isfinite(lower) and np.isfinite(upper) and (newton < lower or newton > upper):
                    newton = 0.5 * (lower + upper)
                step = newton - u
                u = newton
                if abs(step) < _TOLERANCE_M:
                    break
            net = (u - u_free) / gain
            _commit(kinds[b], strengths[b], parameters[b], stiffness[b], u, u_t8, state, h)
            for i in range(n_modes):
                q_new = q_free[i] + net * load[i]
                dq = q_new - q[i]
                a[i] = (4.0 / h**2) * dq - (4.0 / h) * v[i] - a[i]
                v[i] = (2.0 / h) * dq - v[i]
                q[i] = q_new
            v_t8 = (2.0 / h) * (u - u_t8) - v_t8
            u_t8 = u
            out[b, n] = u
    return out
