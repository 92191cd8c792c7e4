"""The runner on a closed-form toy model: rows, failures as data, determinism across
engines, the output-directory guard, resume after deletion and after SIGKILL."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from sweep_toy_adapter import ToyAdapter, step_response_m

from trunklab.datagen.errors import InputError
from trunklab.datagen.io import content_sha256, open_dataset, read_table
from trunklab.datagen.io.shards import shard_files
from trunklab.sweeps.definition import load_definition
from trunklab.sweeps.plan import sample_columns
from trunklab.sweeps.runner import run_sweep

DEFINITION = """
[sweep]
model = "human"
n_samples = {n}
seed = 3
shard_size = 4
[parameters.stiffness_N_per_m]
dist = "lognormal"
median = 4000.0
sigma = 0.2
[parameters.damping_ratio]
dist = "uniform"
lo = 0.02
hi = 0.4
[parameters.mass_kg]
dist = "truncnormal"
mean = 50.0
std = 30.0
lo = 5.0
hi = 120.0
[[correlations]]
between = ["stiffness_N_per_m", "mass_kg"]
rho = 0.6
[task]
force_levels_N = [90.0, 100.0, 120.0]
delay_s = {delay}
"""


def make_definition(tmp_path, n=20, delay=0.0, name="toy.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(DEFINITION.format(n=n, delay=delay)))
    return path


def run(defn, out, **kw):
    return run_sweep(defn, out, progress=False, adapter=ToyAdapter(), **kw)


def test_rows_inputs_and_failures(tmp_path):
    defn = make_definition(tmp_path)
    out = run(defn, tmp_path / "db")
    table = read_table(out).to_pandas()
    assert len(table) == 20 * 3
    assert (table.groupby("sample_id").size() == 3).all()
    # inputs are exactly the planned samples
    planned = sample_columns(load_definition(defn, ToyAdapter()), ToyAdapter())
    first = table[table.condition_id == 0].sort_values("sample_id")
    np.testing.assert_array_equal(first.stiffness_N_per_m.to_numpy(), planned["stiffness_N_per_m"])
    # failures are rows: the raising branch and the NaN branch both appear, with reasons
    failed = table[table.damping_ratio < 0.05]
    unstable = table[(table.damping_ratio >= 0.05) & (table.mass_kg > 90)]
    assert len(failed) and (failed.status == "failed").all()
    assert failed.reason.str.contains("did not converge").all()
    assert failed.peak_displacement_mm.isna().all()
    assert len(unstable) and (unstable.status == "unstable").all()
    ok = table[table.status == "ok"]
    assert len(ok) == len(table) - len(failed) - len(unstable)
    # ok series are the closed-form response of their own row's inputs
    row = ok.iloc[0]
    t = np.arange(len(row.displacement_mm)) * 0.01
    expected = 1e3 * step_response_m(t, row.force_max_N, row.stiffness_N_per_m, row.damping_ratio,
                                     row.mass_kg)
    np.testing.assert_allclose(row.displacement_mm, expected, rtol=1e-5, atol=1e-6)


def test_metadata_and_card(tmp_path):
    defn = make_definition(tmp_path)
    out = run(defn, tmp_path / "db")
    info = open_dataset(out)
    meta = info.metadata
    assert meta["schema_version"] == "2" and meta["model"] == "human"
    assert meta["series"] == ["displacement_mm"]
    assert "peak_displacement_mm" in meta["outputs"] and "mass_kg" in meta["inputs"]
    import hashlib

    prov = meta["provenance"]
    assert prov["definition_sha256"] == hashlib.sha256(defn.read_bytes()).hexdigest()
    assert (prov["seed"], prov["sampler"]) == (3, "sobol")
    series_type = info.schema.field("displacement_mm").type
    assert pa.types.is_fixed_size_list(series_type) and series_type.list_size == 64
    assert series_type.value_type == pa.float32()
    import json

    stats = json.loads((out / "stats.json").read_text())
    assert stats["content_sha256"] == content_sha256(out)
    assert stats["n_rows"] == 60 and stats["n_ok"] + stats["n_failed"] == 60
    assert (out / "README.md").read_text().startswith("# toy")


def test_same_data_whatever_the_engine(tmp_path):
    from distributed import LocalCluster

    defn = make_definition(tmp_path)
    serial = content_sha256(run(defn, tmp_path / "serial"))
    pooled = content_sha256(run(defn, tmp_path / "pool", workers=2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp", dashboard_address="127.0.0.1:0") as cluster:
        dask = content_sha256(run(defn, tmp_path / "dask", scheduler=cluster.scheduler_address))
    assert serial == pooled == dask
    other_seed = tmp_path / "seed4.toml"
    other_seed.write_text(defn.read_text().replace("seed = 3", "seed = 4"))
    assert content_sha256(run(other_seed, tmp_path / "seed4")) != serial


def test_dask_workers_profiler_paused_during_shards_and_restarted(tmp_path, monkeypatch):
    """The workers' stack sampler slows rod-model shards by about a quarter; a sweep pauses
    it while its shards compute and leaves it running afterwards."""
    from distributed import LocalCluster, get_worker

    import trunklab.sweeps.execution as execution

    log = tmp_path / "profiler-while-computing.txt"  # the spy travels pickled, by value
    real = execution.compute_shard

    def spying(task):
        with open(log, "a") as f:
            f.write(str(int(get_worker().periodic_callbacks["profile"].is_running())))
        return real(task)

    monkeypatch.setattr(execution, "compute_shard", spying)
    defn = make_definition(tmp_path)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp", dashboard_address="127.0.0.1:0") as cluster:
        workers = list(cluster.workers.values())
        assert all(w.periodic_callbacks["profile"].is_running() for w in workers)
        run(defn, tmp_path / "dask", scheduler=cluster.scheduler_address)
        seen = log.read_text()
        assert seen and set(seen) == {"0"}
        assert all(w.periodic_callbacks["profile"].is_running() for w in workers)


def test_out_dir_guard_writes_nothing(tmp_path):
    defn = make_definition(tmp_path)
    out = run(defn, tmp_path / "db")
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    other = make_definition(tmp_path, n=24, name="other.toml")
    with pytest.raises(InputError, match="holds a different sweep"):
        run(other, out)
    with pytest.raises(InputError, match="pass --resume"):
        run(defn, out)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="holds no trunklab sweep"):
        run(defn, foreign)
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]


def test_resume_recomputes_only_missing_shards(tmp_path):
    defn = make_definition(tmp_path)
    out = run(defn, tmp_path / "db")
    reference = content_sha256(out)
    files = shard_files(out)
    files[2].unlink()
    files[3].write_bytes(b"PAR1 truncated")  # a damaged shard counts as missing
    kept = {f: f.stat().st_mtime_ns for f in files if f not in files[2:4]}
    run(defn, out, resume=True)
    assert {f: f.stat().st_mtime_ns for f in kept} == kept
    assert content_sha256(out) == reference


_KILLABLE = """
import sys
sys.path[:0] = [{tests!r}, {root!r}]
from sweep_toy_adapter import ToyAdapter
from trunklab.sweeps.runner import run_sweep
run_sweep({defn!r}, {out!r}, workers=int(sys.argv[1]), progress=False, adapter=ToyAdapter(),
          resume=True)
