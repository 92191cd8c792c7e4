"""Lumped masses from de Leva segment fractions.

Contract: :func:`lumped_masses` returns the translational mass of every node (kg, shape
(n_nodes,)). Each de Leva segment of the trunk (upper, middle, lower) is shared among the
nodes of its region in proportion to their tributary skeletal length (half the length of
every non-muscle element that meets the node), so mass follows the tissue it represents.
The head-and-neck segment is shared between the head's centre-of-mass node (85%) and the
two cervical nodes C7 and C4 (7.5% each, the neck's share). Arms are not modelled
(the protocol loads the trunk with the arms at rest); mass on the fixed pelvic nodes is
counted in the total but takes no part in the dynamics.

Regions follow de Leva's landmarks: upper trunk from C7 to the xiphion (T1–T7 with ribs 1–7
and the sternum), middle trunk from the xiphion to the omphalion (T8–L2 with ribs 8–12),
lower trunk from the omphalion to the hips (L3–S1 and the pelvis).
"""

from __future__ import annotations

import re

import numpy as np

from trunklab.datagen.human.anthropometry import Anthropometry
from trunklab.datagen.human.geometry import TrunkTopology

# The radius of gyration of each node's rotary inertia: a small, vertebra-sized value that
# keeps the mass matrix positive definite without changing the low modes.
NODE_RADIUS_OF_GYRATION_M = 0.03

HEAD_SHARE = 0.85  # of de Leva's head-and-neck mass; the rest is the neck

_UPPER = {f"T{i}" for i in range(1, 8)}
_MIDDLE = {f"T{i}" for i in range(8, 13)} | {"L1", "L2"}


def node_region(name: str) -> str:
    """The de Leva segment that node ``name`` belongs to."""
    if name in ("head_com", "C7", "C4"):
        return "head_neck"
    vertebra = name.split("_")[0]
    if vertebra in _UPPER or name.startswith("sternum") or name == "xiphoid":
        return "upper_trunk"
    if vertebra in _MIDDLE:
        return "middle_trunk"
    rib = re.match(r"rib(\d+)_", name)
    if rib:
        return "upper_trunk" if int(rib.group(1)) <= 7 else "middle_trunk"
    return "lower_trunk"


def lumped_masses(topology: TrunkTopology, anthropometry: Anthropometry) -> np.ndarray:
    positions, elements = topology.node_positions_m, topology.elements
    skeletal = ~topology.is_muscle
    lengths = np.linalg.norm(positions[elements[:, 1]] - positions[elements[:, 0]], axis=1)
    tributary = np.zeros(topology.n_nodes)
    np.add.at(tributary, elements[skeletal].ravel(), np.repeat(lengths[skeletal] / 2.0, 2))
    regions = np.array([node_region(n) for n in topology.node_names])
    mass = np.zeros(topology.n_nodes)
    for region in ("upper_trunk", "middle_trunk", "lower_trunk"):
        members = regions == region
        share = tributary * members
        mass += anthropometry.mass_fraction(region) * anthropometry.mass_kg * share / share.sum()
    head_neck_kg = anthropometry.mass_fraction("head_neck") * anthropometry.mass_kg
    for node, share in (("head_com", HEAD_SHARE), ("C7", (1 - HEAD_SHARE) / 2), ("C4", (1 - HEAD_SHARE) / 2)):
        mass[topology.node(node)] += share * head_neck_kg
    return mass
