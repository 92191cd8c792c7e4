"""A Ritz basis for fast re-solves of the trunk's modes as the stiffness scale changes.

Contract: :func:`stiffness_family_basis` computes, once per anthropometry, exact modes at a
geometric grid of stiffness scales and the static T8 deflection shapes, and orthonormalises
them (in the mass inner product) into one basis V. :func:`ritz_modes` then solves the small
projected problem (Vᵀ(K_r + s K_s)V) y = ω² y for any scale s. Because K depends linearly on
s, the projected matrices are computed once and every new scale costs one small dense
eigen-solve instead of a sparse shift-invert Lanczos run. Ritz frequencies are upper bounds
that coincide with the exact ones at the grid scales; between them the tests bound the error.
This is what keeps calibration (hundreds of model evaluations) fast.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as sla

from trunklab.datagen.human.anthropometry import Anthropometry
from trunklab.datagen.human.structure import Modes, trunk_modes, trunk_structure

GRID_SCALES = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
MODES_PER_SCALE = 20


@dataclass(frozen=True)
class StiffnessFamily:
    basis: np.ndarray  # (n_free_dof, n_basis), mass-orthonormal
    rigid_reduced: np.ndarray  # Vᵀ K_rigid V
    soft_reduced: np.ndarray  # Vᵀ K_soft V
    t8_row: np.ndarray  # row of V at T8's anterior DOF


@lru_cache(maxsize=8)
def stiffness_family_basis(anthropometry: Anthropometry) -> StiffnessFamily:
    structure = trunk_structure(anthropometry)
    columns = []
    for scale in GRID_SCALES:
        modes = trunk_modes(anthropometry, scale, MODES_PER_SCALE)
        columns.append(modes.shapes)
        # The static deflection under a T8 load completes the basis for the response itself.
        unit = np.zeros(structure.mass_diagonal.shape)
        unit[structure.t8_dof] = 1.0
        import scipy.sparse.linalg as spla

        columns.append(spla.spsolve(structure.stiffness(scale), unit)[:, None])
    raw = np.hstack(columns)
    # Mass-orthonormalise: M = D², so orthonormalise D·raw with a QR and map back.
    root_mass = np.sqrt(structure.mass_diagonal)
    q, r = np.linalg.qr(root_mass[:, None] * raw)
    keep = np.abs(np.diag(r)) > 1e-10 * np.abs(np.diag(r)).max()
    basis = q[:, keep] / root_mass[:, None]
    return StiffnessFamily(
        basis=basis,
        rigid_reduced=basis.T @ (structure.rigid_stiffness @ basis),
        soft_reduced=basis.T @ (structure.soft_stiffness @ basis),
        t8_row=basis[structure.t8_dof].copy(),
    )


def ritz_modes(anthropometry: Anthropometry, stiffness_scale: float, n_modes: int) -> Modes:
    """Approximate :func:`trunk_modes` at any stiffness scale from the Ritz basis.

    ``shapes`` holds only the T8 row (1, n_modes) because that is all a T8 response needs;
    ``static_t8_stiffness_N_per_m`` is the Ritz static stiffness at T8.
    """
    family = stiffness_family_basis(anthropometry)
    reduced = family.rigid_reduced + stiffness_scale * family.soft_reduced
    reduced = 0.5 * (reduced + reduced.T)
    eigenvalues, vectors = sla.eigh(reduced, subset_by_index=[0, n_modes - 1], driver="evr")
    t8 = family.t8_row @ vectors[:, :n_modes]
    flexibility = family.t8_row @ np.linalg.solve(reduced, family.t8_row)
    sign = np.where(t8 < 0, -1.0, 1.0)
    return Modes(np.sqrt(eigenvalues[:n_modes]), (t8 * sign)[None, :], 1.0 / flexibility)