"""


def test_sigkill_then_resume_gives_every_sample_once(tmp_path):
    workers = 2  # the pool: its workers are killed with the parent, mid-shard
    defn = make_definition(tmp_path, n=40, delay=0.15)
    out = tmp_path / "db"
    script = _KILLABLE.format(tests=str(Path(__file__).parent), root=str(Path(__file__).parents[2]),
                              defn=str(defn), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", script, str(workers)],
                            start_new_session=True)
    deadline = time.monotonic() + 30
    while len(shard_files(out)) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole group: pool workers die with the parent
    proc.wait()
    n_before = len(shard_files(out))
    assert 3 <= n_before < 10, "the kill must land in the middle of the sweep"
    assert not (out / "stats.json").exists()
    subprocess.run([sys.executable, "-c", script, str(workers)], check=True, timeout=60)
    table = read_table(out, columns=["sample_id", "condition_id"]).to_pandas()
    assert len(table) == 40 * 3
    assert not table.duplicated().any()
    assert sorted(table.sample_id.unique()) == list(range(40))
    # the delay is not data: an undelayed run of the same sweep is the reference
    fresh = run(make_definition(tmp_path, n=40, name="fresh.toml"), tmp_path / "fresh")
    assert content_sha256(out) == content_sha256(fresh)
    assert all(pq.ParquetFile(f).metadata.num_rows == 12 for f in shard_files(out))


def test_the_definition_travels_with_its_data(tmp_path):
    import hashlib

    defn = make_definition(tmp_path)
    out = run(defn, tmp_path / "db")
    copy = (out / "definition.toml").read_bytes()
    assert copy == defn.read_bytes()
    prov = open_dataset(out).metadata["provenance"]
    assert hashlib.sha256(copy).hexdigest() == prov["definition_sha256"]
