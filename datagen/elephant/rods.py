"""Pin-jointed axial rods: internal forces, tangent stiffness and energy of any truss.

Contract: a :class:`RodSystem` is plain arrays (rod end indices, axial stiffness, rest
length, Kelvin-Voigt damping, node masses, fixed nodes, gravity). The functions here are
pure and geometrically exact: rod directions are taken from the current (deformed) node
positions, so large rotations are handled without small-angle assumptions.

Sign convention: a rod's tension T > 0 pulls its two end nodes towards each other. The
total tension is passive ``k (l - L0) + c dl/dt`` plus the active (muscle) tension. An
optional hydrostatic bulk term (``volumes``, :mod:`trunklab.datagen.elephant.hydrostatics`) adds
segment pressures to the forces, tangent and energy.

The batched force routine works on arrays laid out (node, xyz, batch) so that gathering a
rod's end nodes is a contiguous row take, and the scatter of rod forces onto nodes is one
sparse incidence-matrix product instead of ``np.add.at``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from trunklab.datagen.elephant.hydrostatics import SegmentVolumes, bulk_energy, bulk_tangent, pressure_forces


@dataclass(frozen=True, eq=False)
class RodSystem:
    """A truss of point masses joined by axial rods."""

    rods: np.ndarray  # (R, 2) int node indices
    stiffness_N_m: np.ndarray  # (R,) E A / L0
    rest_length_m: np.ndarray  # (R,)
    damping_N_s_m: np.ndarray  # (R,) Kelvin-Voigt coefficient on dl/dt
    node_mass_kg: np.ndarray  # (N,)
    fixed: np.ndarray  # (N,) bool
    gravity_m_s2: np.ndarray = field(default_factory=lambda: np.zeros(3))  # acceleration vector, e.g. (0, 0, -9.81)
    drag_per_s: float = 0.0  # mass-proportional drag: a -= drag * v
    volumes: SegmentVolumes | None = None  # optional hydrostatic bulk term (hydrostatics.py)

    @property
    def n_nodes(self) -> int:
        return int(self.node_mass_kg.shape[0])

    @property
    def n_rods(self) -> int:
        return int(self.rods.shape[0])

    @cached_property
    def incidence_T(self) -> sp.csr_matrix:
        """(N, R) sparse: node force = incidence_T @ (T * u), u pointing from i to j."""
        r = np.arange(self.n_rods)
        rows = np.concatenate([self.rods[:, 0], self.rods[:, 1]])
        cols = np.concatenate([r, r])
        vals = np.concatenate([np.ones(self.n_rods), -np.ones(self.n_rods)])
        return sp.csr_matrix((vals, (rows, cols)), shape=(self.n_nodes, self.n_rods))

    @cached_property
    def free_dofs(self) -> np.ndarray:
        return np.flatnonzero(np.repeat(~self.fixed, 3))

    @cached_property
    def inverse_mass_free(self) -> np.ndarray:
        """(N,) 1/m on free nodes, 0 on fixed ones (so fixed nodes never accelerate)."""
        inv = np.zeros(self.n_nodes)
        inv[~self.fixed] = 1.0 / self.node_mass_kg[~self.fixed]
        return inv


def rod_geometry(system: RodSystem, x: np.ndarray):
    """Rod vectors, lengths and unit directions for positions x (N, 3) or (N, 3, B)."""
    i, j = system.rods[:, 0], system.rods[:, 1]
    d = x[j] - x[i]
    length = np.sqrt(np.sum(d * d, axis=1))
    return d, length, d / length[:, None]


def internal_forces(system: RodSystem, x: np.ndarray, v: np.ndarray | None,
                    active_tension_N: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Node forces from the rods (no gravity) and the total rod tensions.

    ``x``, ``v``: (N, 3) or (N, 3, B); ``active_tension_N``: (R,) or (R, B) or None.
    Returns (forces with the shape of x, tensions (R,) or (R, B)).
    """
    i, j = system.rods[:, 0], system.rods[:, 1]
    d, length, u = rod_geometry(system, x)
    batched = x.ndim == 3
    k = system.stiffness_N_m[:, None] if batched else system.stiffness_N_m
    rest = system.rest_length_m[:, None] if batched else system.rest_length_m
    tension = k * (length - rest)
    if v is not None and np.any(system.damping_N_s_m):
        c = system.damping_N_s_m[:, None] if batched else system.damping_N_s_m
        tension = tension + c * np.sum(u * (v[j] - v[i]), axis=1)
    if active_tension_N is not None:
        tension = tension + active_tension_N
    rod_force = u * tension[:, None]
    flat = rod_force.reshape(system.n_rods, -1)
    forces = np.asarray(system.incidence_T @ flat).reshape(x.shape)
    if system.volumes is not None:
        forces = forces + pressure_forces(system.volumes, x)
    return forces, tension


