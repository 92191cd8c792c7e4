"""Sweep adapter of the elephant rod model (``trunklab.datagen.elephant``, seed 001).

Each sample is one commanded force programme (see :mod:`trunklab.sweeps.adapters.elephant_programme`)
plus a stiffness and effect configuration; each condition is one stiffness case (the
``[[task.stiffness_cases]]`` tables, Table S1-style region moduli, or the sample's own base
modulus and gradient). Rows whose trunks share a time step and bulk modulus are simulated in
one ``simulate_batch`` call, each on its own trunk's stiffness and damping (a row's numbers
do not depend on its batch); that is where the model is fast. A batch that raises is rerun
trunk by trunk, then sample by sample, so that only the bad sample becomes a ``failed`` row.

Time step: a trunk's own stable explicit step, never longer than the uniform 1e6 Pa trunk's
(``trunklab.datagen.elephant.dynamics.capped_time_step``, which says why; the diagnosis uses it too).

Per process, each trunk (moduli, gradient, effects) is built once with its time step and its
rest equilibrium (:func:`_prepared`); :meth:`ElephantAdapter.warm` builds the sample-independent
ones before a local pool forks, so its workers inherit them. Outputs are computed for a whole
batch at once from one contiguous copy of the recorded positions.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from trunklab.datagen.elephant.geometry import NODES_PER_SECTION
from trunklab.datagen.io.schema import TableLayout
from trunklab.sweeps.adapters.base import Adapter, ParameterSpec, SimulationUnstable, failed_row, ok_row
from trunklab.sweeps.adapters.effect_specs import PREFIX, effect_columns, effect_specs, effects_of
from trunklab.sweeps.adapters.elephant_programme import (
    N_SEGMENTS, final_forces, force_programme, modulus_profile, segment_moduli,
)

FORCE_LISTS = ("delta_force_longitudinal_N", "mean_force_longitudinal_N", "force_radial_N")
REGION_COLUMNS = ("youngs_modulus_proximal_Pa", "youngs_modulus_middle_Pa", "youngs_modulus_distal_Pa")
TIP_SERIES = ("tip_x_m", "tip_z_m")
SCALAR_OUTPUTS = ("tip_final_x_m", "tip_final_z_m", "volume_m3", "volume_change_max_rel")
# Per-segment shape of the final frame: the signed in-plane curvature (> 0 dorsal, the one
# the laws and surrogates use), the unsigned norm of seed 001's Eq. 2, and the length.
SHAPE_OUTPUTS = ("curvature_signed_deg_per_m", "curvature_deg_per_m", "segment_length_m")
# A segment shorter than half or longer than twice its rest length means a collapsed or torn
# truss: the axial-rod model has left the regime it stands for, so the row is not ok.
SEGMENT_STRETCH_LIMITS = (0.5, 2.0)
N_NODES = 10 * NODES_PER_SECTION  # ten cross-sections (trunklab.datagen.elephant.geometry)
_E_MAX_PA = 1.0e9
_PARAMETERS = (
    ParameterSpec("youngs_modulus_base_Pa", "Young's modulus at the base (Pa)", 0, _E_MAX_PA,
                  lo_open=True, default=1.0e6),
    ParameterSpec("stiffness_gradient", "E_tip = (1 - g) E_base, linear in arc length", 0, 0.95,
                  default=0.0),
    ParameterSpec("bend_force_base_N", "ΔF_L (dorsal - ventral) at segment 1 (N)", -5000, 5000,
                  default=0.0),
    ParameterSpec("bend_force_tip_N", "ΔF_L (dorsal - ventral) at segment 9 (N)", -5000, 5000,
                  default=0.0),
    ParameterSpec("shortening_force_N", "F_mL, mean longitudinal force (N)", 0, 5000, default=0.0),
    ParameterSpec("radial_force_N", "F_R, radial force (N)", 0, 5000, default=0.0),
    ParameterSpec("reach_duration_s", "time to reach the final forces (s)", 0, 30, lo_open=True,
                  default=1.5),
)


class ElephantAdapter(Adapter):
    model = "elephant"

    def parameter_specs(self):
        return {**{p.name: p for p in _PARAMETERS}, **effect_specs("elephant")}

    def parse_base(self, table):
        table.done()  # one trunk: the seed's 1.85 m, 100 kg geometry
        return {}

    def parse_task(self, table):
        duration = table.take_float("duration_s", default=2.0)
        if not 0 < duration <= 30:
            raise table.error("duration_s", f"must lie in (0, 30] s, got {duration}")
        record_hz = table.take_float("record_hz", default=100.0)
        if not 1 <= record_hz <= 1000 or 100.0 % record_hz and record_hz % 100.0:
            raise table.error("record_hz", f"must divide or be a multiple of 100 Hz, in [1, 1000]; "
                              f"got {record_hz}")
        cases = [self._parse_case(c) for c in table.take_tables("stiffness_cases")]
        table.done()
        names = [c["name"] for c in cases]
        if len(set(names)) != len(names):
            raise table.error("stiffness_cases", "case names must be unique")
        if not cases:
            cases = [{"name": "sampled", "youngs_modulus_Pa": None, "apply_gradient": True}]
        return {"duration_s": duration, "record_hz": record_hz, "stiffness_cases": cases}

    @staticmethod
    def _parse_case(table) -> dict:
        name = table.take_str("name")
        modulus = table.take_any("youngs_modulus_Pa", None)
        if modulus is None:
            regions = None
        elif isinstance(modulus, list):
            regions = table.take_floats("youngs_modulus_Pa", length=3)
        else:
            regions = (table.take_float("youngs_modulus_Pa"),) * 3
        if regions is not None and not all(0 < e <= _E_MAX_PA for e in regions):
            raise table.error("youngs_modulus_Pa", f"every modulus must lie in (0, {_E_MAX_PA:g}] Pa, "
                              f"got {list(regions)}")
        apply_gradient = table.take_bool("apply_gradient", default=regions is None)
        table.done()
        return {"name": name, "youngs_modulus_Pa": regions, "apply_gradient": apply_gradient}

    def parse_outputs(self, table):
        scalars = table.take_bool("scalars", default=True)
        series = table.take_strs("series", default=list(TIP_SERIES))
        for name in series:
            if name not in TIP_SERIES:
                raise table.error("series", f"unknown series {name!r}; known: {', '.join(TIP_SERIES)}")
        all_nodes = table.take_bool("all_nodes", default=False)
        table.done()
        return {"scalars": scalars, "series": tuple(series), "all_nodes": all_nodes}

    def conditions(self, definition):
        return [{"stiffness_case": c["name"]} for c in definition.task["stiffness_cases"]]

    def resolve_inputs(self, definition, columns):
        n = len(columns["sample_id"])
        for spec in _PARAMETERS:
            columns.setdefault(spec.name, np.full(n, spec.default))
        columns.update(final_forces(columns["bend_force_base_N"], columns["bend_force_tip_N"],
                                    columns["shortening_force_N"], columns["radial_force_N"]))
        return columns

    def n_records(self, definition) -> int:
        task = definition.task
        return int(round(task["duration_s"] * task["record_hz"])) + 1

    def layout(self, definition):
        inputs = {p.name: 0 for p in _PARAMETERS}
        inputs.update({name: 0 for name in effect_columns(definition)})
        inputs.update({name: N_SEGMENTS for name in FORCE_LISTS})
        inputs.update({name: 0 for name in REGION_COLUMNS})
        inputs["stiffness_gradient_applied"] = 0
        inputs["youngs_modulus_segment_Pa"] = N_SEGMENTS
        outputs = definition.outputs
        series = {}
        if outputs["scalars"]:
            series.update({name: N_SEGMENTS for name in SHAPE_OUTPUTS})
        n_t = self.n_records(definition)
        series.update({name: n_t for name in outputs["series"]})
        if outputs["all_nodes"]:
            series["node_positions_m"] = n_t * N_NODES * 3
        return TableLayout(model="elephant", labels=("stiffness_case",), inputs=inputs,
                           outputs=SCALAR_OUTPUTS if outputs["scalars"] else (), series=series)

    def configuration(self, definition):
        from trunklab.datagen.elephant.trunk import ElephantTrunk

        trunk = ElephantTrunk()
        return {**super().configuration(definition), "n_nodes": trunk.n_nodes,
                "length_m": trunk.length_m, "total_mass_kg": trunk.total_mass_kg,
                "control_hz": 100.0}

    def warm(self, definition) -> None:
        """Build the trunks that do not depend on the sample (a case with its own moduli and no
        gradient, every effect strength fixed), with their step and rest equilibrium."""
        from trunklab.sweeps.distributions import Fixed

        fixed = {PREFIX + n: s for n, s in definition.effects}
        fixed.update({n: d.value for n, d in definition.parameters if isinstance(d, Fixed)})
        columns = effect_columns(definition)
        if not all(c in fixed for c in columns):
            return  # a swept strength: every sample has its own trunk
        effects = tuple((c, float(fixed[c])) for c in columns)
        for case in definition.task["stiffness_cases"]:
            if case["youngs_modulus_Pa"] is None or case["apply_gradient"]:
                continue
            prepared = _prepared(tuple(float(e) for e in case["youngs_modulus_Pa"]), 0.0, effects)
            prepared.time_step(definition.task["record_hz"])
            # Every programme starts from rest (its weight is 0 at t = 0): zero tensions.
            prepared.equilibrium(np.zeros(prepared.trunk.topology.n_rods))

    # -- running ---------------------------------------------------------------------------
    def _stiffness(self, case: dict, sample: dict) -> tuple[tuple[float, ...], float]:
        regions = case["youngs_modulus_Pa"] or (sample["youngs_modulus_base_Pa"],) * 3
        gradient = sample["stiffness_gradient"] if case["apply_gradient"] else 0.0
        return tuple(float(e) for e in regions), float(gradient)

    def run_shard(self, definition, samples, conditions):
        cases = {c["name"]: c for c in definition.task["stiffness_cases"]}
        groups: dict[tuple, list[dict]] = {}
        for sample in samples:
            for condition_id, condition in enumerate(conditions):
                case = cases[condition["stiffness_case"]]
                regions, gradient = self._stiffness(case, sample)
                keys = {**sample, **condition, "condition_id": condition_id,
                        **dict(zip(REGION_COLUMNS, regions)),
                        "stiffness_gradient_applied": gradient,
                        "youngs_modulus_segment_Pa": tuple(segment_moduli(regions, gradient))}
                effects = tuple((n, sample[n]) for n in effect_columns(definition))
                groups.setdefault((regions, gradient, effects), []).append(keys)
        # Trunks with the same step and bulk modulus share one simulate_batch call (each row
        # keeps its own stiffness and damping); the step of a row never depends on its batch.
        batches: dict[tuple, list] = {}
        done = {}
        for key, rows in groups.items():
            try:
                prepared = _prepared(*key)
                batch = (prepared.time_step(definition.task["record_hz"]), prepared.trunk.bulk_modulus_Pa)
            except Exception as exc:  # noqa: BLE001 - a trunk that cannot be built fails its rows
                done.update({(k["sample_id"], k["condition_id"]): failed_row(k, exc) for k in rows})
                continue
            batches.setdefault(batch, []).append((prepared, rows))
        for members in batches.values():
            rows = [keys for _, member_rows in members for keys in member_rows]
            for keys, row in zip(rows, self._run_batch(definition, members)):
                done[(keys["sample_id"], keys["condition_id"])] = row
        return [done[k] for k in sorted(done)]

    def _run_batch(self, definition, members: list) -> list[dict]:
        """Rows of ``members`` ((prepared trunk, rows) pairs) in one call; if it raises, each
        trunk alone, then each row alone, so that only the bad sample becomes a failed row."""
        rows = [keys for _, member_rows in members for keys in member_rows]
        try:
            outputs = self._simulate(definition, [p for p, member_rows in members for _ in member_rows],
                                     rows)
        except Exception as exc:  # noqa: BLE001 - isolate the failing sample below
            if len(rows) == 1:
                return [failed_row(rows[0], exc)]
            if len(members) > 1:
                return [r for m in members for r in self._run_batch(definition, [m])]
            return [r for keys in rows for r in self._run_batch(definition, [(members[0][0], [keys])])]
        result = []
        for keys, out in zip(rows, outputs):
            result.append(failed_row(keys, out) if isinstance(out, Exception) else ok_row(keys, out))
        return result

    def _simulate(self, definition, prepared: list, rows) -> list:
        """One ``simulate_batch`` call: row b on the trunk of ``prepared[b]`` (all of one step)."""
        from trunklab.datagen.elephant import kinematics
        from trunklab.datagen.elephant.dynamics import simulate_batch

        task, outputs = definition.task, definition.outputs
        trunks = [p.trunk for p in prepared]
        trunk = trunks[0]
        programmes = np.stack([
            force_programme(*(r[name] for name in FORCE_LISTS), r["reach_duration_s"],
                            task["duration_s"]) for r in rows])
        # The rod tensions of the programmes, mapped once (the force map is the geometry's,
        # the same for every trunk); the start is their first control's equilibrium, from
        # each trunk's cache.
        tensions = trunk.rod_tensions(programmes)
        start = np.stack([p.equilibrium(first) for p, first in zip(prepared, tensions[:, 0])])
        one_trunk = all(t is trunk for t in trunks)
        trajectory = simulate_batch(trunk if one_trunk else trunks, None, task["duration_s"],
                                    dt_s=prepared[0].time_step(task["record_hz"]),
                                    record_hz=task["record_hz"], rod_tensions_N=tensions,
                                    initial_positions_m=start, record_velocities=False)
        rest_lengths = prepared[0].rest_segment_lengths_m
        # One contiguous copy: a row of the recorded (time, node, xyz, batch) layout is a
        # strided view, one cache line per number, for every pass over it.
        # The checks and outputs below make no copy of the positions where every row is
        # kept (the usual case): a Dask worker maps and first-touches each large array
        # afresh (MALLOC_TRIM_THRESHOLD_; see sweeps/heap.py).
        positions = np.ascontiguousarray(trajectory.positions_m)  # (B, n_t, N, 3)
        centres = positions[:, :, ::NODES_PER_SECTION]
        results: list = [None] * len(rows)
        # A NaN makes a row's max NaN, an inf its max or min infinite.
        highest, lowest = positions.max(axis=(1, 2, 3)), positions.min(axis=(1, 2, 3))
        finite = np.isfinite(highest) & np.isfinite(lowest)
        for b in np.flatnonzero(~finite):
            results[b] = SimulationUnstable("non-finite node positions")
        reach = np.maximum(highest, -lowest)
        for b in np.flatnonzero(finite & (reach > 3.0 * trunk.length_m)):
            results[b] = SimulationUnstable("node positions left 3 trunk lengths (runaway)")
        lo, hi = SEGMENT_STRETCH_LIMITS
        kept = np.flatnonzero([r is None for r in results])
        if not kept.size:
            return results
        stretch = kinematics.segment_lengths(_rows(centres, kept)) / rest_lengths
        for b, smin, smax in zip(kept, stretch.min(axis=(1, 2)), stretch.max(axis=(1, 2))):
            if smin < lo or smax > hi:
                results[b] = SimulationUnstable(
                    f"segment length reached {smin:.2f}..{smax:.2f} x rest, outside "
                    f"[{lo}, {hi}]: the truss collapsed or tore")
        ok = np.flatnonzero([r is None for r in results])
        if not ok.size:
            return results
        tip = kinematics.tip_position(_rows(centres, ok))  # (K, n_t, 3)
        if outputs["scalars"]:
            final = centres[ok, -1]
            k_alpha, k_beta = kinematics.segment_curvature_components(final)
            lengths = kinematics.segment_lengths(final)
            volume = kinematics.trunk_volume(_rows(positions, ok))
            volume_change = np.abs(volume / volume[:, :1] - 1.0).max(axis=1)
        for k, b in enumerate(ok):
            out: dict = {"tip_x_m": tip[k, :, 0], "tip_z_m": tip[k, :, 2]}
            if outputs["scalars"]:
                out.update({
                    "curvature_signed_deg_per_m": k_alpha[k],
                    "curvature_deg_per_m": np.hypot(k_alpha[k], k_beta[k]),
                    "segment_length_m": lengths[k],
                    "tip_final_x_m": tip[k, -1, 0], "tip_final_z_m": tip[k, -1, 2],
                    "volume_m3": volume[k, -1],
                    "volume_change_max_rel": float(volume_change[k]),
                })
            if outputs["all_nodes"]:
                out["node_positions_m"] = positions[b].reshape(-1)
            results[b] = {k_: v for k_, v in out.items()
                          if k_ in outputs["series"] or k_ not in TIP_SERIES}
        return results


def _rows(array: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``array[rows]``, without a copy when ``rows`` are all of them in order."""
    return array if rows.size == len(array) else array[rows]


