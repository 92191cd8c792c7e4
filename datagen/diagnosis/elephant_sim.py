"""Simulated backbones of many reaches at once: the rod model as the diagnosis calls it.

Contract: :func:`simulate_centres` runs B reaches, each with its own trunk (the model under
test at some effect strength), synergy numbers and duration, and returns the section
centres ``(B, n_t, 10, 3)`` at the control rate. Rows are grouped by time step; inside
:func:`parallel_reaches` large groups are split over worker processes. ``RUNS`` counts the
reaches simulated, for reports and benchmarks.
"""

from __future__ import annotations

import multiprocessing
import weakref
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from trunklab.datagen.diagnosis.threads import single_thread_blas
from trunklab.datagen.elephant.dynamics import CONTROL_HZ, capped_time_step, simulate_batch
from trunklab.datagen.elephant.statics import EquilibriumNotReached
from trunklab.datagen.elephant.synergy import Synergy, synergy_programme


@dataclass(frozen=True)
class MeasuredTrial:
    name: str
    movement_class: str
    t_s: np.ndarray  # (n_t,) at CONTROL_HZ, from 0
    centres_m: np.ndarray  # (n_t, 10, 3)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])


# A group is split over the workers only when each part gets this many rows: narrower
# batches run the kernel's scalar loops or are padded (trunklab.datagen.elephant.kernel.padded_batch),
# so halves cost more CPU than the whole. The 8-reach diagnosis loop (2 workers, without the
# report) took 54 s with a floor of 4 rows, 41 s with 12 and 39 s with 24.
MIN_ROWS_PER_PART = 24
RUNS = {"reaches": 0}  # reaches simulated so far in this process (for reports and benches)
_POOL: dict = {"executor": None, "workers": 1}


@contextmanager
def parallel_reaches(workers: int):
    """Within this block, large batches of reaches are split over ``workers`` processes."""
    if workers <= 1:
        yield
        return
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as executor:
        _POOL.update(executor=executor, workers=workers)
        try:
            yield
        finally:
            _POOL.update(executor=None, workers=1)


def _run_group(trunks, programmes, duration_s, dt_s):
    """Centres of one group of reaches; a reach whose start posture has no static equilibrium
    (a fit's trial strength or numbers can ask for a trunk too soft for its tone) comes back
    as NaN, which every fit reads as an infinite misfit, instead of failing the group."""
    trunk = trunks if len(set(map(id, trunks))) > 1 else trunks[0]
    with single_thread_blas():
        try:
            return simulate_batch(trunk, programmes, duration_s, dt_s=dt_s, record_velocities=False).centres_m
        except EquilibriumNotReached:
            if len(programmes) == 1:
                n_t = int(round(duration_s * CONTROL_HZ)) + 1
                return np.full((1, n_t, 10, 3), np.nan)
    return np.concatenate([_run_group([trunks[i]], programmes[i:i + 1],
                                      duration_s, dt_s) for i in range(len(programmes))])


def simulate_centres(trunks: list, synergies: np.ndarray, durations_s: np.ndarray,
                     time_steps_s: np.ndarray | None = None) -> np.ndarray:
    """Centres (B, n_t_max, 10, 3) of B reaches, each row its own trunk, numbers and
    duration (shorter reaches hold their target to the longest duration).

    Rows are grouped by their trunk's stable time step (and bulk modulus and drag), so a strongly damped candidate
    does not force its small step on the rest of the batch, and every run of one trunk
    uses the same step whatever else is in the batch (finite differences between runs
    then see the physics, not a change of step). ``time_steps_s`` overrides the steps.
    """
    RUNS["reaches"] += len(synergies)
    n_ctrl = int(round(float(np.max(durations_s)) * CONTROL_HZ))
    programmes = np.stack([synergy_programme(Synergy.from_array(p), trunks[b], d, n_ctrl)
                           for b, (p, d) in enumerate(zip(synergies, durations_s))])
    steps = (np.array([time_step(t) for t in trunks]) if time_steps_s is None
             else np.asarray(time_steps_s, dtype=float))
    out = np.empty((len(trunks), n_ctrl + 1, 10, 3))
    # One batch shares one rod system's enclosed volumes, so a hydrostatic trunk never
    # shares a batch with a trunk of another bulk modulus; it shares one drag too (a
    # calibrated baseline's drag moves in its calibration's finite differences).
    bulk = np.array([t.bulk_modulus_Pa for t in trunks])
    drag = np.array([t.baseline_drag_per_s for t in trunks])
    jobs = []
    workers = _POOL["workers"]
    for dt, kappa, c in sorted(set(zip(steps.tolist(), bulk.tolist(), drag.tolist()))):
        rows = np.flatnonzero((steps == dt) & (bulk == kappa) & (drag == c))
        parts = np.array_split(rows, workers) if rows.size >= MIN_ROWS_PER_PART * workers else [rows]
        for part in parts:
            jobs.append((part, ([trunks[i] for i in part], programmes[part], n_ctrl / CONTROL_HZ, dt)))
    # Longest first (rows times steps): the pool runs jobs in order, and a strongly damped
    # group at a several-fold shorter step left last would run alone on one worker.
    jobs.sort(key=lambda job: -job[0].size / job[1][3])
    if _POOL["executor"] is not None and len(jobs) > 1:
        futures = [(part, _POOL["executor"].submit(_run_group, *args)) for part, args in jobs]
        for part, future in futures:
            out[part] = future.result()
    else:
        for part, args in jobs:
            out[part] = _run_group(*args)
    return out


def time_step(trunk) -> float:
    """The trunk's stable explicit step, capped at the uniform trunk's
    (:func:`trunklab.datagen.elephant.dynamics.capped_time_step`), cached per trunk object."""
    if trunk not in _STEPS:
        _STEPS[trunk] = capped_time_step(trunk)
    return _STEPS[trunk]


# Per trunk object; an entry goes when its trunk does (a scan over strengths makes many).
_STEPS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
