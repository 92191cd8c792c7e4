"""The human adapter's two modal solvers: the same physics within the stated tolerance, and
the same bits on every engine for the fast one.

The population basis may change values (by far less than the model's own mode truncation),
so each solver has its own content hash; what may never happen is an engine-dependent one.
"""

from __future__ import annotations

import textwrap

import numpy as np

from trunklab.datagen.io import content_sha256, read_table
from trunklab.sweeps.runner import run_sweep

DEFINITION = """
[sweep]
model = "human"
n_samples = 4
seed = 11
shard_size = 2
[base]
subject = "P1"
calibrated = false
modal_solver = "{solver}"
[parameters.height_cm]
dist = "uniform"
lo = 160.0
hi = 195.0
[parameters.bmi_kg_per_m2]
dist = "uniform"
lo = 19.0
hi = 30.0
[parameters.stiffness_scale]
dist = "lognormal"
median = 1.8
sigma = 0.2
[parameters.mass_scale]
dist = "uniform"
lo = 0.3
hi = 0.4
[task]
force_levels_N = [90.0, 120.0]
[outputs]
series = ["t8_displacement_mm"]
"""


def _definition(tmp_path, solver):
    path = tmp_path / f"{solver}.toml"
    path.write_text(textwrap.dedent(DEFINITION.format(solver=solver)))
    return path


def test_population_basis_rows_match_the_exact_solver(tmp_path):
    fast = read_table(run_sweep(_definition(tmp_path, "population_basis"), tmp_path / "fast", progress=False)).to_pandas()
    exact = read_table(run_sweep(_definition(tmp_path, "exact"), tmp_path / "exact", progress=False)).to_pandas()
    fast, exact = fast.sort_values("sample_id"), exact.sort_values("sample_id")
    assert (fast.status == "ok").all() and (exact.status == "ok").all()
    for a, b in zip(fast.t8_displacement_mm, exact.t8_displacement_mm):
        assert np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)) < 1e-3
    np.testing.assert_allclose(fast.wn_Hz, exact.wn_Hz, rtol=1e-3)
    np.testing.assert_allclose(fast.static_stiffness_N_per_m, exact.static_stiffness_N_per_m, rtol=1e-6)


def test_population_basis_gives_one_hash_on_every_engine(tmp_path):
    from distributed import LocalCluster

    definition = _definition(tmp_path, "population_basis")
    pooled = content_sha256(run_sweep(definition, tmp_path / "pool", workers=2, progress=False))
    serial = content_sha256(run_sweep(definition, tmp_path / "serial", progress=False))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=40) as cluster:
        dask = content_sha256(run_sweep(definition, tmp_path / "dask", scheduler=cluster.scheduler_address,
                                        progress=False))
    assert pooled == serial == dask
