"""Modal Newmark with nonlinear forces at T8, batched over trials.

Contract: :func:`modal_newmark_t8_nonlinear` integrates q'' + 2ζω q' + ω² q = φ_T8 (F − f_nl)
for unit-mass modes, where f_nl(u, v) is the sum of the effects' T8 forces at T8's
displacement u = φ_T8·q and velocity v. Average-acceleration Newmark makes the new q an
affine function of the new f_nl (and so is the quasi-static residual term), so each step reduces to one scalar equation in u per
trial, solved by Newton's method (vectorised over the batch). With no force (strength 0) it
equals the linear recursion to round-off.
"""

from __future__ import annotations

import numpy as np

_NEWTON_TOLERANCE_M = 1e-13
_NEWTON_MAX_ITERATIONS = 30


def modal_newmark_t8_nonlinear(omega_rad_s, damping_ratio, phi_t8, force_N, dt_s, t8_force,
                               residual_flexibility=0.0):
    """``force_N`` (B, n_t); ``t8_force(u, v) -> (f, df/du, df/dv)`` on (B,) arrays.

    T8's displacement is φ_T8·q plus ``residual_flexibility`` (m/N) times the net T8 force,
    the quasi-static share of the truncated modes. Returns modal displacements
    (B, n_modes, n_t) and the net T8 force F − f_nl (B, n_t).
    """
    omega = np.asarray(omega_rad_s, float)
    c = 2.0 * np.asarray(damping_ratio, float) * omega
    phi = np.asarray(phi_t8, float)
    force = np.atleast_2d(np.asarray(force_N, float))
    h = dt_s
    k_eff = omega**2 + 2.0 * c / h + 4.0 / h**2
    gain = np.sum(phi * phi / k_eff)  # T8 displacement per newton within one step
    n_batch, n_t = force.shape
    q = np.zeros((n_batch, len(omega)))
    v = np.zeros_like(q)
    f_nl, _, _ = t8_force(np.zeros(n_batch), np.zeros(n_batch))
    a = (force[:, 0] - f_nl)[:, None] * phi
    out = np.zeros((n_batch, len(omega), n_t))
    net = np.zeros((n_batch, n_t))
    net[:, 0] = force[:, 0] - f_nl
    gain = gain + residual_flexibility
    u_t8, v_t8 = np.zeros(n_batch), np.zeros(n_batch)
    for n in range(1, n_t):
        rhs = (4.0 / h**2) * q + (4.0 / h) * v + a + c * ((2.0 / h) * q + v)
        q_free = rhs / k_eff
        u_free = q_free @ phi
        u = u_free + gain * (force[:, n] - f_nl)  # start from the last step's force
        for _ in range(_NEWTON_MAX_ITERATIONS):
            vel = (2.0 / h) * (u - u_t8) - v_t8
            f_nl, df_du, df_dv = t8_force(u, vel)
            residual = u - u_free - gain * (force[:, n] - f_nl)
            step = residual / (1.0 + gain * (df_du + (2.0 / h) * df_dv))
            u = u - step
            if np.all(np.abs(step) < _NEWTON_TOLERANCE_M):
                break
        vel = (2.0 / h) * (u - u_t8) - v_t8
        f_nl, _, _ = t8_force(u, vel)
        net[:, n] = force[:, n] - f_nl
        q_new = q_free + net[:, n][:, None] * (phi / k_eff)
        v_new = (2.0 / h) * (q_new - q) - v
        a = (4.0 / h**2) * (q_new - q) - (4.0 / h) * v - a
        q, v = q_new, v_new
        u_t8, v_t8 = u, vel
        out[:, :, n] = q
    return out, net
