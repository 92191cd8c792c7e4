"""Sobol' indices through the whole chain (definition → sweep → database → SALib) against
the closed-form indices of the Ishigami function."""

import csv
import textwrap

import numpy as np
import pytest
from sweep_ishigami_adapter import IshigamiAdapter, ishigami_indices

from trunklab.datagen.errors import InputError
from trunklab.sweeps.runner import run_sweep
from trunklab.sweeps.sensitivity import sobol_table, write_outputs

DEFINITION = """
[sweep]
model = "human"
n_samples = {n}
sampler = "{sampler}"
seed = 4
shard_size = 4096
[parameters.x1]
dist = "uniform"
lo = -3.141592653589793
hi = 3.141592653589793
[parameters.x2]
dist = "uniform"
lo = -3.141592653589793
hi = 3.141592653589793
[parameters.x3]
dist = "uniform"
lo = -3.141592653589793
hi = 3.141592653589793
"""


def database(tmp_path, sampler, n):
    path = tmp_path / f"{sampler}.toml"
    path.write_text(textwrap.dedent(DEFINITION.format(sampler=sampler, n=n)))
    return run_sweep(path, tmp_path / sampler, progress=False, adapter=IshigamiAdapter())


def test_saltelli_design_recovers_first_and_total_indices(tmp_path):
    rows = sobol_table(database(tmp_path, "saltelli", 1024), "y")
    exact = ishigami_indices()
    np.testing.assert_allclose([r["S1"] for r in rows], exact["S1"], atol=0.04)
    np.testing.assert_allclose([r["ST"] for r in rows], exact["ST"], atol=0.04)
    assert {r["estimator"] for r in rows} == {"saltelli-jansen"}
    csv_path, png_path = write_outputs(rows, "y", tmp_path / "out")
    with open(csv_path) as handle:
        assert [r["parameter"] for r in csv.DictReader(handle)] == ["x1", "x2", "x3"]
    assert png_path.read_bytes()[:4] == b"\x89PNG"


def test_given_data_estimator_on_a_sobol_sample(tmp_path):
    rows = sobol_table(database(tmp_path, "sobol", 2048), "y")
    np.testing.assert_allclose([r["S1"] for r in rows], ishigami_indices()["S1"], atol=0.05)
    assert all(np.isnan(r["ST"]) for r in rows)


def test_unknown_output_is_an_input_error(tmp_path):
    db = database(tmp_path, "sobol", 64)
    with pytest.raises(InputError, match="--output 'z'"):
        sobol_table(db, "z")
