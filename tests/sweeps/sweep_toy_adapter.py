"""A tiny adapter for framework tests: a damped single-degree-of-freedom oscillator.

m x'' + c x' + k x = F H(t) has the closed-form step response used here, so the framework's
rows can be checked against physics without the full models. Two deliberate failure modes
test "failures are data": damping ratio below 0.05 raises (a stand-in for a solver failure),
mass above 90 kg returns NaN (a stand-in for an instability).
"""

from __future__ import annotations

import math
import time

import numpy as np

from trunklab.datagen.io.schema import TableLayout
from trunklab.sweeps.adapters.base import Adapter, ParameterSpec

N_SERIES = 64
DT_S = 0.01


def step_response_m(t, force_N, stiffness, damping_ratio, mass):
    wn = math.sqrt(stiffness / mass)
    wd = wn * math.sqrt(1.0 - damping_ratio**2)
    decay = np.exp(-damping_ratio * wn * t)
    phase = np.cos(wd * t) + damping_ratio * wn / wd * np.sin(wd * t)
    return force_N / stiffness * (1.0 - decay * phase)


class ToyAdapter(Adapter):
    model = "human"

    def parameter_specs(self):
        return {
            "stiffness_N_per_m": ParameterSpec("stiffness_N_per_m", "spring stiffness", 0, 1e6,
                                               lo_open=True, default=4000.0),
            "damping_ratio": ParameterSpec("damping_ratio", "damping ratio", 0, 1,
                                           hi_open=True, default=0.2),
            "mass_kg": ParameterSpec("mass_kg", "mass", 0, 500, lo_open=True, default=15.0),
        }

    def parse_base(self, table):
        table.done()
        return {}

    def parse_task(self, table):
        task = {"force_levels_N": table.take_floats("force_levels_N", default=[100.0]),
                "delay_s": table.take_float("delay_s", default=0.0)}
        table.done()
        return task

    def parse_outputs(self, table):
        table.done()
        return {}

    def conditions(self, definition):
        return [{"force_max_N": f} for f in definition.task["force_levels_N"]]

    def resolve_inputs(self, definition, columns):
        n = len(columns["sample_id"])
        for name, spec in self.parameter_specs().items():
            columns.setdefault(name, np.full(n, spec.default))
        return columns

    def layout(self, definition):
        return TableLayout(
            model="human",
            inputs={"stiffness_N_per_m": 0, "damping_ratio": 0, "mass_kg": 0, "force_max_N": 0},
            outputs=("peak_displacement_mm", "static_displacement_mm"),
            series={"displacement_mm": N_SERIES},
        )

    def run_shard(self, definition, samples, conditions):
        time.sleep(definition.task["delay_s"])
        return super().run_shard(definition, samples, conditions)

    def simulate_row(self, definition, inputs):
        zeta, mass = inputs["damping_ratio"], inputs["mass_kg"]
        if zeta < 0.05:
            raise RuntimeError("solver did not converge")
        t = np.arange(N_SERIES) * DT_S
        x_mm = 1e3 * step_response_m(t, inputs["force_max_N"], inputs["stiffness_N_per_m"], zeta, mass)
        if mass > 90:
            x_mm = x_mm * np.nan
        peak = inputs["force_max_N"] / inputs["stiffness_N_per_m"] * (
            1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)))
        return {"peak_displacement_mm": 1e3 * peak,
                "static_displacement_mm": 1e3 * inputs["force_max_N"] / inputs["stiffness_N_per_m"],
                "displacement_mm": x_mm}
