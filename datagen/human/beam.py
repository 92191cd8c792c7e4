"""3D Euler–Bernoulli beam elements (12 DOF), vectorised over elements, and sparse assembly.

Contract: every function is pure and works on arrays of elements at once.

- DOF order per node: ux, uy, uz, θx, θy, θz (SI: m and rad); node ``i`` owns DOFs
  ``6i … 6i+5``.
- :func:`local_stiffness` and :func:`local_consistent_mass` give (n_el, 12, 12) matrices in
  element axes (x along the element): axial, torsion and bending in two planes.
- :func:`element_rotation` gives the direction cosines; :func:`to_global` rotates element
  matrices; :func:`assemble` sums them into a scipy.sparse CSC matrix with vectorised COO.

The formulas are the textbook Euler–Bernoulli frame element (e.g. Przemieniecki, *Theory of
Matrix Structural Analysis*, ch. 5), verified against closed forms in ``tests/analytic``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

DOF_PER_NODE = 6


@dataclass(frozen=True)
class BeamSections:
    """Per-element section and material arrays, each of shape (n_el,), SI units."""

    youngs_modulus_Pa: np.ndarray
    shear_modulus_Pa: np.ndarray
    area_m2: np.ndarray
    second_moment_y_m4: np.ndarray
    second_moment_z_m4: np.ndarray
    torsion_constant_m4: np.ndarray
    density_kg_per_m3: np.ndarray | None = None


def circular_sections(youngs_modulus_Pa, area_m2, poisson_ratio=0.3, density_kg_per_m3=None):
    """Solid circular sections of the given areas (I = A²/4π, J = 2I)."""
    youngs = np.asarray(youngs_modulus_Pa, float) * np.ones_like(np.asarray(area_m2, float))
    area = np.asarray(area_m2, float) * np.ones_like(youngs)
    inertia = area**2 / (4.0 * np.pi)
    density = None if density_kg_per_m3 is None else np.broadcast_to(density_kg_per_m3, area.shape)
    return BeamSections(
        youngs_modulus_Pa=youngs,
        shear_modulus_Pa=youngs / (2.0 * (1.0 + np.asarray(poisson_ratio, float))) * np.ones_like(area),
        area_m2=area,
        second_moment_y_m4=inertia,
        second_moment_z_m4=inertia,
        torsion_constant_m4=2.0 * inertia,
        density_kg_per_m3=density,
    )


def element_rotation(start_m: np.ndarray, end_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lengths (n_el,) and rotation matrices (n_el, 3, 3) whose rows are the element axes.

    The local y axis lies in the plane of the element and a reference direction: global z,
    or global y for elements nearly parallel to z (a vertical spine segment).
    """
    axis = np.asarray(end_m, float) - np.asarray(start_m, float)
    length = np.linalg.norm(axis, axis=1)
    if np.any(length <= 0):
        raise ValueError("zero-length beam element")
    ex = axis / length[:, None]
    reference = np.tile([0.0, 0.0, 1.0], (len(ex), 1))
    nearly_vertical = np.abs(ex[:, 2]) > 0.9
    reference[nearly_vertical] = [0.0, 1.0, 0.0]
    ey = reference - np.sum(reference * ex, axis=1)[:, None] * ex
    ey /= np.linalg.norm(ey, axis=1)[:, None]
    ez = np.cross(ex, ey)
    return length, np.stack([ex, ey, ez], axis=1)


