"""The elephant trunk rod model in 3D over time, rods coloured by active force.

Contract (plain arrays in, SI units):

- ``log_elephant_trunk(stream, times_s, node_positions_m, rods, rod_family, rod_force_N)``:
  ``times_s`` (T,), ``node_positions_m`` (T, N, 3), ``rods`` (R, 2) node indices,
  ``rod_family`` (R,) labels (muscle families, connective tissue), ``rod_force_N`` (T, R)
  the active (contractile) force per rod. Nodes go to ``elephant/trunk/nodes``; each family
  goes to ``elephant/trunk/rods/<family>`` as two-point strips whose colour follows the force
  on a shared viridis scale from 0 to the largest force in the recording (recorded in
  ``elephant/trunk/info``), so colours compare across families and frames.
- ``log_tip_signals(stream, t_s, tip_position_m)`` logs the tip's x, y, z (m) against time.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.colors import scalar_colors
from trunklab.datagen.viz.series import TIME_TIMELINE, entity_name, log_scalar_series

ROOT = "elephant/trunk"


def log_elephant_trunk(
    stream,
    times_s,
    node_positions_m,
    rods,
    rod_family,
    rod_force_N,
    *,
    root: str = ROOT,
) -> None:
    """Log the rod model over time (see the module docstring)."""
    times = np.asarray(times_s, dtype=float).reshape(-1)
    positions = np.asarray(node_positions_m, dtype=float)
    rods = np.asarray(rods, dtype=np.int64)
    forces = np.asarray(rod_force_N, dtype=float)
    families = np.array([str(f) for f in rod_family])
    n_time = len(times)
    if positions.ndim != 3 or positions.shape[0] != n_time or positions.shape[2] != 3:
        raise InputError(f"node_positions_m: expected shape ({n_time}, N, 3), got {positions.shape}")
    if rods.ndim != 2 or rods.shape[1] != 2 or (rods.size and rods.max() >= positions.shape[1]):
        raise InputError(f"rods: expected (R, 2) indices into {positions.shape[1]} nodes, got {rods.shape}")
    if len(families) != len(rods):
        raise InputError(f"rod_family: {len(families)} labels for {len(rods)} rods")
    if forces.shape != (n_time, len(rods)):
        raise InputError(f"rod_force_N: expected shape ({n_time}, {len(rods)}), got {forces.shape}")

    # Active force is contractile (>= 0); a shared upper bound keeps colours comparable.
    force_max = float(max(np.max(forces, initial=0.0), 1e-12))
    stream.log(f"{root}/info", rr.AnyValues(force_color_min_N=0.0, force_color_max_N=force_max,
                                            n_nodes=positions.shape[1], n_rods=len(rods)), static=True)
    index = [rr.TimeColumn(TIME_TIMELINE, duration=times)]
    stream.log(f"{root}/nodes", rr.Points3D.from_fields(colors=[[200, 200, 200]], radii=[0.01]), static=True)
    stream.send_columns(
        f"{root}/nodes",
        indexes=index,
        columns=rr.Points3D.columns(positions=positions.reshape(-1, 3)).partition([positions.shape[1]] * n_time),
    )
    for family in dict.fromkeys(families):
        members = np.flatnonzero(families == family)
        strips = positions[:, rods[members], :]  # (T, R_f, 2, 3)
        colors = scalar_colors(forces[:, members], 0.0, force_max)  # (T, R_f, 3)
        stream.log(f"{root}/rods/{entity_name(family)}", rr.LineStrips3D.from_fields(radii=[0.005]), static=True)
        stream.send_columns(
            f"{root}/rods/{entity_name(family)}",
            indexes=index,
            columns=rr.LineStrips3D.columns(
                strips=strips.reshape(-1, 2, 3), colors=colors.reshape(-1, 3)
            ).partition([len(members)] * n_time),
        )


def log_tip_signals(stream, t_s, tip_position_m, *, root: str = "elephant/signals") -> None:
    """Tip x, y, z (m) against time; ``tip_position_m`` has shape (T, 3)."""
    tip = np.asarray(tip_position_m, dtype=float)
    if tip.ndim != 2 or tip.shape[1] != 3:
        raise InputError(f"tip_position_m: expected shape (T, 3), got {tip.shape}")
    for axis, color in zip("xyz", ([214, 39, 40], [44, 160, 44], [31, 119, 180])):
        log_scalar_series(stream, f"{root}/tip_{axis}_m", t_s, tip[:, "xyz".index(axis)],
                          name=f"tip {axis} (m)", color=color)
