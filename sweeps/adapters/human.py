"""Sweep adapter of the human trunk beam-FE model (``trunklab.datagen.human``, seed 000).

Each sample is one person (anthropometrics, stiffness, mass, damping, effect strengths);
each condition is one force level of ``[task] force_levels_N`` (or a single condition when
``force_max_N`` is itself swept). All conditions of a sample run as one batched
``HumanTrunk.simulate`` call, and each T8 response goes through ``identify_response``, the
same identification the experiment's data goes through (d0, K, M, ω_n, ω_d, ε of Table 2).

Series are sampled at ``sample_rate_Hz`` for ``duration_s`` (2 s at 2 kHz: 4000 samples,
t = k / fs for k = 0..n-1), then every ``decimate``-th sample is kept.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.schema import STATUS_FAILED, STATUS_OK, STATUS_UNSTABLE, TableLayout
from trunklab.sweeps.adapters.base import Adapter, failed_row
from trunklab.sweeps.adapters.effect_specs import effect_columns, effect_specs, effects_of
from trunklab.sweeps.adapters.human_inputs import HUMAN_PARAMETERS, NUMERIC_INPUTS, SPECS, SUBJECT_NAMES, resolve

FEATURES = (("d0_m", "d0_mm", 1e3), ("K_N_per_m", "K_N_per_m", 1.0), ("M_kg", "M_kg", 1.0),
            ("wn_Hz", "wn_Hz", 1.0), ("wd_Hz", "wd_Hz", 1.0),
            ("damping_ratio", "damping_ratio_identified", 1.0))
SERIES = ("t8_displacement_mm", "force_N")
RUNAWAY_M = 1.0  # a T8 displacement of a metre is no longer a small-displacement response
# "population_basis": the reduced-basis eigen-solve of trunklab.datagen.human.population_basis (exact
# solve outside its box); "exact": the sparse shift-invert solve of every subject.
MODAL_SOLVERS = ("population_basis", "exact")
#: The FE has about 800 degrees of freedom; a few hundred modes is already past any use (the
#: step response converges by 20), and more would leave every row failed.
MAX_N_MODES = 200


class HumanAdapter(Adapter):
    model = "human"

    def parameter_specs(self):
        return {**{p.name: p for p in HUMAN_PARAMETERS}, **effect_specs("human")}

    def parse_base(self, table):
        subject = table.take_str("subject", default=None, choices=SUBJECT_NAMES)
        base = {"subject": subject, "calibrated": table.take_bool("calibrated", default=True),
                "sex": table.take_str("sex", default="male", choices=("male", "female")),
                "n_modes": table.take_int("n_modes", default=20, minimum=1, maximum=MAX_N_MODES),
                "modal_solver": table.take_str("modal_solver", default="population_basis",
                                               choices=MODAL_SOLVERS)}
        for key in ("age_y", "mass_kg", "height_cm"):
            value = table.take_float(key, default=None)
            spec = SPECS[key]
            if value is not None and not spec.contains(value, value):
                raise table.error(key, f"{value:g} is outside the physical range {spec.range_text()}")
            base[key] = value
        table.done()
        return base

    def parse_task(self, table):
        task = {
            "force_levels_N": table.take_floats("force_levels_N", default=[90.0, 100.0, 120.0]),
            "profile": table.take_str("profile", default="step", choices=("step", "half_sine")),
            "pulse_s": table.take_float("pulse_s", default=0.2),
            "duration_s": table.take_float("duration_s", default=2.0),
            "sample_rate_Hz": table.take_float("sample_rate_Hz", default=2000.0),
            "decimate": table.take_int("decimate", default=1, minimum=1),
        }
        if any(not 0 < f <= 2000 for f in task["force_levels_N"]):
            raise table.error("force_levels_N", "every force level must lie in (0, 2000] N")
        if not 0.1 <= task["duration_s"] <= 20:
            raise table.error("duration_s", f"must lie in [0.1, 20] s, got {task['duration_s']}")
        if not 100 <= task["sample_rate_Hz"] <= 20000:
            raise table.error("sample_rate_Hz", "must lie in [100, 20000] Hz")
        if not 0 < task["pulse_s"] < task["duration_s"]:
            raise table.error("pulse_s", "must lie in (0, duration_s)")
        if self.n_samples_raw(task) % task["decimate"]:
            raise table.error("decimate", f"must divide the {self.n_samples_raw(task)} samples "
                              "of duration_s × sample_rate_Hz")
        task["explicit_levels"] = table.has("force_levels_N")
        table.done()
        return task

    @staticmethod
    def n_samples_raw(task) -> int:
        return int(round(task["duration_s"] * task["sample_rate_Hz"]))

    def parse_outputs(self, table):
        out = {"scalars": table.take_bool("scalars", default=True),
               "series": table.take_strs("series", default=list(SERIES)),
               "all_nodes": table.take_bool("all_nodes", default=False),
               "all_nodes_decimate": table.take_int("all_nodes_decimate", default=20, minimum=1)}
        for name in out["series"]:
            if name not in SERIES:
                raise table.error("series", f"unknown series {name!r}; known: {', '.join(SERIES)}")
        table.done()
        return out

    def conditions(self, definition):
        if "force_max_N" in dict(definition.parameters):
            if definition.task["explicit_levels"]:
                raise InputError(f"{definition.path.rsplit('/', 1)[-1]}: task.force_levels_N: "
                                 "force_max_N is swept; remove force_levels_N")
            return [{}]
        return [{"force_max_N": f} for f in definition.task["force_levels_N"]]

    def resolve_inputs(self, definition, columns):
        return resolve(definition, columns)

    def layout(self, definition):
        inputs = {name: 0 for name in NUMERIC_INPUTS}
        inputs.update({name: 0 for name in effect_columns(definition)})
        outputs = definition.outputs
        n_t = self.n_samples_raw(definition.task) // definition.task["decimate"]
        series = {name: n_t for name in outputs["series"]}
        if outputs["all_nodes"]:
            series["node_displacement_mm"] = self._n_node_values(definition)
        scalars = tuple(name for _, name, _ in FEATURES) + ("static_stiffness_N_per_m",)
        return TableLayout(model="human", labels=("subject",), inputs=inputs,
                           outputs=scalars if outputs["scalars"] else (), series=series)

    def _n_node_values(self, definition) -> int:
        n_t = -(-self.n_samples_raw(definition.task) // definition.outputs["all_nodes_decimate"])
        return n_t * self._trunk(definition, self._base_row(definition)).n_nodes * 3

    def _base_row(self, definition) -> dict:
        from trunklab.sweeps.adapters.human_inputs import base_values

        return base_values(definition.base, definition.base["subject"])

    def configuration(self, definition):
        return {**super().configuration(definition), "dt_s": 1.0 / definition.task["sample_rate_Hz"]}

    # -- running ---------------------------------------------------------------------------
    def _trunk(self, definition, row: dict):
        from trunklab.datagen.effects import make_effect
        from trunklab.datagen.human import Anthropometry, HumanTrunk, TrunkParameters

        person = Anthropometry(row["age_y"], row["mass_kg"], row["height_cm"], definition.base["sex"])
        params = TrunkParameters(row["stiffness_scale"], row["mass_scale"], row["damping_ratio"])
        strengths = [(c, row[c]) for c in effect_columns(definition) if c in row]
        return HumanTrunk(person, params, effects=effects_of("human", strengths, make_effect),
                          n_modes=definition.base["n_modes"], modal_solver=self._modal_solver(definition))

    @staticmethod
    def _modal_solver(definition):
        if definition.base.get("modal_solver", "population_basis") == "exact":
            return None
        from trunklab.datagen.human.population_basis import ReducedBasisModes

        return ReducedBasisModes()

    def warm(self, definition) -> None:
        solver = self._modal_solver(definition)
        if solver is not None:
            solver.warm(definition.base["sex"])

    def _force(self, task, force_max_N, rise_time_s):
        from trunklab.datagen.human import half_sine_force, step_force

        n = self.n_samples_raw(task)
        if task["profile"] == "step":
            t, f = step_force(force_max_N, task["duration_s"], rise_time_s, task["sample_rate_Hz"])
        else:
            t, f = half_sine_force(force_max_N, task["pulse_s"], task["duration_s"],
                                   fs_hz=task["sample_rate_Hz"])
        return t[:n], f[:n]

    def run_shard(self, definition, samples, conditions):
        rows = []
        for sample in samples:
            keyed = [{**sample, **c, "condition_id": i} for i, c in enumerate(conditions)]
            try:
                rows += self._run_sample(definition, keyed)
            except Exception as exc:  # noqa: BLE001 - a bad sample is a row, not a crash
                rows += [failed_row(keys, exc) for keys in keyed]
        return rows

    def _run_sample(self, definition, keyed: list[dict]) -> list[dict]:
        from trunklab.datagen.human import identify_response

        task, outputs = definition.task, definition.outputs
        trunk = self._trunk(definition, keyed[0])
        t, _ = self._force(task, 1.0, keyed[0]["rise_time_s"])
        forces = np.stack([self._force(task, k["force_max_N"], k["rise_time_s"])[1] for k in keyed])
        response = trunk.simulate(forces, dt_s=1.0 / task["sample_rate_Hz"],
                                  keep_nodes=outputs["all_nodes"])
        step = task["decimate"]
        rows = []
        for b, keys in enumerate(keyed):
            x_m = response.t8_displacement_m[b]
            if not np.all(np.isfinite(x_m)) or np.max(np.abs(x_m)) > RUNAWAY_M:
                rows.append({**keys, "status": STATUS_UNSTABLE,
                             "reason": "non-finite or runaway T8 displacement"})
                continue
            row = {**keys, "status": STATUS_OK, "reason": None}
            series = {"t8_displacement_mm": 1e3 * x_m[::step], "force_N": forces[b][::step]}
            row.update({k: v for k, v in series.items() if k in outputs["series"]})
            if outputs["all_nodes"]:
                nodes = response.node_displacement_m[b][:: outputs["all_nodes_decimate"]]
                row["node_displacement_mm"] = 1e3 * nodes.reshape(-1)
            if outputs["scalars"]:
                row["static_stiffness_N_per_m"] = trunk.static_t8_stiffness_N_per_m
                try:
                    features = identify_response(t, x_m, forces[b], uniform_time=True).as_dict()
                except (InputError, ValueError, FloatingPointError) as exc:
                    row.update(status=STATUS_FAILED, reason=f"identification: {exc}")
                else:
                    row.update({col: scale * features[key] for key, col, scale in FEATURES})
            rows.append(row)
        return rows
