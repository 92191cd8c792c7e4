"""Tiny synthetic sweep databases in the trunklab Parquet contract, for the surrogate tests.

They are written with plain pyarrow from the contract in docs/data_format.md (keys
``sample_id``/``condition_id``/``status``/``reason``, the ``trunklab.*`` schema metadata,
fixed-size list series), not with the sweep runner, so the surrogate tests do not depend on
the FE or rod solvers and run in seconds.

- human: a single-degree-of-freedom trunk (the paper's own identification model, seed 000)
  under a ramp-and-hold push at T8, solved in closed form; several force levels per subject
  (conditions), so the split by subject is tested for real;
- elephant: nine segments whose curvature and length follow from the forces and a linearly
  graded Young's modulus, with a planar tip path from integrating the curvature.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from trunklab.datagen.io import seal_database

N_SEGMENTS = 9
SEGMENT_LENGTH_M = 0.2


def _write(out: Path, model: str, columns: dict, inputs, outputs, series, n_shards=3,
           schema_version="2", drop=()):
    out.mkdir(parents=True, exist_ok=True)
    (out / "data").mkdir(exist_ok=True)
    n = len(columns["sample_id"])
    arrays, fields = [], []
    for name, value in columns.items():
        if name in drop:
            continue
        value = np.asarray(value)
        if value.ndim == 2:
            dtype = pa.float32() if name in series else pa.float64()
            arr = pa.FixedSizeListArray.from_arrays(pa.array(value.ravel(), dtype), value.shape[1])
        else:
            arr = pa.array(value.tolist() if value.dtype.kind in "OU" else value)
        arrays.append(arr)
        fields.append(pa.field(name, arr.type))
    meta = {
        "trunklab.schema_version": schema_version,
        "trunklab.model": model,
        "trunklab.inputs": json.dumps([c for c in inputs if c not in drop]),
        "trunklab.outputs": json.dumps([c for c in outputs if c not in drop]),
        "trunklab.series": json.dumps([c for c in series if c not in drop]),
        "trunklab.provenance": json.dumps({"generator": "tests/surrogates/tiny_databases.py"}),
    }
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=meta))
    bounds = np.linspace(0, n, n_shards + 1).astype(int)
    for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        pq.write_table(table.slice(a, b - a), out / "data" / f"part-{k:05d}.parquet")
    (out / "stats.json").write_text(json.dumps({"content_sha256": f"{model}-fixture-{n}"}))
    (out / "README.md").write_text(f"tiny {model} fixture\n")
    seal_database(out)  # train and eval verify every shard against the ledger
    return out


def sdof_ramp_hold(k, m, zeta, force_max, rise_time, t):
    """Displacement (m) of m x'' + c x' + k x = F(t), F a ramp to force_max over rise_time then
    held; from rest. Closed form: the ramp response is the step response integrated over the
    rise, and the hold is the ramp minus a delayed ramp (superposition)."""
    wn = np.sqrt(k / m)
    wd = wn * np.sqrt(1 - zeta**2)

    def ramp_unit(tau):  # response to F = t (N/s), from rest
        tau = np.maximum(tau, 0.0)
        decay = np.exp(-zeta * wn * tau)
        return (tau - 2 * zeta / wn + decay * (2 * zeta / wn * np.cos(wd * tau)
                + (2 * zeta**2 - 1) / wd * np.sin(wd * tau))) / k

    rate = force_max / rise_time
    return rate * (ramp_unit(t) - ramp_unit(t - rise_time))


def write_human_db(out: Path, n_subjects=60, seed=0, n_times=200, duration_s=2.0, **kw) -> Path:
    rng = np.random.default_rng(seed)
    forces = np.array([90.0, 100.0, 120.0])  # the load cases of Table 2 (seed 000)
    t = np.linspace(0.0, duration_s, n_times)
    rows: dict[str, list] = {c: [] for c in (
        "sample_id", "condition_id", "status", "reason", "age_y", "mass_kg", "height_cm",
        "stiffness_scale", "mass_scale", "damping_ratio", "force_max_N", "rise_time_s",
        "effect_stiffness_softening", "d0_mm", "K_N_per_m", "M_kg", "wn_Hz", "wd_Hz",
        "damping_ratio_identified", "t8_displacement_mm", "force_N")}
    for s in range(n_subjects):
        age, mass, height = rng.uniform(20, 60), rng.uniform(55, 95), rng.uniform(160, 190)
        k_scale, m_scale = np.exp(rng.uniform(-0.3, 0.3)), np.exp(rng.uniform(-0.3, 0.3))
        zeta = rng.uniform(0.12, 0.35)
        softening = rng.choice([0.0, 0.0, rng.uniform(0.0, 0.2)])
        rise = rng.uniform(0.05, 0.15)
        for c, f in enumerate(forces):
            # Effective stiffness and mass grow with body size, as the de Leva trunk fraction.
            k = 4500.0 * k_scale * (mass / 70.0) * (1.0 - softening * f / 120.0)
            m = 12.0 * m_scale * (mass / 70.0) * (height / 175.0)
            x_mm = 1e3 * sdof_ramp_hold(k, m, zeta, f, rise, t)
            d0 = float(x_mm.max())
            wn = np.sqrt(k / m) / (2 * np.pi)
            vals = dict(sample_id=s, condition_id=c, status="ok", reason="", age_y=age,
                        mass_kg=mass, height_cm=height, stiffness_scale=k_scale,
                        mass_scale=m_scale, damping_ratio=zeta, force_max_N=f, rise_time_s=rise,
                        effect_stiffness_softening=softening, d0_mm=d0,
                        K_N_per_m=f / (d0 * 1e-3), M_kg=f / (d0 * 1e-3) / (2 * np.pi * wn) ** 2,
                        wn_Hz=wn, wd_Hz=wn * np.sqrt(1 - zeta**2), damping_ratio_identified=zeta,
                        t8_displacement_mm=x_mm, force_N=f * np.clip(t / rise, 0, 1))
            for name, v in vals.items():
                rows[name].append(v)
    rows["status"][1] = "failed"  # a failed row must be skipped, not trained on
    rows["reason"][1] = "solver diverged"
    rows["d0_mm"][1] = float("nan")
    cols = {k: np.array(v) if not isinstance(v[0], str) else np.array(v, dtype=object)
            for k, v in rows.items()}
    inputs = ["age_y", "mass_kg", "height_cm", "stiffness_scale", "mass_scale", "damping_ratio",
              "force_max_N", "rise_time_s", "effect_stiffness_softening"]
    outputs = ["d0_mm", "K_N_per_m", "M_kg", "wn_Hz", "wd_Hz", "damping_ratio_identified"]
    return _write(Path(out), "human", cols, inputs, outputs, ["t8_displacement_mm", "force_N"], **kw)


def elephant_shape(delta_force, mean_force, radial_force, youngs_base, gradient):
    """Curvature (deg/m) and length (m) per segment of a graded trunk under given forces."""
    s = (np.arange(N_SEGMENTS) + 0.5) / N_SEGMENTS
    youngs = youngs_base[:, None] * (1.0 - gradient[:, None] * s)
    bending = 1.0e5 * delta_force / youngs  # curvature ∝ moment / (E I)
    curvature = np.degrees(bending * (1.0 + 0.5 * np.tanh(mean_force / 20.0)))
    length = SEGMENT_LENGTH_M * (1.0 + 4e3 * (radial_force - 0.5 * mean_force) / youngs)
    return curvature, length


def tip_path(curvature_deg_per_m, length, n_times=20):
    """Planar tip (x, z) while the shape goes linearly from straight to final (seed 001 Eq 15)."""
    fractions = np.linspace(0.0, 1.0, n_times)
    kappa = np.radians(curvature_deg_per_m)
    xs, zs = [], []
    for f in fractions:
        seg_len = SEGMENT_LENGTH_M + f * (length - SEGMENT_LENGTH_M)
        angle = np.cumsum(f * kappa * seg_len, axis=1) - 0.5 * f * kappa * seg_len
        xs.append((seg_len * np.sin(angle)).sum(axis=1))
        zs.append(-(seg_len * np.cos(angle)).sum(axis=1))
    return np.stack(xs, axis=1), np.stack(zs, axis=1)


def write_elephant_db(out: Path, n_trunks=300, seed=0, **kw) -> Path:
    rng = np.random.default_rng(seed)
    n = n_trunks
    youngs = np.exp(rng.uniform(np.log(0.6e6), np.log(1.5e6), n))
    gradient = rng.uniform(0.0, 0.6, n)
    delta = rng.uniform(-15, 15, (n, N_SEGMENTS))
    mean = rng.uniform(0, 30, (n, N_SEGMENTS))
    radial = rng.uniform(0, 30, (n, N_SEGMENTS))
    curvature, length = elephant_shape(delta, mean, radial, youngs, gradient)
    tip_x, tip_z = tip_path(curvature, length)
    cols = dict(sample_id=np.arange(n), condition_id=np.zeros(n, dtype=np.int32),
                status=np.array(["ok"] * n, dtype=object), reason=np.array([""] * n, dtype=object),
                youngs_modulus_base_Pa=youngs, stiffness_gradient=gradient,
                delta_force_longitudinal_N=delta, mean_force_longitudinal_N=mean,
                force_radial_N=radial, curvature_signed_deg_per_m=curvature,
                curvature_deg_per_m=np.abs(curvature), segment_length_m=length,
                tip_x_m=tip_x, tip_z_m=tip_z)
    inputs = ["youngs_modulus_base_Pa", "stiffness_gradient", "delta_force_longitudinal_N",
              "mean_force_longitudinal_N", "force_radial_N"]
    series = ["curvature_signed_deg_per_m", "curvature_deg_per_m", "segment_length_m", "tip_x_m", "tip_z_m"]
    return _write(Path(out), "elephant", cols, inputs, [], series, **kw)


class HumanFixturePhysics:
    """The fixture's closed-form physics as a backend for ``evaluate_surrogate``."""

    def __init__(self, n_times=200, duration_s=2.0):
        self.t = np.linspace(0.0, duration_s, n_times)

    def simulate(self, columns):
        out = {"t8_displacement_mm": [], "d0_mm": [], "wn_Hz": []}
        for i in range(len(columns["force_max_N"])):
            f = columns["force_max_N"][i]
            k = 4500.0 * columns["stiffness_scale"][i] * (columns["mass_kg"][i] / 70.0) * (
                1.0 - columns["effect_stiffness_softening"][i] * f / 120.0)
            m = 12.0 * columns["mass_scale"][i] * (columns["mass_kg"][i] / 70.0) * (
                columns["height_cm"][i] / 175.0)
            x = 1e3 * sdof_ramp_hold(k, m, columns["damping_ratio"][i], f, columns["rise_time_s"][i], self.t)
            out["t8_displacement_mm"].append(x)
            out["d0_mm"].append(x.max())
            out["wn_Hz"].append(np.sqrt(k / m) / (2 * np.pi))
        return {k: np.asarray(v) for k, v in out.items()}


class ElephantFixturePhysics:
    def simulate(self, columns):
        curvature, length = elephant_shape(
            np.asarray(columns["delta_force_longitudinal_N"]),
            np.asarray(columns["mean_force_longitudinal_N"]),
            np.asarray(columns["force_radial_N"]),
            np.asarray(columns["youngs_modulus_base_Pa"]),
            np.asarray(columns["stiffness_gradient"]),
        )
        tip_x, tip_z = tip_path(curvature, length)
        return {"curvature_signed_deg_per_m": curvature, "curvature_deg_per_m": np.abs(curvature),
                "segment_length_m": length,
                "tip_x_m": tip_x, "tip_z_m": tip_z}
