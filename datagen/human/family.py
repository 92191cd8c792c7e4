"""The trunk structure of every anthropometry as one exact affine family of fixed matrices.

Contract: :func:`anthropometric_family` (cached per sex) assembles, once, a handful of sparse
matrices on the reference geometry; :meth:`AnthropometricFamily.stiffness_data` then gives
the stiffness of any (height, body mass, stiffness scale) as a weighted sum of them, and
:attr:`AnthropometricFamily.mass_per_kg` the mass, in *homothetic coordinates*: translations
divided by the height scale h, rotations unchanged (u = D ũ, D = diag(h on translations,
1 on rotations)). In those coordinates K̃ = D K D and M̃ = D M D of ``trunk_structure``:

- the geometry is the reference one multiplied by h (``build_topology`` scales every length),
  so element directions do not change and, per element, an axial term E A/L becomes
  h·E A/L₀ and a bending or torsion term E I/L³, E I/L², E I/L (or G J/L) becomes E I/(h L₀ⁿ);
- skeletal areas are fixed; disc areas grow as h² (I as h⁴); muscle areas as μ/h with
  μ = mass / 73 kg (I as μ²/h²); soft groups are multiplied by the stiffness scale s; so

  K̃ = h·K_rigid,axial + K_rigid,bending/h
      + s·(h³·K_disc + h·K_neck,axial + K_neck,bending/h + μ·K_muscle,axial + μ²/h³·K_muscle,bending);

- lumped masses are body mass times fixed tributary fractions and rotary inertias carry a
  radius of gyration ∝ h, so M̃ = h²·mass_kg·M_w with M_w fixed per sex.

Nothing is approximated: the family reproduces ``trunk_structure`` to round-off (tested).
Why: a sampled population changes height and mass with every subject; with the family no
structure is rebuilt, and a reduced basis can project every term once
(``trunklab.datagen.human.population_basis``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from trunklab.datagen.human.anthropometry import REFERENCE_HEIGHT_M, Anthropometry
from trunklab.datagen.human.beam import DOF_PER_NODE, element_dofs, element_rotation, local_stiffness, to_global
from trunklab.datagen.human.geometry import MUSCLE_GROUPS
from trunklab.datagen.human.structure import trunk_structure
from trunklab.datagen.human.tissues import element_sections

REFERENCE_MASS_KG = 73.0  # the muscle areas' reference body mass (trunklab.datagen.human.tissues)
TERMS = ("rigid_axial", "rigid_bending", "disc", "neck_axial", "neck_bending", "muscle_axial",
         "muscle_bending")


@dataclass(frozen=True)
class AnthropometricFamily:
    sex: str
    pattern: sp.csr_matrix  # sparsity pattern shared by every term (free × free)
    term_data: np.ndarray  # (n_terms, nnz): each term's values on ``pattern``
    mass_per_kg: np.ndarray  # (n_free,) M_w: M̃ = h² · mass_kg · M_w
    translation: np.ndarray  # (n_free,) bool: the DOF is a translation (D scales it by h)
    free_dofs: np.ndarray
    t8_dof: int
    n_nodes: int
    reference_height_scale: float  # of the reference geometry (1 up to round-off)

    def coefficients(self, anthropometry: Anthropometry, stiffness_scale: float) -> np.ndarray:
        """Weights (n_terms,) of the terms for one subject (see the module docstring)."""
        h = anthropometry.height_scale / self.reference_height_scale
        mu = anthropometry.mass_kg / REFERENCE_MASS_KG
        s = float(stiffness_scale)
        return np.array([h, 1.0 / h, s * h**3, s * h, s / h, s * mu, s * mu**2 / h**3])

    def stiffness_data(self, anthropometry: Anthropometry, stiffness_scale: float) -> np.ndarray:
        return self.coefficients(anthropometry, stiffness_scale) @ self.term_data

    def stiffness(self, anthropometry: Anthropometry, stiffness_scale: float) -> sp.csr_matrix:
        """K̃ = D K D of the subject (homothetic coordinates)."""
        matrix = self.pattern.copy()
        matrix.data = self.stiffness_data(anthropometry, stiffness_scale)
        return matrix

    def dof_scale(self, anthropometry: Anthropometry) -> np.ndarray:
        """The diagonal of D: h on translations, 1 on rotations."""
        return np.where(self.translation, anthropometry.height_scale / self.reference_height_scale, 1.0)


def _terms(reference: Anthropometry):
    """Per-term element matrices (n_el, 12, 12) on the reference geometry (h = 1, μ = 1)."""
    structure = trunk_structure(reference)
    topology = structure.topology
    sections = element_sections(topology, reference)
    positions, elements = topology.node_positions_m, topology.elements
    length, rotation = element_rotation(positions[elements[:, 0]], positions[elements[:, 1]])
    no_bending = replace(sections, second_moment_y_m4=0 * sections.area_m2,
                         second_moment_z_m4=0 * sections.area_m2, torsion_constant_m4=0 * sections.area_m2)
    axial = to_global(local_stiffness(length, no_bending), rotation)
    bending = to_global(local_stiffness(length, replace(sections, area_m2=0 * sections.area_m2)), rotation)
    groups = np.array(topology.element_group)
    disc = groups == "intervertebral_disc"
    neck = groups == "cervical_column"
    muscle = np.isin(groups, MUSCLE_GROUPS)
    rigid = ~(disc | neck | muscle)
    selections = {"rigid_axial": (axial, rigid), "rigid_bending": (bending, rigid),
                  "disc": (axial + bending, disc), "neck_axial": (axial, neck),
                  "neck_bending": (bending, neck), "muscle_axial": (axial, muscle),
                  "muscle_bending": (bending, muscle)}
    return structure, [selections[name] for name in TERMS]


def _shared_pattern(elements: np.ndarray, free: np.ndarray, n_nodes: int):
    """Positions of every element-matrix entry on one free × free CSR pattern.

    Returns the pattern and, for the entries of the (n_el, 12, 12) element matrices that
    join two free DOFs, their flat index and the pattern slot they add into.
    """
    to_free = np.full(n_nodes * DOF_PER_NODE, -1)
    to_free[free] = np.arange(len(free))
    dofs = to_free[element_dofs(elements)]
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    keep = np.flatnonzero((rows >= 0) & (cols >= 0))
    key = rows[keep] * len(free) + cols[keep]
    slots, slot_of_entry = np.unique(key, return_inverse=True)
    pattern = sp.csr_matrix((np.ones(len(slots)), (slots // len(free), slots % len(free))),
                            shape=(len(free), len(free)))
    pattern.sort_indices()
    return pattern, keep, slot_of_entry


@lru_cache(maxsize=4)
def anthropometric_family(sex: str = "male") -> AnthropometricFamily:
    reference = Anthropometry(30.0, REFERENCE_MASS_KG, 100.0 * REFERENCE_HEIGHT_M, sex)
    structure, terms = _terms(reference)
    n_nodes, free = structure.topology.n_nodes, structure.free_dofs
    pattern, keep, slot = _shared_pattern(structure.topology.elements, free, n_nodes)
    # np.unique sorts the keys row-major, which is the order of a sorted CSR's data.
    data = np.stack([np.bincount(slot, weights=(k * mask[:, None, None]).ravel()[keep],
                                 minlength=pattern.nnz) for k, mask in terms])
    return AnthropometricFamily(
        sex=sex, pattern=pattern, term_data=data,
        mass_per_kg=structure.mass_diagonal / REFERENCE_MASS_KG,
        translation=(free % DOF_PER_NODE) < 3, free_dofs=free, t8_dof=structure.t8_dof,
        n_nodes=n_nodes, reference_height_scale=reference.height_scale,
    )
