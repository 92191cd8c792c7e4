"""Sweep throughput, measured side by side: in-process, a local pool of 2 processes and a
2-worker Dask ``LocalCluster``, for both models, plus Parquet write throughput.

``run(quick) -> dict``. Each figure is the median wall time over repeats of a whole
``run_sweep`` (sampling, simulation, atomic shard writes, dataset card) into a fresh
directory; the engines take turns, round after round, in this process, and their content
hashes on one shared definition must agree. Two phases: 1 worker against the pool with no
cluster running (the scaling and the rates), then the pool against Dask with the
``LocalCluster`` up (the Dask ratio), so that neither comparison carries the other's
background. Human samples are subjects with 3 force levels each, T8 series
kept (2 s at 2 kHz, the model's calibration not called, the sweep's default
``modal_solver = "population_basis"``); elephant samples are one 2 s reach each on the
uniform 1e6 Pa trunk. Scaling efficiency is (t_1 / t_2) / 2. The 1-minute load average is
recorded before and after: on a shared machine, other work changes the figures.

What the times include: each whole ``run_sweep``, with its pool start (fork) or its Dask
client connection. They exclude the start of the ``LocalCluster`` itself (reported
separately, ``dask_cluster_start_s``) and the per-process caches (the human population
basis, the imported model code), which the untimed warm-up run builds: the local pool forks
from a parent that holds them, the Dask workers keep theirs between runs. The human per-sample
physics cost is reported separately (``human_physics_ms``), measured in-process on CPU time.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import textwrap
import time
from pathlib import Path

HUMAN = """
[sweep]
model = "human"
n_samples = {n}
seed = {seed}
shard_size = {shard}
[base]
subject = "P1"
calibrated = false
[parameters.height_cm]
dist = "normal"
mean = 175.0
std = 7.0
[parameters.bmi_kg_per_m2]
dist = "uniform"
lo = 19.0
hi = 28.0
[parameters.stiffness_scale]
dist = "lognormal"
median = 1.8
sigma = 0.2
[parameters.damping_ratio]
dist = "uniform"
lo = 0.15
hi = 0.35
[task]
force_levels_N = [90.0, 100.0, 120.0]
[outputs]
series = ["t8_displacement_mm"]
"""

ELEPHANT = """
[sweep]
model = "elephant"
n_samples = {n}
seed = {seed}
shard_size = {shard}
[parameters.bend_force_base_N]
dist = "uniform"
lo = -600.0
hi = 600.0
[parameters.bend_force_tip_N]
dist = "uniform"
lo = -600.0
hi = 600.0
[parameters.radial_force_N]
dist = "uniform"
lo = 0.0
hi = 1200.0
[task]
duration_s = 2.0
[[task.stiffness_cases]]
name = "uniform"
youngs_modulus_Pa = 1.0e6
"""


def _cpu_seconds() -> float:
    """CPU time of this process and of its reaped children (the pool's workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _interleaved_runs(text: str, n: int, shard: int, repeats: int, root: Path, engines: dict) -> dict:
    """Per engine, the median wall and CPU seconds of whole sweeps, and the wall seconds of
    every timed round.

    Engines take turns within every round (say 1 worker, the pool, then again), so a change in
    the machine's other load during the bench hits each of them alike instead of whichever
    happened to run last; round 0 is an untimed warm-up (imports, first-call caches, Dask
    workers loading the model code and building the population basis). Every run draws its
    own samples (its own seed): the human model caches modes per subject, and the pool's
    forked workers inherit that cache, so repeated subjects would time cache hits.
    """
    from trunklab.sweeps.runner import run_sweep

    timings = {name: ([], []) for name in engines}
    for round_ in range(repeats + 1):
        for e, (name, engine) in enumerate(engines.items()):
            seed = 1000 * (e + 1) + round_
            definition = root / f"def-{seed}.toml"
            definition.write_text(textwrap.dedent(text.format(n=n, shard=shard, seed=seed)))
            start, cpu = time.perf_counter(), _cpu_seconds()
            run_sweep(definition, root / f"db-{seed}", progress=False, **engine)
            if round_:
                timings[name][0].append(time.perf_counter() - start)
                timings[name][1].append(_cpu_seconds() - cpu)
    return {name: (statistics.median(w), statistics.median(c), w) for name, (w, c) in timings.items()}


def _same_data_on_every_engine(text: str, root: Path, cluster) -> bool:
    from trunklab.datagen.io import content_sha256
    from trunklab.sweeps.runner import run_sweep

    definition = root / "determinism.toml"
    definition.write_text(textwrap.dedent(text.format(n=4, shard=1, seed=12345)))
    engines = ({"workers": 1}, {"workers": 2}, {"scheduler": cluster.scheduler_address})
    digests = {content_sha256(run_sweep(definition, root / f"same-{i}", progress=False, **e))
               for i, e in enumerate(engines)}
    return len(digests) == 1


def human_physics_ms(n: int = 32) -> dict:
    """CPU ms per human subject (3 force levels) and per response, split into the modal
    solve (both solvers), the simulation and the identification, in this process."""
    import numpy as np

    from trunklab.datagen.human import Anthropometry, HumanTrunk, TrunkParameters, identify_response, step_force
    from trunklab.datagen.human.population_basis import ReducedBasisModes, population_basis
    from trunklab.datagen.human.structure import trunk_modes

    rng = np.random.default_rng(4)
    people = [Anthropometry(30.0, rng.uniform(19, 28) * h**2 / 1e4, h) for h in rng.normal(175, 7, n)]
    scales = 1.8 * np.exp(rng.normal(0, 0.2, n))
    population_basis("male")
    t, unit = step_force(1.0, 2.0, 0.010, 2000.0)
    forces = np.stack([level * unit for level in (90.0, 100.0, 120.0)])

    def cpu_ms(job) -> float:
        start = time.process_time()
        for k in range(n):
            job(k)
        return 1e3 * (time.process_time() - start) / n

    from trunklab.sweeps.execution import single_threaded_blas

    with single_threaded_blas():
        exact = cpu_ms(lambda k: trunk_modes(people[k], float(scales[k]), 20))
        trunks = [HumanTrunk(p, TrunkParameters(float(s), 0.35, 0.25), modal_solver=ReducedBasisModes())
                  for p, s in zip(people, scales)]
        reduced = cpu_ms(lambda k: trunks[k].modes)
        responses = []
        simulate = cpu_ms(lambda k: responses.append(trunks[k].simulate(forces).t8_displacement_m))
        identify = cpu_ms(lambda k: [identify_response(t, x, f, uniform_time=True)
                                     for x, f in zip(responses[k], forces)])
    return {"modal_solve_exact_ms": exact, "modal_solve_population_basis_ms": reduced,
            "simulate_3_levels_ms": simulate, "identify_per_response_ms": identify / 3,
            "physics_per_subject_ms": reduced + simulate + identify, "n_subjects": n}


def _model_figures(local: dict, beside_dask: dict, n: int, shard: int, repeats: int, same: bool) -> dict:
    """Figures of one model from its two interleaved phases: 1 worker against the pool with
    no cluster running (``local``), and the pool against Dask with the cluster up
    (``beside_dask``)."""
    (t1, cpu1, w1), (t2, cpu2, w2) = local["serial"], local["pool"]
    (tp, _, wp), (td, _, wd) = beside_dask["pool"], beside_dask["dask"]
    return {
        # CPU seconds per sample do not depend on other load; 2 / cpu is what two idle
        # cores would give at perfect scaling.
        "cpu_seconds_per_sample_1_worker": cpu1 / n,
        "cpu_seconds_per_sample_pool_2_workers": cpu2 / n,
        "n_samples": n, "shard_size": shard, "repeats": repeats,
        "seconds_1_worker": t1, "seconds_pool_2_workers": t2, "seconds_dask_2_workers": td,
        "seconds_pool_2_workers_beside_dask": tp,
        "samples_per_s_1_worker": n / t1, "samples_per_s_pool_2_workers": n / t2,
        "samples_per_s_dask_2_workers": n / td,
        "scaling_efficiency_1_to_2": (t1 / t2) / 2.0,
        # What the pool costs in CPU on top of the work: the efficiency two otherwise idle
        # cores would allow (before any tail imbalance), whatever else loads this machine.
        "scaling_efficiency_from_cpu_time": cpu1 / cpu2,
        "dask_vs_pool_time_ratio": td / tp,
        # The same two figures round by round (each round's engines ran back to back): their
        # spread is how far the machine's other load moves them.
        "scaling_efficiency_per_round": [(a / b) / 2.0 for a, b in zip(w1, w2)],
        "dask_vs_pool_time_ratio_per_round": [a / b for a, b in zip(wd, wp)],
        "same_content_sha256_all_engines": same,
    }


def parquet_write(quick: bool) -> dict:
    """MB/s of atomic zstd shard writes of 4000-sample float32 series (uncompressed MB)."""
    import numpy as np
    import pyarrow as pa

    from trunklab.datagen.io.shards import write_shard

    n_rows = 500 if quick else 2000
    rng = np.random.default_rng(0)
    # A smooth damped response plus noise: compressible like real series, not like zeros.
    t = np.arange(4000) / 2000.0
    base = 1.0 - np.exp(-2.0 * t) * np.cos(15.0 * t)
    values = (base[None, :] * rng.uniform(10, 50, (n_rows, 1))
              + rng.normal(0, 1e-3, (n_rows, 4000))).astype(np.float32)
    table = pa.table({"sample_id": np.arange(n_rows),
                      "t8_displacement_mm": pa.FixedSizeListArray.from_arrays(
                          pa.array(values.ravel()), 4000)})
    raw_mb = values.nbytes / 1e6
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(3):
            start = time.perf_counter()
            size = write_shard(table, Path(tmp) / f"part-{k:05d}.parquet")
            times.append(time.perf_counter() - start)
    seconds = statistics.median(times)
    return {"rows": n_rows, "uncompressed_MB": raw_mb, "file_MB": size / 1e6,
            "seconds": seconds, "MB_per_s": raw_mb / seconds}


def _fresh(path: Path) -> Path:
    path.mkdir(parents=True)
    return path


def _autogroup() -> bool | None:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return None


def run(quick: bool = True) -> dict:
    from distributed import LocalCluster

    # Enough samples that pool and cluster start-up and per-shard overhead are amortised
    # (with 512 subjects a run lasts 4-5 s and the scaling moved by 0.15 between runs);
    # sixteen human shards (eight per worker) keep the tail short.
    # Elephant runs are short (4.5 s in one worker for 384 reaches once a shard's large
    # temporaries were gone), so the full bench uses 768 reaches and five rounds: with 384,
    # the pool's run lasted 2.9 s and its scaling moved 0.68-0.92 between rounds.
    n_human, n_elephant, repeats = (128, 16, 1) if quick else (1024, 768, 3)
    elephant_repeats = repeats if quick else 5
    # Reaches batch within a shard, so shards are few (24 reaches each in the full bench,
    # sixteen per worker); with two shards the Dask scheduler at times ran both on one worker.
    models = {"human": (HUMAN, n_human, max(1, n_human // (8 if quick else 16)), repeats),
              "elephant": (ELEPHANT, n_elephant, max(1, n_elephant // (2 if quick else 32)),
                           elephant_repeats)}
    load_before = os.getloadavg()[0]
    physics = human_physics_ms(16 if quick else 64)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        # Phase 1, no cluster running: an idle LocalCluster is five processes whose event
        # loops, heartbeats and profilers took 10-13 % from a 2-worker pool of rod-model
        # shards (scaling 0.74-0.76 beside one, 0.85 without), which is not the pool's cost.
        local = {name: _interleaved_runs(text, n, shard, reps, _fresh(root / name / "local"),
                                         {"serial": {"workers": 1}, "pool": {"workers": 2}})
                 for name, (text, n, shard, reps) in models.items()}
        # Phase 2, the cluster up: Dask against the pool under the same background.
        start = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address="127.0.0.1:0", silence_logs=40) as cluster:
            cluster_start_s = time.perf_counter() - start
            engines = {"pool": {"workers": 2}, "dask": {"scheduler": cluster.scheduler_address}}
            figures = {}
            for name, (text, n, shard, reps) in models.items():
                beside = _interleaved_runs(text, n, shard, reps, _fresh(root / name / "dask"), engines)
                same = _same_data_on_every_engine(text, root / name, cluster)
                figures[name] = _model_figures(local[name], beside, n, shard, reps, same)
    human, elephant = figures["human"], figures["elephant"]
    return {
        "sweep_throughput": {
            "human_subjects_per_s_2_workers": human["samples_per_s_pool_2_workers"],
            "elephant_reaches_per_s_2_workers": elephant["samples_per_s_pool_2_workers"],
            "human_subjects_per_s_2_idle_cores_from_cpu_time":
                2.0 / human["cpu_seconds_per_sample_1_worker"],
            "elephant_reaches_per_s_2_idle_cores_from_cpu_time":
                2.0 / elephant["cpu_seconds_per_sample_1_worker"],
            "targets": {"human_subjects_per_s": 40, "elephant_reaches_per_s": 2,
                        "scaling_efficiency": 0.8, "dask_vs_pool_time_ratio_max": 1.15},
        },
        "human": human,
        "human_physics_ms": physics,
        "elephant": elephant,
        "dask_cluster_start_s": cluster_start_s,
        "parquet_write": parquet_write(quick),
        "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]},
        "usable_cores": len(os.sched_getaffinity(0)),
        # With autogroup scheduling the kernel shares the cores between process sessions
        # (setsid groups), not processes: while other groups are busy, a pool of 2 gets no
        # more CPU than 1.
        "kernel_sched_autogroup": _autogroup(),
    }


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(quick="--full" not in sys.argv), indent=2))
