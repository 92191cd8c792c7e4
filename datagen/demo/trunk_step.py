"""Demo step: the two trunks in 3D over time, from their own models' dynamics.

Contract: ``trunk_views_step(ctx)`` logs

- the human FE trunk of subject P1 (Table 1 of seed 000) answering a 90 N step at T8: the
  model's lowest modes, each integrated by the Newmark recursion of
  :mod:`datagen.human.newmark` with its Rayleigh damping ratio, superposed into the motion of
  every node (modal projection, as in the paper), with nodes and elements coloured by group;
  the T8 displacement and the force go beside it as signals;
- the elephant trunk (the default 50-node rod model) curling ventrally as the longitudinal
  muscles' tension difference ramps up from base to tip, integrated by the batched rod
  dynamics, rods coloured by active tension; the tip position goes beside it.

Motions are recorded at ``RECORD_HZ`` so the recording stays small. The human motion is
magnified so that the T8 excursion shows as ``HUMAN_SHOWN_EXCURSION_M`` (the factor is stored
in ``human/trunk/info``).
"""

from __future__ import annotations

import numpy as np

from datagen.demo.steps import DemoContext

RECORD_HZ = 100.0
HUMAN_SUBJECT = "P1"
HUMAN_FORCE_N = 90.0  # the lowest load case of Table 2
HUMAN_N_MODES = 24
HUMAN_SHOWN_EXCURSION_M = 0.15
ELEPHANT_DURATION_S = 2.0
ELEPHANT_BEND_FORCE_N = 1500.0  # tip dF_L at the end of the ramp (ventral minus dorsal)


def human_node_motion(anthropometry, force_N: np.ndarray, dt_s: float, damping_ratio: float,
                      n_modes: int = HUMAN_N_MODES) -> np.ndarray:
    """Node translations (n_t, n_nodes, 3) in metres under ``force_N`` at T8 (anterior)."""
    from datagen.human.beam import DOF_PER_NODE
    from datagen.human.newmark import modal_newmark_filter
    from datagen.human.structure import (dominant_mode, modal_damping_ratios, rayleigh_damping,
                                         trunk_modes, trunk_structure)

    structure = trunk_structure(anthropometry)
    modes = trunk_modes(anthropometry, 1.0, n_modes)
    omega = modes.omega_rad_s
    alpha, beta = rayleigh_damping(damping_ratio, omega[dominant_mode(modes, structure.t8_dof)])
    zeta = modal_damping_ratios(alpha, beta, omega)
    # Unit-mass modal equations: q_j'' + 2 ζ_j ω_j q_j' + ω_j² q_j = φ_j(T8) F(t).
    q = modal_newmark_filter(omega, zeta, force_N, dt_s, participation=modes.shapes[structure.t8_dof])
    free_motion = modes.shapes @ q  # (n_free, n_t)
    n_nodes = structure.topology.n_nodes
    full = np.zeros((n_nodes * DOF_PER_NODE, free_motion.shape[1]))
    full[structure.free_dofs] = free_motion
    return full.reshape(n_nodes, DOF_PER_NODE, -1)[:, :3, :].transpose(2, 0, 1)


def _log_human(ctx: DemoContext) -> dict:
    from datagen.human.anthropometry import subject_anthropometry
    from datagen.human.excitation import step_force
    from datagen.human.parameters import TrunkParameters
    from datagen.human.structure import trunk_structure
    from datagen.viz.human import log_human_trunk, log_t8_signals

    anthropometry = subject_anthropometry(HUMAN_SUBJECT)
    t_s, force_N = step_force(HUMAN_FORCE_N)
    dt_s = float(t_s[1] - t_s[0])
    motion = human_node_motion(anthropometry, force_N, dt_s, TrunkParameters().damping_ratio)
    topology = trunk_structure(anthropometry).topology
    keep = slice(None, None, max(1, int(round(1.0 / (RECORD_HZ * dt_s)))))
    t8_m = motion[:, topology.t8_node, 1]  # y is anterior
    scale = HUMAN_SHOWN_EXCURSION_M / max(float(np.max(np.abs(t8_m))), 1e-12)
    log_human_trunk(ctx.stream, topology.node_positions_m, topology.elements, topology.element_group,
                    times_s=t_s[keep], node_displacements_m=motion[keep], displacement_scale=scale)
    log_t8_signals(ctx.stream, t_s, 1000.0 * t8_m, force_N)
    return {"subject": HUMAN_SUBJECT, "force_N": HUMAN_FORCE_N, "n_nodes": int(topology.n_nodes),
            "n_elements": int(len(topology.elements)), "t8_final_displacement_mm": float(1000.0 * t8_m[-1]),
            "t8_peak_displacement_mm": float(1000.0 * np.max(t8_m)), "displacement_scale": scale}


def _log_elephant(ctx: DemoContext) -> dict:
    from datagen.elephant.dynamics import CONTROL_HZ, simulate_batch
    from datagen.elephant.trunk import ElephantTrunk
    from datagen.viz.elephant import log_elephant_trunk, log_tip_signals

    trunk = ElephantTrunk()
    n_ctrl = int(round(ELEPHANT_DURATION_S * CONTROL_HZ)) + 1
    ramp = np.clip(np.linspace(0.0, ELEPHANT_DURATION_S, n_ctrl) / (0.5 * ELEPHANT_DURATION_S), 0.0, 1.0)
    along = np.linspace(0.3, 1.0, trunk.n_segments)  # bending grows towards the tip
    forces = np.zeros((1, n_ctrl, trunk.n_segments, 3))
    forces[0, :, :, 0] = -ELEPHANT_BEND_FORCE_N * ramp[:, None] * along[None, :]  # ventral > dorsal
    forces[0, :, :, 1] = 0.6 * ELEPHANT_BEND_FORCE_N * ramp[:, None]  # co-contraction keeps both pulling
    run = simulate_batch(trunk, forces, ELEPHANT_DURATION_S, record_hz=RECORD_HZ, progress=ctx.progress)
    positions = run.positions_m[0]
    log_elephant_trunk(ctx.stream, run.t_s, positions, trunk.rods, trunk.rod_family, run.active_tension_N[0])
    log_tip_signals(ctx.stream, run.t_s, positions[:, -1, :])
    tip_travel = float(np.linalg.norm(positions[-1, -1] - positions[0, -1]))
    return {"n_nodes": int(trunk.n_nodes), "n_rods": int(len(trunk.rods)), "tip_travel_m": tip_travel,
            "max_active_tension_N": float(run.active_tension_N.max())}


def trunk_views_step(ctx: DemoContext) -> dict:
    return {"human": _log_human(ctx), "elephant": _log_elephant(ctx)}
