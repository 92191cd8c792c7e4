"""The human trunk FE model in 3D over time, and its T8 signals.

Contract (plain arrays in, SI units):

- ``log_human_trunk(stream, node_positions_m, elements, element_groups, times_s=None,
  node_displacements_m=None, displacement_scale=1.0)`` logs the nodes as ``Points3D`` at
  ``human/trunk/nodes`` and the beam elements as two-point ``LineStrips3D``, one entity per
  group at ``human/trunk/elements/<group>``, each group in its own colour. With
  ``times_s`` (T,) and ``node_displacements_m`` (T, N, 3) the deformed shape is sent as
  columns on the ``t`` timeline; ``displacement_scale`` magnifies millimetre motions so they
  are visible on a metre-sized body (the scale is recorded beside the geometry).
- ``log_t8_signals(stream, t_s, displacement_mm, force_N)`` logs the T8 anterior
  displacement and the applied force as scalar series.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.colors import group_colors
from trunklab.datagen.viz.series import TIME_TIMELINE, entity_name, log_scalar_series

ROOT = "human/trunk"


def _validated(node_positions_m, elements, element_groups):
    nodes = np.asarray(node_positions_m, dtype=float)
    elements = np.asarray(elements, dtype=np.int64)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise InputError(f"node_positions_m: expected shape (N, 3), got {nodes.shape}")
    if elements.ndim != 2 or elements.shape[1] != 2:
        raise InputError(f"elements: expected shape (E, 2) node indices, got {elements.shape}")
    if elements.size and (elements.min() < 0 or elements.max() >= len(nodes)):
        raise InputError("elements: a node index is outside the node table")
    groups = [str(g) for g in element_groups]
    if len(groups) != len(elements):
        raise InputError(f"element_groups: {len(groups)} labels for {len(elements)} elements")
    return nodes, elements, groups


def log_human_trunk(
    stream,
    node_positions_m,
    elements,
    element_groups,
    *,
    times_s=None,
    node_displacements_m=None,
    displacement_scale: float = 1.0,
    root: str = ROOT,
) -> None:
    """Log the FE trunk (see the module docstring)."""
    nodes, elements, groups = _validated(node_positions_m, elements, element_groups)
    _, legend = group_colors(groups)
    stream.log(
        f"{root}/info",
        rr.AnyValues(displacement_scale=float(displacement_scale), n_nodes=len(nodes),
                     n_elements=len(elements)),
        static=True,
    )
    group_index = {g: np.flatnonzero(np.array(groups) == g) for g in legend}
    for group, color in legend.items():
        stream.log(
            f"{root}/elements/{entity_name(group)}",
            rr.LineStrips3D.from_fields(colors=[color], radii=[0.002], labels=None),
            static=True,
        )
    stream.log(f"{root}/nodes", rr.Points3D.from_fields(colors=[[230, 230, 230]], radii=[0.004]),
               static=True)

    if node_displacements_m is None:
        stream.log(f"{root}/nodes", rr.Points3D(nodes), static=True)
        for group, members in group_index.items():
            stream.log(f"{root}/elements/{entity_name(group)}",
                       rr.LineStrips3D(nodes[elements[members]]), static=True)
        return

    times = np.asarray(times_s, dtype=float).reshape(-1)
    motion = np.asarray(node_displacements_m, dtype=float)
    if motion.shape != (len(times), len(nodes), 3):
        raise InputError(
            f"node_displacements_m: expected shape ({len(times)}, {len(nodes)}, 3), got {motion.shape}"
        )
    frames = nodes[None, :, :] + displacement_scale * motion  # (T, N, 3)
    index = [rr.TimeColumn(TIME_TIMELINE, duration=times)]
    stream.send_columns(
        f"{root}/nodes",
        indexes=index,
        columns=rr.Points3D.columns(positions=frames.reshape(-1, 3)).partition([len(nodes)] * len(times)),
    )
    for group, members in group_index.items():
        strips = frames[:, elements[members], :]  # (T, E_g, 2, 3)
        stream.send_columns(
            f"{root}/elements/{entity_name(group)}",
            indexes=index,
            columns=rr.LineStrips3D.columns(strips=strips.reshape(-1, 2, 3)).partition(
                [len(members)] * len(times)
            ),
        )


def log_t8_signals(stream, t_s, displacement_mm, force_N, *, root: str = "human/signals") -> None:
    """T8 anterior displacement (mm) and the applied force (N) against time."""
    log_scalar_series(stream, f"{root}/t8_displacement_mm", t_s, displacement_mm,
                      name="T8 displacement (mm)", color=[31, 119, 180])
    log_scalar_series(stream, f"{root}/force_N", t_s, force_N, name="force at T8 (N)",
                      color=[214, 39, 40])