class _Prepared:
    """One trunk with what every batch on it reuses: its capped step per record rate, its
    rest segment lengths and its equilibria by first-control tensions."""

    def __init__(self, trunk):
        from trunklab.datagen.elephant import kinematics

        self.trunk = trunk
        self.rest_segment_lengths_m = kinematics.segment_lengths(trunk.rest_positions_m[::NODES_PER_SECTION])
        self._steps: dict[float, float] = {}
        self._equilibria: dict[bytes, np.ndarray] = {}

    def time_step(self, record_hz: float) -> float:
        if record_hz not in self._steps:
            from trunklab.datagen.elephant.dynamics import capped_time_step

            self._steps[record_hz] = capped_time_step(self.trunk, record_hz)
        return self._steps[record_hz]

    def equilibrium(self, tensions: np.ndarray) -> np.ndarray:
        """Static equilibrium under these rod tensions (the solve simulate_batch would do)."""
        from trunklab.datagen.elephant.statics import static_equilibrium

        tensions = np.ascontiguousarray(tensions, dtype=float) + 0.0  # -0.0 -> 0.0: one key
        key = tensions.tobytes()
        if key not in self._equilibria:
            x = static_equilibrium(self.trunk.rod_system, tensions,
                                   rest_positions_m=self.trunk.rest_positions_m)
            x.flags.writeable = False  # shared by every later batch on this trunk
            self._equilibria[key] = x
        return self._equilibria[key]


@lru_cache(maxsize=32)
def _prepared(regions: tuple, gradient: float, effects: tuple) -> _Prepared:
    """The trunk of these moduli and effects, built once per process (a continuous gradient
    makes a trunk per sample, hence the bound)."""
    from trunklab.datagen.effects import make_effect
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    profile = modulus_profile(regions, gradient)
    length = ElephantTrunk().length_m
    return _Prepared(ElephantTrunk(youngs_modulus_Pa=lambda arc: profile(arc, length),
                                   effects=effects_of("elephant", effects, make_effect)))
