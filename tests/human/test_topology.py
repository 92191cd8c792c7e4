"""Counts, anatomy and masses of the parametric trunk."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.human import SUBJECTS, Anthropometry, HumanTrunk
from trunklab.datagen.human.anthropometry import DE_LEVA_MASS_FRACTION
from trunklab.datagen.human.geometry import MUSCLE_GROUPS, build_topology


@pytest.fixture(scope="module")
def trunk():
    return HumanTrunk(SUBJECTS["P1"])


def test_counts_match_the_paper(trunk):
    assert trunk.n_elements == 335
    assert trunk.n_muscle_elements == 174
    assert trunk.n_dof == 6 * (trunk.n_nodes - len(trunk.structure.topology.fixed_nodes))
    groups = set(trunk.element_group)
    assert set(MUSCLE_GROUPS) <= groups
    assert {"intervertebral_disc", "rib", "costal_cartilage", "sternum"} <= groups
    assert sum(g == "intervertebral_disc" for g in trunk.element_group) == 17  # T1–T2 … L5–S1
    assert sum(g == "rib" for g in trunk.element_group) == 24 * 3  # 12 pairs


def test_muscles_are_bilaterally_symmetric(trunk):
    positions = trunk.node_positions_m
    mirrored = positions * np.array([-1.0, 1.0, 1.0])
    muscles = trunk.elements[np.array([g in MUSCLE_GROUPS for g in trunk.element_group])]
    midpoints = positions[muscles].mean(axis=1)
    mirrored_mid = mirrored[muscles].mean(axis=1)
    # Every muscle's mirror image is another muscle.
    distance = np.linalg.norm(midpoints[:, None, :] - mirrored_mid[None, :, :], axis=2)
    assert np.all(distance.min(axis=1) < 1e-12)


def test_total_mass_is_de_leva_trunk_plus_head_and_neck(trunk):
    subject = SUBJECTS["P1"]
    fractions = sum(DE_LEVA_MASS_FRACTION[s][0] for s in ("head_neck", "upper_trunk", "middle_trunk", "lower_trunk"))
    assert trunk.total_mass_kg == pytest.approx(fractions * subject.mass_kg, rel=1e-12)
    # The three trunk sub-segments reproduce de Leva's whole-trunk fraction within its rounding.
    trunk_only = sum(DE_LEVA_MASS_FRACTION[s][0] for s in ("upper_trunk", "middle_trunk", "lower_trunk"))
    assert trunk_only == pytest.approx(0.4346, abs=2e-4)


def test_spine_length_scales_with_height():
    short = build_topology(Anthropometry(30, 60, 160))
    tall = build_topology(Anthropometry(30, 60, 190))
    def spine_height(topology):
        return topology.node_positions_m[topology.node("T1"), 2] - topology.node_positions_m[topology.node("S1"), 2]
    assert spine_height(tall) / spine_height(short) == pytest.approx(190 / 160, rel=1e-9)


def test_modes_are_mass_normalised_and_ascending(trunk):
    shapes, mass = trunk.modes.shapes, trunk.structure.mass_diagonal
    gram = shapes.T @ (mass[:, None] * shapes)
    assert np.allclose(gram, np.eye(trunk.n_modes), atol=1e-8)
    assert np.all(np.diff(trunk.modes_hz) >= 0)
    K = trunk.structure.stiffness(trunk.params.stiffness_scale)
    rayleigh = np.einsum("in,in->n", shapes, K @ shapes)
    assert np.allclose(rayleigh, trunk.modes.omega_rad_s**2, rtol=1e-8)
