"""Nominal tissue properties of every element group, and which groups calibration scales.

Contract: :func:`element_sections` returns :class:`~trunklab.datagen.human.beam.BeamSections` for a
topology, and :data:`SOFT_GROUPS` names the groups whose stiffness the calibration's global
``stiffness_scale`` multiplies (muscle, discs, cervical column). Values are SI.

The numbers are nominal, order-of-magnitude values; the subject calibration absorbs their
uncertainty through one global scale, which is why the paper could calibrate with "minor
adjustment of global mass and stiffness parameters":

- Intervertebral "disc" elements span one motion segment (vertebral body plus disc). The disc
  is about a quarter of that length and much softer than bone, so the segment's effective
  modulus is about four times an annulus modulus of 5 MPa. With a lumbar area of 16 cm² this
  gives a flexion stiffness near 1.5 N·m/deg, the range reported for lumbar segments.
- Bone (ribs, posterior elements, sternum, pelvis, head link) is taken as 10 GPa, a value
  between trabecular and cortical bone; costal cartilage as 20 MPa.
- Muscles carry an effective modulus of 5 MPa (passive tissue plus the short-range stiffness
  of postural tone, which raises a muscle's apparent modulus to several MPa) over a
  physiological cross-sectional area per group and side; the area scales with body mass over
  height (PCSA ∝ volume/length).
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.human.anthropometry import Anthropometry
from trunklab.datagen.human.beam import BeamSections, circular_sections
from trunklab.datagen.human.geometry import MUSCLE_GROUPS, TrunkTopology

BONE_MODULUS_PA = 1.0e10
CARTILAGE_MODULUS_PA = 2.0e7
MOTION_SEGMENT_MODULUS_PA = 2.0e7
MUSCLE_MODULUS_PA = 5.0e6
# Neck muscles are not modelled; the cervical column stands for the held neck, so it is
# stiff enough that the head rides on T1 instead of swinging as a separate pendulum.
NECK_MODULUS_PA = 1.0e9

# (Young's modulus Pa, cross-section area m², Poisson ratio) of the skeletal groups.
_SKELETAL = {
    "cervical_column": (NECK_MODULUS_PA, 5.0e-4, 0.45),
    "head_link": (BONE_MODULUS_PA, 1.0e-3, 0.3),
    "vertebral_posterior": (BONE_MODULUS_PA, 1.5e-4, 0.3),
    "rib": (BONE_MODULUS_PA, 5.0e-5, 0.3),
    "costal_cartilage": (CARTILAGE_MODULUS_PA, 1.0e-4, 0.45),
    "sternum": (BONE_MODULUS_PA, 3.0e-4, 0.3),
    "pelvis": (BONE_MODULUS_PA, 1.0e-3, 0.3),
}
# Disc area grows from T1–T2 to L5–S1.
_DISC_AREA_M2 = (7.0e-4, 1.6e-3)
# Physiological cross-sectional area of each muscle group, one side, m², for a 73 kg,
# 1.741 m reference male; shared equally among the group's elements.
MUSCLE_PCSA_M2 = {
    "multifidus": 8e-4, "longissimus": 12e-4, "iliocostalis": 10e-4, "rectus_abdominis": 6e-4,
    "external_oblique": 8e-4, "internal_oblique": 8e-4, "quadratus_lumborum": 5e-4,
    "psoas": 15e-4, "external_intercostals": 6e-4, "internal_intercostals": 3e-4,
}
_MUSCLE_POISSON = 0.45
SOFT_GROUPS = frozenset(MUSCLE_GROUPS) | {"intervertebral_disc", "cervical_column"}


def element_sections(topology: TrunkTopology, anthropometry: Anthropometry) -> BeamSections:
    groups = np.array(topology.element_group)
    n = len(groups)
    youngs, area, poisson = np.empty(n), np.empty(n), np.empty(n)
    for group, (e, a, nu) in _SKELETAL.items():
        mask = groups == group
        youngs[mask], area[mask], poisson[mask] = e, a, nu
    disc = np.flatnonzero(groups == "intervertebral_disc")
    youngs[disc], poisson[disc] = MOTION_SEGMENT_MODULUS_PA, 0.45
    area[disc] = np.linspace(*_DISC_AREA_M2, len(disc)) * anthropometry.height_scale**2
    pcsa_scale = (anthropometry.mass_kg / 73.0) / anthropometry.height_scale
    for group, pcsa in MUSCLE_PCSA_M2.items():
        mask = groups == group
        per_side = mask.sum() / 2
        youngs[mask], poisson[mask] = MUSCLE_MODULUS_PA, _MUSCLE_POISSON
        area[mask] = pcsa * pcsa_scale / per_side
    return circular_sections(youngs, area, poisson)


def soft_mask(topology: TrunkTopology) -> np.ndarray:
    """Boolean (n_el,) of the elements that ``stiffness_scale`` multiplies."""
    return np.array([g in SOFT_GROUPS for g in topology.element_group])
