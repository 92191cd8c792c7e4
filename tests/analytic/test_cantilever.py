"""The beam element code against Euler–Bernoulli closed forms for a cantilever."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from trunklab.datagen.human.beam import (assemble, circular_sections, element_rotation, local_consistent_mass,
                                local_stiffness, to_global)

LENGTH_M, YOUNGS_PA, AREA_M2, DENSITY = 1.5, 7.0e10, 4.0e-4, 2700.0
BETA_L = np.array([1.87510, 4.69409, 7.85476])


def cantilever(n_elements: int, direction=(1.0, 0.0, 0.0)):
    """Stiffness and consistent mass with node 0 clamped; the beam lies along ``direction``."""
    axis = np.asarray(direction, float) / np.linalg.norm(direction)
    nodes = np.linspace(0.0, LENGTH_M, n_elements + 1)[:, None] * axis
    elements = np.stack([np.arange(n_elements), np.arange(1, n_elements + 1)], axis=1)
    sections = circular_sections(YOUNGS_PA, np.full(n_elements, AREA_M2), density_kg_per_m3=DENSITY)
    length, rotation = element_rotation(nodes[elements[:, 0]], nodes[elements[:, 1]])
    K = assemble(to_global(local_stiffness(length, sections), rotation), elements, n_elements + 1)
    M = assemble(to_global(local_consistent_mass(length, sections), rotation), elements, n_elements + 1)
    return K.toarray()[6:, 6:], M.toarray()[6:, 6:], axis


def flexural_rigidity():
    return YOUNGS_PA * AREA_M2**2 / (4.0 * np.pi)


@pytest.mark.parametrize("direction", [(1, 0, 0), (0.3, -0.5, 0.8)])
def test_tip_deflection_matches_PL3_over_3EI(direction):
    K, _, axis = cantilever(8, direction)
    # A load perpendicular to the beam axis at the tip.
    load_direction = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [0.0, 1.0, 0.0])
    load_direction /= np.linalg.norm(load_direction)
    force = np.zeros(K.shape[0])
    force[-6:-3] = 10.0 * load_direction
    tip = np.linalg.solve(K, force)[-6:-3] @ load_direction
    assert tip == pytest.approx(10.0 * LENGTH_M**3 / (3.0 * flexural_rigidity()), rel=1e-3)


def test_axial_and_torsion_tip_stiffness():
    K, _, _ = cantilever(5)
    force = np.zeros(K.shape[0])
    force[-6] = 1.0  # axial
    force[-3] = 1.0  # torque about the axis
    u = np.linalg.solve(K, force)
    sections = circular_sections(YOUNGS_PA, np.array([AREA_M2]))
    assert u[-6] == pytest.approx(LENGTH_M / (YOUNGS_PA * AREA_M2), rel=1e-10)
    assert u[-3] == pytest.approx(LENGTH_M / (sections.shear_modulus_Pa[0] * sections.torsion_constant_m4[0]), rel=1e-10)


def natural_frequencies_error(n_elements: int) -> np.ndarray:
    K, M, _ = cantilever(n_elements)
    omega = np.sqrt(sla.eigh(K, M, eigvals_only=True))
    # Bending is degenerate in the two planes: take every other frequency of the bending pairs.
    exact = BETA_L**2 * np.sqrt(flexural_rigidity() / (DENSITY * AREA_M2 * LENGTH_M**4))
    bending = np.sort(omega)[:12]
    found = np.array([bending[np.argmin(np.abs(bending - w))] for w in exact])
    return np.abs(found / exact - 1.0)


def test_first_three_frequencies_within_half_percent_on_a_fine_mesh():
    assert np.all(natural_frequencies_error(40) < 5e-3)


def test_frequency_error_falls_with_refinement():
    errors = [natural_frequencies_error(n)[2] for n in (2, 4, 8)]
    assert errors[0] > errors[1] > errors[2]
    # Cubic Hermite elements with consistent mass converge at order h^4 in frequency.
    slope = np.polyfit(np.log([2, 4, 8]), np.log(errors), 1)[0]
    assert slope < -3.0
