"""An adapter whose "model" is the Ishigami function, the standard Sobol' benchmark:
y = sin x1 + a sin² x2 + b x3⁴ sin x1, x_i ~ U(-π, π), with closed-form indices."""

from __future__ import annotations

import math

import numpy as np

from trunklab.datagen.io.schema import TableLayout
from trunklab.sweeps.adapters.base import Adapter, ParameterSpec

A, B = 7.0, 0.1


def ishigami_indices(a=A, b=B):
    """Closed-form first and total Sobol' indices (Ishigami & Homma 1990; Sobol' 1999)."""
    v1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * math.pi**8 * (1 / 18 - 1 / 50)
    var = v1 + v2 + v13
    return {"S1": [v1 / var, v2 / var, 0.0], "ST": [(v1 + v13) / var, v2 / var, v13 / var]}


class IshigamiAdapter(Adapter):
    model = "human"

    def parameter_specs(self):
        return {f"x{i}": ParameterSpec(f"x{i}", "Ishigami input", -math.pi, math.pi, default=0.0)
                for i in (1, 2, 3)}

    def parse_base(self, table):
        table.done()
        return {}

    parse_task = parse_outputs = parse_base

    def conditions(self, definition):
        return [{}]

    def resolve_inputs(self, definition, columns):
        return columns

    def layout(self, definition):
        return TableLayout(model="human", inputs={"x1": 0, "x2": 0, "x3": 0}, outputs=("y",))

    def simulate_row(self, definition, inputs):
        x1, x2, x3 = inputs["x1"], inputs["x2"], inputs["x3"]
        return {"y": np.sin(x1) + A * np.sin(x2) ** 2 + B * x3**4 * np.sin(x1)}
