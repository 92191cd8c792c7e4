"""The elephant effects' general node-force hook, evaluated outside the compiled kernel.

Independent check: a node force -m gamma v on every free node is exactly the model's own
mass-proportional drag with gamma added, which the compiled kernel applies; the two must
give the same trajectories (to round-off), at strength 0 the baseline's bit for bit, and a
batch mixing strengths must give each member its own answer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.datagen.elephant.dynamics import simulate_batch
from trunklab.datagen.elephant.synergy import Synergy, synergy_programme
from trunklab.datagen.elephant.trunk import ElephantTrunk
from trunklab.effects import ElephantEffect


@dataclass(frozen=True)
class NodeDrag(ElephantEffect, register=False):
    name: ClassVar[str] = "test_node_drag"
    units: ClassVar[str] = "1/s"
    typical: ClassVar[float] = 2.0

    def node_forces(self, positions_m, velocities_m_s, context):
        return -self.strength * context.node_mass_kg[:, None, None] * velocities_m_s


DURATION_S = 0.4


def _programme(trunk):
    reach = Synergy(60.0, 40.0, 250.0, 0.6, 0.3, 40.0, 20.0, 60.0)
    return synergy_programme(reach, trunk, DURATION_S)[None]


def _centres(trunk, programme=None):
    programme = _programme(trunk) if programme is None else programme
    return simulate_batch(trunk, programme, DURATION_S, record_velocities=False).centres_m


def test_a_node_drag_equals_the_models_own_drag():
    base = ElephantTrunk()
    hooked = _centres(ElephantTrunk(effects=(NodeDrag(3.0),)))
    own = _centres(ElephantTrunk(baseline_drag_per_s=base.baseline_drag_per_s + 3.0), _programme(base))
    moved = np.abs(own - _centres(base)).max()
    assert moved > 1e-4  # the drag changes the reach (metres)
    np.testing.assert_allclose(hooked, own, rtol=0, atol=1e-9 * moved + 1e-12)


def test_strength_zero_is_the_baseline_and_members_are_independent():
    base = ElephantTrunk()
    programme = _programme(base)
    np.testing.assert_array_equal(_centres(ElephantTrunk(effects=(NodeDrag(0.0),)), programme),
                                  _centres(base, programme))
    mixed = [ElephantTrunk(effects=(NodeDrag(s),)) for s in (0.0, 3.0, 6.0)]
    together = simulate_batch(mixed, np.repeat(programme, 3, axis=0), DURATION_S,
                              record_velocities=False).centres_m
    for b, trunk in enumerate(mixed):
        np.testing.assert_allclose(together[b], _centres(trunk, programme)[0], rtol=0, atol=1e-12)
