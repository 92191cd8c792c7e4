"""Newmark average-acceleration integration: modal (loop and exact IIR form) and full space.

Contract: pure functions over arrays, zero initial conditions (the trunk starts at rest),
γ = 1/2, β = 1/4 (unconditionally stable, second order, no numerical damping).

- :func:`modal_newmark_loop` steps decoupled unit-mass modes q'' + 2ζω q' + ω² q = p(t)
  explicitly; it is the reference for the filter form.
- :func:`modal_newmark_filter` runs the same recursion exactly as a linear IIR filter. For
  a linear SDOF, average-acceleration Newmark is the trapezoidal rule on (u, v), i.e. the
  bilinear (Tustin) map s = (2/h)(z−1)/(z+1) of 1/(s² + 2ζωs + ω²), so
  a0 u[n] + a1 u[n−1] + a2 u[n−2] = p[n] + 2p[n−1] + p[n−2] for n ≥ 2, with u[0] = 0 and
  u[1] from one Newmark step; ``scipy.signal.lfilter`` runs it in compiled code.
- :func:`full_space_newmark` integrates M ü + C u̇ + K u = f(t) with sparse matrices, one
  sparse LU factorisation and one solve per step.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.signal import lfilter


def modal_newmark_loop(omega_rad_s, damping_ratio, modal_load, dt_s):
    """Explicit Newmark loop. ``modal_load`` (..., n_modes, n_t) → displacements, same shape."""
    omega = np.asarray(omega_rad_s, float)[:, None]
    c = 2.0 * np.asarray(damping_ratio, float)[:, None] * omega
    k = omega**2
    p = np.asarray(modal_load, float)
    h = dt_s
    k_eff = k + 2.0 * c / h + 4.0 / h**2
    u = np.zeros(p.shape[:-1] + (1,))
    v = np.zeros_like(u)
    a = p[..., :1].copy()  # at rest: a0 = p0 / m
    out = np.zeros_like(p)
    for n in range(1, p.shape[-1]):
        rhs = p[..., n:n + 1] + (4.0 / h**2) * u + (4.0 / h) * v + a + c * ((2.0 / h) * u + v)
        u_new = rhs / k_eff
        v_new = (2.0 / h) * (u_new - u) - v
        a = (4.0 / h**2) * (u_new - u) - (4.0 / h) * v - a
        u, v = u_new, v_new
        out[..., n:n + 1] = u
    return out


def bilinear_mode_filter(omega_rad_s: float, damping_ratio: float, dt_s: float):
    """Numerator and denominator of one mode's Newmark recursion, normalised to a[0] = 1."""
    h, w, z = dt_s, omega_rad_s, damping_ratio
    a = np.array([4 / h**2 + 4 * z * w / h + w**2, -8 / h**2 + 2 * w**2, 4 / h**2 - 4 * z * w / h + w**2])
    return np.array([1.0, 2.0, 1.0]) / a[0], a / a[0]


def modal_newmark_filter(omega_rad_s, damping_ratio, load, dt_s, participation=None):
    """Modal Newmark as IIR filters.

    ``load`` (..., n_t) is a common time history; mode j sees ``participation[j] * load``
    (default 1). Returns modal displacements (..., n_modes, n_t), equal to
    :func:`modal_newmark_loop` to round-off.
    """
    omega = np.asarray(omega_rad_s, float)
    zeta = np.broadcast_to(np.asarray(damping_ratio, float), omega.shape)
    weight = np.ones_like(omega) if participation is None else np.asarray(participation, float)
    f = np.asarray(load, float)
    h = dt_s
    out = np.zeros(f.shape[:-1] + (len(omega), f.shape[-1]))
    if f.shape[-1] < 2:
        return out
    for j, (w, z) in enumerate(zip(omega, zeta)):
        b, a = bilinear_mode_filter(w, z, h)
        # u[1] from one Newmark step from rest with a0 = p0.
        k_eff = w**2 + 4 * z * w / h + 4 / h**2
        u1 = (f[..., 1] + f[..., 0]) / k_eff
        # Direct-form-II-transposed state that continues the recursion from (u1, u0 = 0).
        zi = np.stack([b[1] * f[..., 1] + b[2] * f[..., 0] - a[1] * u1, b[2] * f[..., 1] - a[2] * u1], axis=-1)
        u, _ = lfilter(b, a, f[..., 2:], axis=-1, zi=zi)
        out[..., j, 1] = u1
        out[..., j, 2:] = u
        out[..., j, :] *= weight[j]
    return out


def full_space_newmark(stiffness, damping, mass, load_dof: int, force_N, dt_s):
    """Full-space Newmark with a force history on one DOF; returns (n_t, n_dof) displacements.

    ``stiffness``, ``damping`` and ``mass`` are sparse (n_dof, n_dof); the structure starts at
    rest, so the initial acceleration solves M a0 = f0.
    """
    K, C, M = (sp.csc_matrix(x) for x in (stiffness, damping, mass))
    h = dt_s
    force = np.asarray(force_N, float)
    n_dof = K.shape[0]
    lu = spla.splu((K + (2.0 / h) * C + (4.0 / h**2) * M).tocsc())
    load = np.zeros(n_dof)
    load[load_dof] = force[0]
    u = np.zeros(n_dof)
    v = np.zeros(n_dof)
    a = spla.spsolve(M.tocsc(), load)
    out = np.zeros((len(force), n_dof))
    for n in range(1, len(force)):
        load[load_dof] = force[n]
        rhs = load + M @ ((4.0 / h**2) * u + (4.0 / h) * v + a) + C @ ((2.0 / h) * u + v)
        u_new = lu.solve(rhs)
        v_new = (2.0 / h) * (u_new - u) - v
        a = (4.0 / h**2) * (u_new - u) - (4.0 / h) * v - a
        u, v = u_new, v_new
        out[n] = u
    return out
