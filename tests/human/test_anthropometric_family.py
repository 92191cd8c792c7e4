"""The affine anthropometric family against ``trunk_structure`` assembled from scratch.

The family's claim is exact: K̃ = D K D and M̃ = D M D for any height, mass, sex and
stiffness scale, with D = h on translations and 1 on rotations. Round-off is the only
allowed difference, so the tolerance is a few hundred ulps of the largest entry.
"""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.human import Anthropometry
from trunklab.datagen.human.family import anthropometric_family
from trunklab.datagen.human.structure import trunk_structure

SUBJECTS = [
    (Anthropometry(28.0, 68.0, 173.0), 1.8),
    (Anthropometry(45.0, 112.0, 196.0), 0.7),
    (Anthropometry(20.0, 41.0, 148.0, "female"), 3.3),
    (Anthropometry(70.0, 60.0, 120.0), 12.0),  # far from any sweep: the identity is exact
]


@pytest.mark.parametrize("person, stiffness_scale", SUBJECTS)
def test_family_reproduces_the_assembled_structure(person, stiffness_scale):
    family = anthropometric_family(person.sex)
    structure = trunk_structure(person)
    d = family.dof_scale(person)
    expected = d[:, None] * structure.stiffness(stiffness_scale).toarray() * d[None, :]
    got = family.stiffness(person, stiffness_scale).toarray()
    assert np.max(np.abs(got - expected)) <= 1e-13 * np.max(np.abs(expected))
    h = person.height_scale / family.reference_height_scale
    mass = h * h * person.mass_kg * family.mass_per_kg
    assert np.allclose(mass, d * d * structure.mass_diagonal, rtol=1e-14, atol=0)
    assert family.t8_dof == structure.t8_dof
    assert np.array_equal(family.free_dofs, structure.free_dofs)


def test_terms_are_positive_semidefinite():
    # The affine weights are positive, so PSD terms keep every subject's K̃ positive
    # definite; a sign slip in a term would show as a negative eigenvalue here.
    family = anthropometric_family("male")
    for data in family.term_data:
        matrix = family.pattern.copy()
        matrix.data = data
        dense = matrix.toarray()
        assert np.allclose(dense, dense.T, rtol=0, atol=1e-9 * np.abs(dense).max())
        smallest = np.linalg.eigvalsh(dense)[0]
        assert smallest >= -1e-9 * np.abs(dense).max()
