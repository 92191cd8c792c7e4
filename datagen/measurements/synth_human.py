"""Synthetic human step-response measurements with a hidden effect and instrument noise.

The protocol copies seed 000's: a force perturbation at T8 directed to the sternum, the
T8 displacement by laser and the force by load cell, sampled at 2 kHz for 2 s. The force
is a push-and-release: it rises to F_max along a raised-cosine ramp of ``rise_s`` from
``onset_s``, holds, and falls back the same way at ``release_s``, so each record holds a
step response (overshoot, ringing) and a free decay (whose envelope tells viscous from dry
friction). Five force levels bracket the paper's 90/100/120 N.

The truth (hidden effect, strength, parameters, noise, seed) is returned separately; the
writer puts it in its own file and never in the measurement table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from trunklab.datagen.effects import Effect
from trunklab.datagen.measurements.hidden import as_effects, truth_fields
from trunklab.datagen.measurements.noise import NoiseModel


@dataclass(frozen=True)
class HumanProtocol:
    force_levels_N: tuple[float, ...] = (60.0, 80.0, 100.0, 120.0, 140.0)
    duration_s: float = 2.0
    sample_rate_hz: float = 2000.0
    onset_s: float = 0.1
    rise_s: float = 0.03
    release_s: float = 1.1


def push_release_force(protocol: HumanProtocol, force_max_N: float) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and applied force (N) of one trial."""
    n = int(round(protocol.duration_s * protocol.sample_rate_hz))
    t = np.arange(n) / protocol.sample_rate_hz

    def ramp(t0):
        phase = np.clip((t - t0) / protocol.rise_s, 0.0, 1.0)
        return 0.5 * (1.0 - np.cos(np.pi * phase))

    return t, force_max_N * (ramp(protocol.onset_s) - ramp(protocol.release_s))


def synthesize_human(
    hidden: "Effect | tuple[Effect, ...] | None",
    noise: NoiseModel,
    seed: int,
    subject: str = "P1",
    protocol: HumanProtocol = HumanProtocol(),
    params=None,
) -> tuple[pd.DataFrame, dict]:
    """(measurement table in the docs/diagnosis.md schema, truth dict).

    ``params``: the true :class:`~trunklab.datagen.human.parameters.TrunkParameters`; by default the
    subject's calibration to Table 2.
    """
    from trunklab.datagen.human import SUBJECTS, HumanTrunk, calibrated_parameters

    rng = np.random.default_rng(seed)
    anthropometry = SUBJECTS[subject]
    params = calibrated_parameters(subject) if params is None else params
    effects = as_effects(hidden)
    trunk = HumanTrunk(anthropometry, params, effects=effects)
    forces = []
    for level in protocol.force_levels_N:
        t, force = push_release_force(protocol, level)
        forces.append(force)
    forces = np.stack(forces)
    response = trunk.simulate(forces, 1.0 / protocol.sample_rate_hz)
    displacement = np.asarray(response.t8_displacement_m).reshape(forces.shape)
    frames = []
    for k, level in enumerate(protocol.force_levels_N):
        measured_force = forces[k] + rng.normal(0.0, noise.load_cell_sd_N, t.size)
        measured_disp = displacement[k] + rng.normal(0.0, noise.laser_sd_m, t.size)
        frames.append(pd.DataFrame({
            "subject": subject, "trial": f"F{level:g}", "age_y": anthropometry.age_y,
            "mass_kg": anthropometry.mass_kg, "height_cm": anthropometry.height_cm,
            "force_max_N": level, "t_s": t, "force_N": measured_force,
            "displacement_mm": measured_disp * 1e3,
        }))
    truth = {
        "model": "human", "subject": subject, "seed": seed,
        **truth_fields(effects),
        "parameters": {"stiffness_scale": params.stiffness_scale, "mass_scale": params.mass_scale,
                       "damping_ratio": params.damping_ratio},
        "noise": noise.as_dict(),
        "protocol": {"force_levels_N": list(protocol.force_levels_N),
                     "duration_s": protocol.duration_s, "sample_rate_hz": protocol.sample_rate_hz},
    }
    return pd.concat(frames, ignore_index=True), truth
