"""Demo step: the two trunks in 3D over time, from their own models' dynamics.

Contract: ``trunk_views_step(ctx)`` logs

- the human FE trunk of subject P1 (Table 1 of seed 000) answering a 90 N step at T8, from
  ``HumanTrunk.simulate`` (modal projection and Newmark) with every node's motion, nodes and
  elements coloured by group, with the calibrated parameters when the human validation step
  has run; the T8 displacement and the force go beside it as signals;
- the elephant trunk (the default 50-node rod model) in a synthetic bend-and-extend reach of
  the seed-001 kind (``trunklab.datagen.elephant.synthetic``: a smooth muscle programme integrated by
  the batched rod dynamics), rods coloured by active tension; the tip position beside it.

The human motion is recorded at ``RECORD_HZ`` so the recording stays small. The human motion is
magnified so that the T8 excursion shows as ``HUMAN_SHOWN_EXCURSION_M`` (the factor is stored
in ``human/trunk/info``).
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.demo.steps import DemoContext

RECORD_HZ = 100.0
HUMAN_SUBJECT = "P1"
HUMAN_FORCE_N = 90.0  # the lowest load case of Table 2
HUMAN_N_MODES = 24
HUMAN_SHOWN_EXCURSION_M = 0.15
ELEPHANT_DURATION_S = 2.0


def human_step_response(parameters=None, force_max_N: float = HUMAN_FORCE_N, duration_s: float = 2.0,
                        rise_time_s: float | None = None, fs_hz: float | None = None):
    """The FE trunk of ``HUMAN_SUBJECT`` answering a step at T8, with every node's motion."""
    from trunklab.datagen.human import HumanTrunk, TrunkParameters, step_force
    from trunklab.datagen.human.anthropometry import subject_anthropometry

    options = {k: v for k, v in (("rise_time_s", rise_time_s), ("fs_hz", fs_hz)) if v is not None}
    t_s, force_N = step_force(force_max_N, duration_s=duration_s, **options)
    trunk = HumanTrunk(subject_anthropometry(HUMAN_SUBJECT), parameters or TrunkParameters(),
                       n_modes=HUMAN_N_MODES)
    return trunk, trunk.simulate(force_N, dt_s=float(t_s[1] - t_s[0]), keep_nodes=True)


def _log_human(ctx: DemoContext) -> dict:
    from trunklab.datagen.viz.human import log_human_trunk, log_t8_signals

    # Calibrated parameters when the validation step has calibrated the subject (cached in
    # this process); otherwise the nominal model, said so in the summary.
    parameters, source = None, "nominal"
    if ctx.artifacts.get("calibration") is not None:
        from trunklab.datagen.human import calibrated_parameters

        parameters, source = calibrated_parameters(HUMAN_SUBJECT), "calibrated to Table 2"
    trunk, response = human_step_response(parameters)
    motion = response.node_displacement_m  # (n_t, n_nodes, 3)
    dt_s = float(response.t_s[1] - response.t_s[0])
    keep = slice(None, None, max(1, int(round(1.0 / (RECORD_HZ * dt_s)))))
    t8_m = response.t8_displacement_m
    scale = HUMAN_SHOWN_EXCURSION_M / max(float(np.max(np.abs(t8_m))), 1e-12)
    log_human_trunk(ctx.stream, trunk.node_positions_m, trunk.elements, trunk.element_group,
                    times_s=response.t_s[keep], node_displacements_m=motion[keep], displacement_scale=scale)
    log_t8_signals(ctx.stream, response.t_s, 1000.0 * t8_m, response.force_N)
    return {"subject": HUMAN_SUBJECT, "parameters": source, "force_N": HUMAN_FORCE_N,
            "n_nodes": int(trunk.n_nodes), "n_elements": int(trunk.n_elements),
            "t8_final_displacement_mm": float(1000.0 * t8_m[-1]),
            "t8_peak_displacement_mm": float(1000.0 * np.max(t8_m)), "displacement_scale": scale}


def _log_elephant(ctx: DemoContext) -> dict:
    from trunklab.datagen.elephant.synthetic import generate_reaching_trials
    from trunklab.datagen.elephant.trunk import ElephantTrunk
    from trunklab.datagen.viz.elephant import log_elephant_trunk, log_tip_signals

    trunk = ElephantTrunk()
    # Two synthetic reaches of seed 001's kind (the generator alternates bend "B" and
    # bend-and-extend "BE" programmes); the second is the bend-and-extend one.
    _, truth = generate_reaching_trials(2, ctx.seed, trunk=trunk, duration_range_s=(ELEPHANT_DURATION_S,) * 2,
                                        progress=ctx.progress)
    k = 1
    t_s, positions = truth.t_s[k], truth.positions_m[k]
    tension = trunk.rod_tensions(truth.segment_forces_N[k])  # (n_t, R), muscles only pull
    log_elephant_trunk(ctx.stream, t_s, positions, trunk.rods, trunk.rod_family, tension)
    log_tip_signals(ctx.stream, t_s, positions[:, -1, :])
    tip_travel = float(np.linalg.norm(positions[-1, -1] - positions[0, -1]))
    return {"movement": truth.intended_class[k], "n_nodes": int(trunk.n_nodes), "n_rods": int(len(trunk.rods)),
            "tip_travel_m": tip_travel, "max_active_tension_N": float(tension.max())}


def trunk_views_step(ctx: DemoContext) -> dict:
    return {"human": _log_human(ctx), "elephant": _log_elephant(ctx)}