def accelerations(system: RodSystem, x, v, active_tension_N) -> np.ndarray:
    """Node accelerations (shape of x) including gravity and drag; zero on fixed nodes."""
    forces, _ = internal_forces(system, x, v, active_tension_N)
    inv_m = system.inverse_mass_free
    shape = (-1, 1, 1) if x.ndim == 3 else (-1, 1)
    acc = forces * inv_m.reshape(shape)
    free = (inv_m > 0).reshape(shape)
    g = system.gravity_m_s2.reshape((1, 3, 1) if x.ndim == 3 else (1, 3))
    acc = acc + free * g
    if system.drag_per_s and v is not None:
        acc = acc - free * (system.drag_per_s * v)
    return acc


def tangent_stiffness(system: RodSystem, x: np.ndarray,
                      active_tension_N: np.ndarray | None = None) -> np.ndarray:
    """Dense (3N, 3N) tangent stiffness d(-F)/dx at x (N, 3): material + geometric terms.

    Each rod adds k u u^T + (T / l)(I - u u^T) in the (i, i), (j, j) blocks and the negative
    in (i, j), (j, i); T is the total (passive + active) tension.
    """
    _, length, u = rod_geometry(system, x)
    tension = system.stiffness_N_m * (length - system.rest_length_m)
    if active_tension_N is not None:
        tension = tension + active_tension_N
    uu = u[:, :, None] * u[:, None, :]
    blocks = system.stiffness_N_m[:, None, None] * uu + (tension / length)[:, None, None] * (
        np.eye(3)[None] - uu)
    n = system.n_nodes
    K = np.zeros((n, 3, n, 3))
    i, j = system.rods[:, 0], system.rods[:, 1]
    for a, b, sign in ((i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)):
        np.add.at(K, (a, slice(None), b, slice(None)), sign * blocks)
    K = K.reshape(3 * n, 3 * n)
    if system.volumes is not None:
        K = K + bulk_tangent(system.volumes, x)
    return K


def mechanical_energy(system: RodSystem, x, v, active_tension_N=None) -> np.ndarray:
    """Kinetic + elastic + gravity + active-tension potential; (B,) for batched input.

    A constant active tension T does work -T dl, so T l is its potential; the total is
    conserved when tensions are constant and there is no damping or drag.
    """
    batched = x.ndim == 3
    m = system.node_mass_kg * (~system.fixed)
    m = m[:, None] if batched else m
    kinetic = 0.5 * np.sum(m * np.sum(v * v, axis=1), axis=0)
    _, length, _ = rod_geometry(system, x)
    k = system.stiffness_N_m[:, None] if batched else system.stiffness_N_m
    rest = system.rest_length_m[:, None] if batched else system.rest_length_m
    elastic = 0.5 * np.sum(k * (length - rest) ** 2, axis=0)
    g = system.gravity_m_s2.reshape((1, 3, 1) if batched else (1, 3))
    gravity = -np.sum(m * np.sum(g * x, axis=1), axis=0)
    active = 0.0 if active_tension_N is None else np.sum(active_tension_N * length, axis=0)
    bulk = 0.0 if system.volumes is None else bulk_energy(system.volumes, x)
    return kinetic + elastic + gravity + active + bulk


def stable_time_step(system: RodSystem, x: np.ndarray, safety: float = 0.8) -> float:
    """Explicit (Verlet) time-step bound with Kelvin-Voigt damping.

    omega_max is the largest eigenvalue of the tangent problem K phi = omega^2 M phi at x;
    Verlet is stable for omega dt < 2, and stiffness-proportional damping of ratio
    zeta = omega tau / 2 shrinks that to 2 (sqrt(1 + zeta^2) - zeta) (Belytschko, Liu &
    Moran, Nonlinear Finite Elements, section 6.2). The safety factor covers the stiffening
    of rods under large active tension. Same order as the bound dt < dl sqrt(rho/E).
    """
    K = tangent_stiffness(system, x)
    free = system.free_dofs
    inv_sqrt_m = 1.0 / np.sqrt(np.repeat(system.node_mass_kg, 3)[free])
    scaled = K[np.ix_(free, free)] * inv_sqrt_m[:, None] * inv_sqrt_m[None, :]
    omega_max = float(np.sqrt(np.max(np.linalg.eigvalsh(scaled))))
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(system.stiffness_N_m > 0, system.damping_N_s_m / system.stiffness_N_m, 0.0)
    zeta = 0.5 * omega_max * float(np.max(tau, initial=0.0))
    return safety * 2.0 / omega_max * (np.sqrt(1.0 + zeta**2) - zeta)