def local_stiffness(length_m: np.ndarray, sections: BeamSections) -> np.ndarray:
    """Element stiffness in element axes, (n_el, 12, 12)."""
    L = np.asarray(length_m, float)
    E, G = sections.youngs_modulus_Pa, sections.shear_modulus_Pa
    A, Iy, Iz, J = (sections.area_m2, sections.second_moment_y_m4,
                    sections.second_moment_z_m4, sections.torsion_constant_m4)
    k = np.zeros((len(L), 12, 12))
    axial, torsion = E * A / L, G * J / L
    k[:, 0, 0] = k[:, 6, 6] = axial
    k[:, 0, 6] = -axial
    k[:, 3, 3] = k[:, 9, 9] = torsion
    k[:, 3, 9] = -torsion
    # Bending in the local x–y plane (uy, θz), then the x–z plane (uz, θy): the θy terms
    # change sign because a positive θy lowers uz along +x.
    for (u1, r1, u2, r2), inertia, sign in (((1, 5, 7, 11), Iz, 1.0), ((2, 4, 8, 10), Iy, -1.0)):
        ei = E * inertia
        k[:, u1, u1] = k[:, u2, u2] = 12 * ei / L**3
        k[:, u1, u2] = -12 * ei / L**3
        k[:, u1, r1] = k[:, u1, r2] = sign * 6 * ei / L**2
        k[:, u2, r1] = k[:, u2, r2] = -sign * 6 * ei / L**2
        k[:, r1, r1] = k[:, r2, r2] = 4 * ei / L
        k[:, r1, r2] = 2 * ei / L
    return _symmetrise(k)


def local_consistent_mass(length_m: np.ndarray, sections: BeamSections) -> np.ndarray:
    """Consistent (cubic Hermite) element mass in element axes, (n_el, 12, 12)."""
    if sections.density_kg_per_m3 is None:
        raise ValueError("consistent mass needs densities")
    L = np.asarray(length_m, float)
    rho, A = sections.density_kg_per_m3, sections.area_m2
    polar = sections.second_moment_y_m4 + sections.second_moment_z_m4
    m = np.zeros((len(L), 12, 12))
    c = rho * A * L / 420.0
    m[:, 0, 0] = m[:, 6, 6] = 140 * c
    m[:, 0, 6] = 70 * c
    m[:, 3, 3] = m[:, 9, 9] = rho * polar * L / 3.0
    m[:, 3, 9] = rho * polar * L / 6.0
    for (u1, r1, u2, r2), sign in (((1, 5, 7, 11), 1.0), ((2, 4, 8, 10), -1.0)):
        m[:, u1, u1] = m[:, u2, u2] = 156 * c
        m[:, u1, u2] = 54 * c
        m[:, u1, r1] = sign * 22 * L * c
        m[:, u2, r2] = -sign * 22 * L * c
        m[:, u1, r2] = -sign * 13 * L * c
        m[:, u2, r1] = sign * 13 * L * c
        m[:, r1, r1] = m[:, r2, r2] = 4 * L**2 * c
        m[:, r1, r2] = -3 * L**2 * c
    return _symmetrise(m)


def _symmetrise(matrices: np.ndarray) -> np.ndarray:
    """Mirror whichever triangle each off-diagonal entry was written in (one of the pair is 0)."""
    diagonal = np.einsum("eii->ei", matrices)
    out = matrices + np.swapaxes(matrices, 1, 2)
    out[:, np.arange(12), np.arange(12)] = diagonal
    return out


def to_global(local: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Rotate (n_el, 12, 12) element matrices to global axes: Tᵀ k T with T = diag(R, R, R, R)."""
    n = len(rotation)
    T = np.zeros((n, 12, 12))
    for block in range(4):
        T[:, 3 * block:3 * block + 3, 3 * block:3 * block + 3] = rotation
    return np.swapaxes(T, 1, 2) @ local @ T


def element_dofs(elements: np.ndarray) -> np.ndarray:
    """Global DOF indices (n_el, 12) of two-node elements (n_el, 2)."""
    base = DOF_PER_NODE * np.asarray(elements)
    offsets = np.arange(DOF_PER_NODE)
    return np.concatenate([base[:, :1] + offsets, base[:, 1:] + offsets], axis=1)


def assemble(element_matrices: np.ndarray, elements: np.ndarray, n_nodes: int) -> sp.csc_matrix:
    """Sum (n_el, 12, 12) global element matrices into an (n_dof, n_dof) sparse matrix."""
    dofs = element_dofs(elements)
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    n_dof = DOF_PER_NODE * n_nodes
    return sp.csc_matrix((element_matrices.ravel(), (rows, cols)), shape=(n_dof, n_dof))
