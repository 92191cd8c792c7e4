"""Assembled, constrained trunk structure and its modes, cached per anthropometry.

Contract:

- :func:`trunk_structure` builds (once per :class:`Anthropometry`) the topology, the sparse
  stiffness split into a rigid part (bone, cartilage) and a soft part (muscle, discs, neck)
  that ``stiffness_scale`` multiplies, and the lumped diagonal mass, all restricted to the
  free DOFs (pelvis and sacrum clamped).
- :func:`trunk_modes` solves K φ = ω² M φ for the lowest modes with the shift-invert Lanczos
  solver (``eigsh``, σ = 0); shapes are mass-normalised. A mass scale s_m changes the modes
  exactly (ω² → ω²/s_m, φ → φ/√s_m), so only the stiffness scale needs a new solve.
- :func:`rayleigh_damping` returns Rayleigh coefficients (C = αM + βK) that give the
  requested damping ratio at the dominant T8 mode and at five times its frequency; the
  modal ratios are then ζ_n = α/(2ω_n) + βω_n/2, diagonal in the modes, and the same C is
  sparse in full space, so modal and full-space runs share one damping model.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from trunklab.datagen.human.anthropometry import Anthropometry
from trunklab.datagen.human.beam import DOF_PER_NODE, assemble, element_rotation, local_stiffness, to_global
from trunklab.datagen.human.geometry import TrunkTopology, build_topology
from trunklab.datagen.human.mass import NODE_RADIUS_OF_GYRATION_M, lumped_masses
from trunklab.datagen.human.tissues import element_sections, soft_mask

ANTERIOR = 1  # uy: the y axis points from the spine towards the sternum
RAYLEIGH_SECOND_ANCHOR = 5.0
# Relative accuracy of the Lanczos eigenvalues: far below what any test or fit resolves, and
# a third fewer iterations than machine precision.
_EIGEN_TOLERANCE = 1e-10


@dataclass(frozen=True)
class TrunkStructure:
    topology: TrunkTopology
    free_dofs: np.ndarray  # global DOF index of each free DOF
    rigid_stiffness: sp.csc_matrix  # free × free, N/m and N·m/rad
    soft_stiffness: sp.csc_matrix
    mass_diagonal: np.ndarray  # free DOFs, kg and kg·m²
    node_mass_kg: np.ndarray  # (n_nodes,), includes the fixed pelvis
    t8_dof: int  # index into the free DOFs of T8's anterior translation

    def stiffness(self, stiffness_scale: float) -> sp.csc_matrix:
        return (self.rigid_stiffness + stiffness_scale * self.soft_stiffness).tocsc()

    def mass(self, mass_scale: float = 1.0) -> sp.csc_matrix:
        return sp.diags(mass_scale * self.mass_diagonal).tocsc()


@lru_cache(maxsize=32)
def trunk_structure(anthropometry: Anthropometry) -> TrunkStructure:
    topology = build_topology(anthropometry)
    sections = element_sections(topology, anthropometry)
    positions, elements = topology.node_positions_m, topology.elements
    length, rotation = element_rotation(positions[elements[:, 0]], positions[elements[:, 1]])
    k_global = to_global(local_stiffness(length, sections), rotation)
    soft = soft_mask(topology)
    n_nodes = topology.n_nodes
    fixed = np.zeros(n_nodes * DOF_PER_NODE, bool)
    for node in topology.fixed_nodes:
        fixed[DOF_PER_NODE * node:DOF_PER_NODE * (node + 1)] = True
    free = np.flatnonzero(~fixed)

    def reduced(mask):
        full = assemble(k_global[mask], elements[mask], n_nodes)
        return full[free][:, free].tocsc()

    node_mass = lumped_masses(topology, anthropometry)
    per_dof = np.repeat(node_mass, DOF_PER_NODE).reshape(n_nodes, DOF_PER_NODE).copy()
    per_dof[:, 3:] *= NODE_RADIUS_OF_GYRATION_M**2 * anthropometry.height_scale**2
    t8_global = DOF_PER_NODE * topology.t8_node + ANTERIOR
    return TrunkStructure(
        topology=topology,
        free_dofs=free,
        rigid_stiffness=reduced(~soft),
        soft_stiffness=reduced(soft),
        mass_diagonal=per_dof.ravel()[free],
        node_mass_kg=node_mass,
        t8_dof=int(np.searchsorted(free, t8_global)),
    )


@dataclass(frozen=True)
class Modes:
    """Lowest modes at mass scale 1: ω (rad/s, ascending) and mass-normalised shapes."""

    omega_rad_s: np.ndarray  # (n_modes,)
    shapes: np.ndarray  # (n_free_dof, n_modes)
    static_t8_stiffness_N_per_m: float  # exact, from the full flexibility at T8
    static_t8_shape: np.ndarray | None = None  # K⁻¹ e_T8 (m/N), the static deflection shape

    def scaled(self, mass_scale: float) -> "Modes":
        return Modes(self.omega_rad_s / np.sqrt(mass_scale), self.shapes / np.sqrt(mass_scale),
                     self.static_t8_stiffness_N_per_m, self.static_t8_shape)

    def residual_t8_flexibility(self, t8_row: int) -> float:
        """Static flexibility at T8 (m/N) that the retained modes miss (mass-scale invariant).

        Added as a quasi-static term (the static correction of truncated modes), it makes a
        few modes reproduce T8's full static deflection, which otherwise converges slowly
        because of the local compliance around the loaded vertebra.
        """
        phi = self.shapes[t8_row]
        return max(1.0 / self.static_t8_stiffness_N_per_m - float(np.sum(phi**2 / self.omega_rad_s**2)), 0.0)


@lru_cache(maxsize=256)
def trunk_modes(anthropometry: Anthropometry, stiffness_scale: float, n_modes: int) -> Modes:
    structure = trunk_structure(anthropometry)
    K = structure.stiffness(stiffness_scale)
    n_free = K.shape[0]
    if not 1 <= n_modes < n_free:
        raise ValueError(f"n_modes must lie in [1, {n_free - 1}]")
    # Solve the standard symmetric problem A y = ω² y with A = M^-1/2 K M^-1/2 (M is
    # diagonal), and reuse one sparse LU of A for both the shift-invert Lanczos iteration and
    # the static T8 deflection. A deterministic start vector keeps the data reproducible.
    root_mass = np.sqrt(structure.mass_diagonal)
    scaling = sp.diags(1.0 / root_mass)
    A = (scaling @ K @ scaling).tocsc()
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
    inverse = spla.LinearOperator(A.shape, matvec=lu.solve, dtype=float)
    start = np.ones(n_free) / np.sqrt(n_free)
    eigenvalues, vectors = spla.eigsh(A, k=n_modes, sigma=0.0, which="LM", OPinv=inverse, v0=start,
                                      tol=_EIGEN_TOLERANCE)
    order = np.argsort(eigenvalues)
    shapes = vectors[:, order] / root_mass[:, None]
    # Mass-normalise explicitly and fix each shape's sign (T8 forward is positive).
    shapes /= np.sqrt(np.sum(shapes**2 * structure.mass_diagonal[:, None], axis=0))
    sign = np.where(shapes[structure.t8_dof] < 0, -1.0, 1.0)
    unit = np.zeros(n_free)
    unit[structure.t8_dof] = 1.0 / root_mass[structure.t8_dof]
    static_shape = lu.solve(unit) / root_mass
    return Modes(np.sqrt(eigenvalues[order]), shapes * sign, 1.0 / static_shape[structure.t8_dof], static_shape)


def dominant_mode(modes: Modes, t8_dof: int) -> int:
    """The mode contributing most to T8's static flexibility, φ_T8²/ω²."""
    return int(np.argmax(modes.shapes[t8_dof] ** 2 / modes.omega_rad_s**2))


def rayleigh_damping(damping_ratio: float, omega_dominant_rad_s: float) -> tuple[float, float]:
    """(α, β) giving ``damping_ratio`` at ω_a and at RAYLEIGH_SECOND_ANCHOR·ω_a."""
    wa, wb = omega_dominant_rad_s, RAYLEIGH_SECOND_ANCHOR * omega_dominant_rad_s
    return 2.0 * damping_ratio * wa * wb / (wa + wb), 2.0 * damping_ratio / (wa + wb)


def modal_damping_ratios(alpha: float, beta: float, omega_rad_s: np.ndarray) -> np.ndarray:
    return alpha / (2.0 * omega_rad_s) + beta * omega_rad_s / 2.0
