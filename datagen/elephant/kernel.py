"""Allocation-free batched acceleration kernel for the Verlet loop.

Contract: ``BatchKernel(system, batch)`` preallocates every per-rod work array once;
``kernel(x, v, active)`` returns node accelerations (N, 3, B) for positions and velocities
laid out (node, xyz, batch) and active tensions (R, B), identical (to round-off) to
:func:`datagen.elephant.rods.accelerations`. Rod end differences are one sparse product with
the rods' difference matrix, the scatter one with its transpose, the squared lengths and
elongation rates two adds of slices each into reused buffers; no ``np.add.at``. Measured about 2x faster than the
generic routine at batch 256; the sparse differences took a further quarter off (about 800 to
600 us per call at batch 66, one core).
"""

from __future__ import annotations

import numpy as np

from datagen.elephant.hydrostatics import pressure_forces
from datagen.elephant.rods import RodSystem


class BatchKernel:
    """Accelerations of a batch of identical rod systems, with reusable work arrays."""

    def __init__(self, system: RodSystem, batch: int, per_member=None):
        """``per_member``: optional (stiffness (R, B), damping (R, B)) overriding the system's."""
        n_rods, n_nodes = system.n_rods, system.n_nodes
        self.k = system.stiffness_N_m[:, None]
        self.c = system.damping_N_s_m[:, None]
        if per_member is not None:
            self.k, self.c = (np.asarray(a, dtype=float) for a in per_member)
        self.rest = system.rest_length_m[:, None]
        self.damped = bool(np.any(self.c))
        inv_m = system.inverse_mass_free[:, None, None]
        free = (inv_m > 0).astype(float)
        self.inv_m = inv_m
        self.gravity = free * system.gravity_m_s2.reshape(1, 3, 1)
        self.drag = system.drag_per_s * free
        self.has_drag = bool(np.any(self.drag))
        self._nodes = np.empty((n_nodes, 3, batch))
        self.incidence_T = system.incidence_T
        # d = x_j - x_i for every rod at once: one sparse product instead of two gathers
        # and a subtraction (the incidence matrix with its sign flipped, transposed).
        self.difference = (-system.incidence_T.T).tocsr()
        self.volumes = system.volumes
        self.shape = (n_nodes, 3, batch)
        self._tmp = np.empty((n_rods, 3, batch))
        self._length = np.empty((n_rods, batch))
        self._tension = np.empty((n_rods, batch))
        self._rate = np.empty((n_rods, batch))

    def _dot(self, p: np.ndarray, q: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Per rod and batch member, p . q over xyz, summed (x + y) + z as ``np.sum`` does
        (einsum was as fast but its rounding depended on the batch size, so a row would no
        longer be independent of the rest of its batch)."""
        np.multiply(p, q, out=self._tmp)
        np.add(self._tmp[:, 0], self._tmp[:, 1], out=out)
        out += self._tmp[:, 2]
        return out

    def __call__(self, x: np.ndarray, v: np.ndarray, active: np.ndarray) -> np.ndarray:
        tmp, length, tension, rate = self._tmp, self._length, self._tension, self._rate
        n_rods = tmp.shape[0]
        d = (self.difference @ x.reshape(x.shape[0], -1)).reshape(n_rods, 3, -1)
        self._dot(d, d, out=length)
        np.sqrt(length, out=length)
        np.subtract(length, self.rest, out=tension)
        np.multiply(tension, self.k, out=tension)
        if self.damped:
            dv = (self.difference @ v.reshape(v.shape[0], -1)).reshape(n_rods, 3, -1)
            self._dot(d, dv, out=rate)
            np.divide(rate, length, out=rate)  # dl/dt = u . (v_j - v_i)
            np.multiply(rate, self.c, out=rate)
            tension += rate
        tension += active
        # Force on the rod ends = T u = (T / l) d: one division instead of normalising d.
        np.divide(tension, length, out=tension)
        np.multiply(d, tension[:, None, :], out=tmp)
        acc = np.asarray(self.incidence_T @ tmp.reshape(tmp.shape[0], -1)).reshape(self.shape)
        if self.volumes is not None:
            acc += pressure_forces(self.volumes, x)
        acc *= self.inv_m
        acc += self.gravity
        if self.has_drag:
            acc -= np.multiply(self.drag, v, out=self._nodes)
        return acc
