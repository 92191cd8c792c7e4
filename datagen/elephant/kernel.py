"""Compiled batched accelerations and Verlet steps for the rod dynamics.

Contract: ``BatchKernel(system, batch)`` holds the rods' parameters as contiguous
(rod, batch) arrays and one output buffer; ``kernel(x, v, active)`` returns node
accelerations (N, 3, B) for positions and velocities laid out (node, xyz, batch) and active
tensions (R, B), equal to round-off to :func:`trunklab.datagen.elephant.rods.accelerations` (the
readable reference, which the tests compare it with). The returned array is the kernel's
own buffer, overwritten by the next call. ``kernel.advance(x, v, acc, active, n, dt)``
takes n kick-drift-kick steps under one control in one compiled loop (the per-step Python
overhead was about 60 us, as much as the forces of ten reaches).

Why compiled: a rod's force is about twenty flops, and the array version made a dozen
passes over (rod, xyz, batch) temporaries for them; compiled loops per rod over the batch
(contiguous, so they vectorise) do the same arithmetic in two passes. Each batch member is
computed on its own, in a fixed order, so a row's result never depends on the rest of
its batch. The operations and their order per rod are those of the array version:
d = x_j - x_i, l = sqrt((dx^2 + dy^2) + dz^2), T = k (l - L0) [+ c (d . dv) / l] + T_act,
and the force (T / l) d onto node i, its negative onto node j.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from trunklab.datagen.elephant.hydrostatics import pressure_forces
from trunklab.datagen.elephant.rods import RodSystem


@njit(cache=True, nogil=True, error_model="numpy")
def _rod_forces(rod_i, rod_j, k, c, rest, damped, x, v, active, out, dx, dy, dz, scale):
    """Sum every rod's end forces into ``out`` (N, 3, B), which is zeroed first;
    dx, dy, dz and scale are (B,) work buffers."""
    out[:] = 0.0
    n_batch = x.shape[2]
    # Per rod, two loops over the batch: one reads positions and velocities only, one
    # writes the end forces only. A single loop that did both did not vectorise (its
    # loads and stores could alias); this split is about 1.6x faster at batch 40.
    for r in range(rod_i.shape[0]):
        i, j = rod_i[r], rod_j[r]
        xi0, xi1, xi2, xj0, xj1, xj2 = x[i, 0], x[i, 1], x[i, 2], x[j, 0], x[j, 1], x[j, 2]
        vi0, vi1, vi2, vj0, vj1, vj2 = v[i, 0], v[i, 1], v[i, 2], v[j, 0], v[j, 1], v[j, 2]
        k_r, c_r, active_r, rest_r = k[r], c[r], active[r], rest[r]
        for b in range(n_batch):
            ex, ey, ez = xj0[b] - xi0[b], xj1[b] - xi1[b], xj2[b] - xi2[b]
            length = np.sqrt((ex * ex + ey * ey) + ez * ez)
            tension = (length - rest_r) * k_r[b]
            if damped:  # c dl/dt with dl/dt = u . (v_j - v_i)
                rate = ((ex * (vj0[b] - vi0[b]) + ey * (vj1[b] - vi1[b]))
                        + ez * (vj2[b] - vi2[b])) / length
                tension += rate * c_r[b]
            tension += active_r[b]
            dx[b], dy[b], dz[b] = ex, ey, ez
            scale[b] = tension / length  # force = T u = (T / l) d
        oi0, oi1, oi2, oj0, oj1, oj2 = out[i, 0], out[i, 1], out[i, 2], out[j, 0], out[j, 1], out[j, 2]
        for b in range(n_batch):
            fx, fy, fz = dx[b] * scale[b], dy[b] * scale[b], dz[b] * scale[b]
            oi0[b] += fx
            oi1[b] += fy
            oi2[b] += fz
            oj0[b] -= fx
            oj1[b] -= fy
            oj2[b] -= fz


@njit(cache=True, nogil=True, error_model="numpy")
def _to_accelerations(out, inv_m, gravity, drag, v):
    """out <- out / m + g - drag v on free nodes (inv_m and gravity are 0 on fixed ones)."""
    n_nodes, _, n_batch = out.shape
    for n in range(n_nodes):
        for a in range(3):
            for b in range(n_batch):
                out[n, a, b] = out[n, a, b] * inv_m[n] + gravity[n, a] - drag[n] * v[n, a, b]


@njit(cache=True, nogil=True, error_model="numpy")
def _advance(n_steps, dt, rods, k, c, rest, damped, inv_m, gravity, drag, x, v, active, acc,
             dx, dy, dz, scale):
    """``n_steps`` kick-drift-kick steps under one control, in place on x, v and acc; the
    same operations, in the same order, as the loop of :func:`simulate_batch`."""
    half = 0.5 * dt
    xf, vf, af = x.reshape(-1), v.reshape(-1), acc.reshape(-1)
    for _ in range(n_steps):
        for n in range(vf.size):
            vf[n] += af[n] * half
        for n in range(xf.size):
            xf[n] += vf[n] * dt
        _rod_forces(rods[0], rods[1], k, c, rest, damped, x, v, active, acc, dx, dy, dz, scale)
        _to_accelerations(acc, inv_m, gravity, drag, v)
        for n in range(vf.size):
            vf[n] += af[n] * half


def padded_batch(batch: int) -> int:
    """The batch width to run ``batch`` trunks at: from 12 up, a multiple of 8 and at least 24.

    Why: measured, the compiled loops over the batch run fast only from 24 members on
    (presumably their vectorised path); below that they take about 6 us per reach-step,
    against 2.5-4 us vectorised. Measured per step: 20 members 120 us, 24 members 85 us,
    40 members 97 us; under 12 members padding to 24 costs more than it saves. Padded
    members are copies and are dropped; the scalar and vector paths round alike, so no
    member's result depends on the padding.
    """
    if batch < 12:
        return batch
    return max(24, -(-batch // 8) * 8)


class BatchKernel:
    """Accelerations of a batch of rod systems of one geometry, with a reused buffer."""

    def __init__(self, system: RodSystem, batch: int, per_member=None, extra_forces=None):
        """``per_member``: optional (stiffness (R, B), damping (R, B)) overriding the system's;
        ``extra_forces``: optional ``f(x, v) -> (N, 3, B)`` node forces added to the rods'
        (effects' node-force hooks, :mod:`trunklab.datagen.elephant.node_forces`)."""
        n_rods = system.n_rods
        k, c = system.stiffness_N_m[:, None], system.damping_N_s_m[:, None]
        if per_member is not None:
            k, c = (np.asarray(a, dtype=float) for a in per_member)
        # Always writable copies: a read-only view (what broadcasting gives at batch 1) is
        # another type to numba, and each type is compiled on its own.
        self.k = np.array(np.broadcast_to(k, (n_rods, batch)), dtype=float, order="C")
        self.c = np.array(np.broadcast_to(c, (n_rods, batch)), dtype=float, order="C")
        self.damped = bool(np.any(self.c))
        self.rest = np.ascontiguousarray(system.rest_length_m, dtype=float)
        self.rods = np.ascontiguousarray(system.rods.T, dtype=np.int64)  # (2, R): ends i, j
        inv_m = system.inverse_mass_free
        free = (inv_m > 0).astype(float)
        self.inv_m = inv_m
        self.gravity = np.ascontiguousarray(free[:, None] * system.gravity_m_s2[None, :])
        self.drag = system.drag_per_s * free
        self.volumes = system.volumes
        self.extra_forces = extra_forces
        self._out = np.empty((system.n_nodes, 3, batch))
        self._work = tuple(np.empty(batch) for _ in range(4))

    def __call__(self, x: np.ndarray, v: np.ndarray, active: np.ndarray) -> np.ndarray:
        out = self._out
        _rod_forces(self.rods[0], self.rods[1], self.k, self.c, self.rest, self.damped,
                    x, v, active, out, *self._work)
        if self.volumes is not None:
            out += pressure_forces(self.volumes, x)
        if self.extra_forces is not None:
            out += self.extra_forces(x, v)
        _to_accelerations(out, self.inv_m, self.gravity, self.drag, v)
        return out

    def advance(self, x: np.ndarray, v: np.ndarray, acc: np.ndarray, active: np.ndarray,
                n_steps: int, dt: float) -> np.ndarray:
        """Velocity Verlet for ``n_steps`` steps of ``dt`` under constant active tensions,
        in place on x and v; ``acc`` holds the accelerations at the start (this kernel's
        buffer, as returned by a call) and the returned array those at the end.

        Compiled as one loop; a system with the hydrostatic term (sparse products the
        compiled code does not do) or extra node forces takes the same steps in Python."""
        if acc is not self._out:
            self._out[...] = acc
        if self.volumes is None and self.extra_forces is None:
            _advance(n_steps, dt, self.rods, self.k, self.c, self.rest, self.damped, self.inv_m,
                     self.gravity, self.drag, x, v, active, self._out, *self._work)
            return self._out
        half = 0.5 * dt
        kick = np.empty_like(v)
        for _ in range(n_steps):
            v += np.multiply(self._out, half, out=kick)
            x += np.multiply(v, dt, out=kick)
            self(x, v, active)
            v += np.multiply(self._out, half, out=kick)
        return self._out
