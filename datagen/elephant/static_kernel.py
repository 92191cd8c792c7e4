"""Compiled rod forces and tangent stiffness for the Newton solves of the statics.

Contract: :func:`rod_forces` and :func:`rod_tangent` take a :class:`RodSystem`, positions
x (N, 3) and active tensions (R,) or None, and return exactly what
:func:`trunklab.datagen.elephant.rods.internal_forces` (without velocities) and
:func:`trunklab.datagen.elephant.rods.tangent_stiffness` return: the same operations in the same
order, so the results are equal bit for bit (the tests check it), hydrostatic terms
included. The readable versions in ``rods.py`` stay the reference.

Why: every simulated reach starts from the static equilibrium under its first control, a
load-stepped Newton solve of about fourteen iterations; in a diagnosis these solves took
about a third of the time, most of it in ``np.add.at`` assembly and array temporaries,
not in the factorisation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from trunklab.datagen.elephant.hydrostatics import bulk_tangent, pressure_forces
from trunklab.datagen.elephant.rods import RodSystem


@njit(cache=True, nogil=True, error_model="numpy")
def _unit_vectors(rods, x):
    """Lengths (R,) and unit directions (R, 3) as ``rods.rod_geometry`` rounds them."""
    n_rods = rods.shape[0]
    length = np.empty(n_rods)
    u = np.empty((n_rods, 3))
    for r in range(n_rods):
        i, j = rods[r, 0], rods[r, 1]
        d0, d1, d2 = x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], x[j, 2] - x[i, 2]
        length[r] = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
        u[r, 0], u[r, 1], u[r, 2] = d0 / length[r], d1 / length[r], d2 / length[r]
    return length, u


@njit(cache=True, nogil=True, error_model="numpy")
def _forces(rods, k, rest, active, x):
    length, u = _unit_vectors(rods, x)
    out = np.zeros_like(x)
    for r in range(rods.shape[0]):
        tension = k[r] * (length[r] - rest[r]) + active[r]
        i, j = rods[r, 0], rods[r, 1]
        for a in range(3):
            f = u[r, a] * tension
            out[i, a] += f
            out[j, a] -= f
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _tangent(rods, k, rest, active, x, n_nodes):
    length, u = _unit_vectors(rods, x)
    n_rods = rods.shape[0]
    blocks = np.empty((n_rods, 3, 3))
    for r in range(n_rods):
        geometric = (k[r] * (length[r] - rest[r]) + active[r]) / length[r]
        for p in range(3):
            for q in range(3):
                uu = u[r, p] * u[r, q]
                blocks[r, p, q] = k[r] * uu + geometric * ((1.0 if p == q else 0.0) - uu)
    K = np.zeros((n_nodes, 3, n_nodes, 3))
    # The reference's four np.add.at passes, in its order: (i, i), (j, j), (i, j), (j, i).
    for pass_ in range(4):
        for r in range(n_rods):
            a = rods[r, 0] if pass_ in (0, 2) else rods[r, 1]
            b = rods[r, 0] if pass_ in (0, 3) else rods[r, 1]
            for p in range(3):
                for q in range(3):
                    if pass_ < 2:
                        K[a, p, b, q] += blocks[r, p, q]
                    else:
                        K[a, p, b, q] += -blocks[r, p, q]
    return K.reshape(3 * n_nodes, 3 * n_nodes)


def _arrays(system: RodSystem, active_tension_N):
    # With no active tension the reference adds nothing; adding -0.0 leaves every value,
    # +0.0 included, as it is (adding +0.0 would turn a -0.0 into +0.0).
    active = (np.full(system.n_rods, -0.0) if active_tension_N is None
              else np.asarray(active_tension_N, dtype=float))
    return (np.ascontiguousarray(system.rods, dtype=np.int64), system.stiffness_N_m,
            system.rest_length_m, active)


def rod_forces(system: RodSystem, x: np.ndarray, active_tension_N=None) -> np.ndarray:
    """Node forces (N, 3) of the rods at rest velocity (no gravity), as ``internal_forces``."""
    x = np.ascontiguousarray(x, dtype=float)
    forces = _forces(*_arrays(system, active_tension_N), x)
    if system.volumes is not None:
        forces = forces + pressure_forces(system.volumes, x)
    return forces


def rod_tangent(system: RodSystem, x: np.ndarray, active_tension_N=None) -> np.ndarray:
    """Dense (3N, 3N) tangent stiffness, as ``tangent_stiffness``."""
    x = np.ascontiguousarray(x, dtype=float)
    K = _tangent(*_arrays(system, active_tension_N), x, system.n_nodes)
    if system.volumes is not None:
        K = K + bulk_tangent(system.volumes, x)
    return K
