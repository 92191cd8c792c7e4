"""Extra node forces of elephant effects, gathered for a batch of trunks.

Contract: :func:`batch_node_forces(trunks, members)` returns ``None`` when no trunk of the batch
has an effect with a :meth:`~trunklab.datagen.effects.elephant.ElephantEffect.node_forces` hook
(the compiled kernel then runs as before), else a function ``f(x, v) -> (N, 3, B)`` in the
kernel's layout (node, xyz, batch member). ``members[b]`` is the index into ``trunks`` of
batch member ``b`` (padding members repeat the last one). Each effect instance is called
once per evaluation with the members that share it, so a batch at one strength is one call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.elephant.geometry import NODES_PER_SECTION


@dataclass(frozen=True)
class NodeForceContext:
    """What a node-force hook may read of the trunk it acts on."""

    rest_positions_m: np.ndarray  # (N, 3), the straight trunk
    node_mass_kg: np.ndarray  # (N,)
    arc_fraction: np.ndarray  # (N,), 0 at the base, 1 at the tip
    free: np.ndarray  # (N,) bool; the clamped base nodes are False


def node_force_context(trunk) -> NodeForceContext:
    rest = np.asarray(trunk.rest_positions_m, dtype=float)
    # Each section's nodes share its place along the straight rest trunk.
    centres = rest[::NODES_PER_SECTION]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(centres, axis=0), axis=1))])
    section = np.arange(rest.shape[0]) // NODES_PER_SECTION
    return NodeForceContext(rest_positions_m=rest, node_mass_kg=np.asarray(trunk.node_mass_kg, dtype=float),
                            arc_fraction=arc[section] / arc[-1],
                            free=np.asarray(trunk.rod_system.inverse_mass_free) > 0)


def batch_node_forces(trunks: list, members: np.ndarray):
    groups: dict[int, tuple] = {}
    for b, t in enumerate(members):
        for effect in trunks[int(t)].effects:
            if getattr(effect, "has_node_forces", False):
                entry = groups.setdefault(id(effect), (effect, node_force_context(trunks[int(t)]), []))
                entry[2].append(b)
    if not groups:
        return None
    plan = [(effect, context, np.array(cols)) for effect, context, cols in groups.values()]
    free = plan[0][1].free[:, None, None]

    def extra(x: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = np.zeros_like(x)
        for effect, context, cols in plan:
            out[..., cols] += np.asarray(effect.node_forces(x[..., cols], v[..., cols], context), dtype=float)
        return out * free

    return extra
