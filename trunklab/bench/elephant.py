"""Benchmarks of the elephant model (not tests: nothing here asserts a time).

Contract: :func:`run(quick)` returns a dict of measured figures, medians over repeats and
ratios measured side by side in the same process:

* forward simulation of one reach (2 s; 0.5 s when quick) with the batched Verlet
  integrator at batch 1 and batch 256 (32 when quick), against scipy ``solve_ivp`` RK45 on
  the same controls and initial state: seconds per trajectory, speed-ups, and the largest
  tip distance between the two integrators;
* one force-estimation step: the DPP cvxpy problem built once and re-solved from its
  canonical data with Clarabel directly, the same built-once problem through cvxpy's
  ``problem.solve(warm_start=True)``, the problem rebuilt and solved every step, and a scipy
  ``least_squares`` formulation of the same objective (box bounds on dorsal, ventral and
  radial tensions): median ms per step (wall and CPU) and the agreement of the solutions;
* ``rod_vs_pyelastica``: the same trunk and 2 s reach in PyElastica, side by side with our
  batch (:mod:`trunklab.bench.elephant_pyelastica`; skipped without the ``peers`` extra).
"""

from __future__ import annotations

import platform
import time

import numpy as np

from trunklab.bench.elephant_pyelastica import rod_vs_pyelastica
from trunklab.bench.timing import median_wall_and_cpu


# Both wall-clock and process CPU time are recorded: on a shared, oversubscribed machine
# the CPU time is the better estimate of the uncontended wall time (the code is
# single-threaded apart from small BLAS calls).
_CPU: dict[str, float] = {}


def _median_time(fn, repeats: int, label: str | None = None) -> float:
    wall, cpu = median_wall_and_cpu(fn, repeats)
    if label:
        _CPU[label] = cpu
    return wall


def _forward(quick: bool) -> dict:
    from trunklab.datagen.elephant.dynamics import simulate_batch
    from trunklab.datagen.elephant.reference import simulate_reference
    from trunklab.datagen.elephant.synthetic import reaching_programme
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    trunk = ElephantTrunk()
    duration = 0.5 if quick else 2.0
    big = 32 if quick else 256
    rng = np.random.default_rng(0)
    programme = reaching_programme(rng, trunk, "BE", duration)[None]
    first = simulate_batch(trunk, programme, 1.0 / 100)  # equilibrium start, reused below
    x0 = first.positions_m[0, 0]
    batch_big = np.repeat(programme, big, axis=0)
    simulate_batch(trunk, batch_big, 1.0 / 100, initial_positions_m=x0)  # compiled-code warm-up
    repeats = 1 if quick else 3
    t_one = _median_time(lambda: simulate_batch(trunk, programme, duration, initial_positions_m=x0),
                         repeats, "one")
    t_big = _median_time(lambda: simulate_batch(trunk, batch_big, duration, initial_positions_m=x0),
                         repeats, "big")
    fast = simulate_batch(trunk, programme, duration, initial_positions_m=x0)
    refs = []
    t_ivp = _median_time(lambda: refs.append(
        simulate_reference(trunk, trunk.rod_tensions(programme[0]), duration, x0)[1]), 1, "ivp")
    ref = refs[0]
    tip_gap = float(np.max(np.linalg.norm(ref[:, -1] - fast.positions_m[0, :, -1], axis=-1)))
    return {
        "duration_s": duration,
        "dt_s": fast.dt_s,
        "batch_size_large": big,
        "seconds_per_trajectory_batch1": t_one,
        "seconds_per_trajectory_batch_large": t_big / big,
        "seconds_per_trajectory_solve_ivp": t_ivp,
        "speedup_batch1_vs_solve_ivp": t_ivp / t_one,
        "speedup_batch_large_vs_solve_ivp": t_ivp / (t_big / big),
        "tip_max_gap_vs_solve_ivp_m": tip_gap,
        "cpu_seconds_per_trajectory_batch1": _CPU["one"],
        "cpu_seconds_per_trajectory_batch_large": _CPU["big"] / big,
        "cpu_seconds_per_trajectory_solve_ivp": _CPU["ivp"],
        "cpu_speedup_batch_large_vs_solve_ivp": _CPU["ivp"] / (_CPU["big"] / big),
    }


def _estimation(quick: bool) -> dict:
    import os

    import cvxpy as cp
    from scipy.optimize import least_squares

    from trunklab.datagen.elephant.estimation import (TIKHONOV_WEIGHT, StepProblem, differentiate,
                                             force_bounds_N, step_system)
    from trunklab.datagen.elephant.synthetic import generate_reaching_trials
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    load_start = os.getloadavg()[0]
    trunk = ElephantTrunk()
    _, truth = generate_reaching_trials(1, seed=3, trunk=trunk)
    x, v, a = differentiate(truth.t_s[0], truth.positions_m[0])
    n_steps = 20 if quick else 60
    steps = np.linspace(5, x.shape[0] - 6, n_steps).astype(int)
    f_ref = trunk.total_mass_kg * trunk.gravity_m_s2
    systems = []
    for k in steps:
        G, r = step_system(trunk, x[k], v[k], a[k])
        q, R = np.linalg.qr(G / f_ref)
        systems.append((G, r, R, q.T @ (r / f_ref)))
    lam = 1e-4
    # The fast path (canonical data + Clarabel directly) and cvxpy's own problem.solve on
    # the same problem, each built once and compiled outside the timing.
    problem = StepProblem(trunk)
    reference = StepProblem(trunk, fast=False)
    f_prev = np.zeros(problem.n)
    problem.solve(systems[0][2], systems[0][3], f_prev, lam)
    reference.solve(systems[0][2], systems[0][3], f_prev, lam)

    long_max, rad_max = force_bounds_N(trunk)
    w = 1.0 / np.stack([long_max, long_max, rad_max], -1).ravel()
    # least_squares variables: (dorsal, ventral, radial) tensions, so the tension-only
    # constraints become box bounds; T maps them back to (dF_L, F_mL, F_R).
    T = np.zeros((problem.n, problem.n))
    for s in range(problem.n // 3):
        T[3 * s, 3 * s], T[3 * s, 3 * s + 1] = 1.0, -1.0
        T[3 * s + 1, 3 * s], T[3 * s + 1, 3 * s + 1] = 0.5, 0.5
        T[3 * s + 2, 3 * s + 2] = 1.0
    hi = np.stack([long_max, long_max, rad_max], -1).ravel()

    def rel_gap(f, f_base):
        return float(np.linalg.norm(f - f_base) / max(np.linalg.norm(f_base), 1e-9))

    wall = {"fast": [], "cvxpy_solve": [], "rebuilt": [], "lsq": []}
    cpu = {"fast": [], "cvxpy_solve": []}
    agree_lsq, gap_solve, gap_rebuilt, active, statuses = [], [], [], [], set()
    for G, r, R, c in systems:
        start, start_cpu = time.perf_counter(), time.process_time()
        f_dpp, status, n_active = problem.solve(R, c, f_prev, lam)
        wall["fast"].append(time.perf_counter() - start)
        cpu["fast"].append(time.process_time() - start_cpu)
        statuses.add(status)
        active.append(n_active)

        start, start_cpu = time.perf_counter(), time.process_time()
        f_solve, _, n_active_solve = reference.solve(R, c, f_prev, lam)
        wall["cvxpy_solve"].append(time.perf_counter() - start)
        cpu["cvxpy_solve"].append(time.process_time() - start_cpu)
        gap_solve.append(rel_gap(f_solve, f_dpp))
        if n_active_solve != n_active:
            statuses.add("active-bound count differs from problem.solve")

        start = time.perf_counter()
        fresh = StepProblem(trunk, fast=False)
        f_fresh, _, _ = fresh.solve(R, c, f_prev, lam)
        wall["rebuilt"].append(time.perf_counter() - start)
        gap_rebuilt.append(rel_gap(f_fresh, f_dpp))

        def residual(z):
            f = T @ z
            return np.concatenate([R @ f - c, np.sqrt(TIKHONOV_WEIGHT) * w * f,
                                   np.sqrt(lam) * w * (f - f_prev)])

        jac = np.vstack([R @ T, np.sqrt(TIKHONOV_WEIGHT) * w[:, None] * T, np.sqrt(lam) * w[:, None] * T])
        start = time.perf_counter()
        sol = least_squares(residual, np.clip(np.linalg.pinv(T) @ f_prev, 0, hi), jac=lambda z: jac,
                            bounds=(np.zeros(problem.n), hi), method="trf")
        wall["lsq"].append(time.perf_counter() - start)
        agree_lsq.append(rel_gap(T @ sol.x, f_dpp))
        f_prev = f_dpp
    ms = {key: 1e3 * float(np.median(val)) for key, val in wall.items()}
    cpu_ms = {key: 1e3 * float(np.median(val)) for key, val in cpu.items()}
    return {
        "n_steps": int(n_steps),
        "solver": problem.solver,
        "cvxpy_version": cp.__version__,
        "path": "canonical data once (get_problem_data), per step tensor refresh + Clarabel update/solve",
        "target_ms_per_step": 2.0,
        "ms_per_step_dpp_warm": ms["fast"],
        "cpu_ms_per_step_dpp_warm": cpu_ms["fast"],
        "ms_per_step_cvxpy_solve": ms["cvxpy_solve"],
        "cpu_ms_per_step_cvxpy_solve": cpu_ms["cvxpy_solve"],
        "speedup_dpp_vs_cvxpy_solve": ms["cvxpy_solve"] / ms["fast"],
        "cpu_speedup_dpp_vs_cvxpy_solve": cpu_ms["cvxpy_solve"] / cpu_ms["fast"],
        "ms_per_step_rebuilt": ms["rebuilt"],
        "ms_per_step_scipy_least_squares": ms["lsq"],
        "speedup_dpp_vs_rebuilt": ms["rebuilt"] / ms["fast"],
        "least_squares_rel_gap_to_dpp": float(np.median(agree_lsq)),
        "least_squares_rel_gap_to_dpp_max": float(np.max(agree_lsq)),
        "dpp_vs_cvxpy_solve_rel_gap": float(np.max(gap_solve)),
        "dpp_vs_rebuilt_rel_gap": float(np.max(gap_rebuilt)),
        "steps_with_active_bounds": int(np.sum(np.array(active) > 0)),
        "statuses": sorted(statuses),
        "load_average_start_end": [float(load_start), float(os.getloadavg()[0])],
    }


def run(quick: bool = False) -> dict:
    """All elephant benchmarks; see the module docstring."""
    import os

    return {
        "model": "elephant",
        "quick": bool(quick),
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0]},
        "forward": _forward(quick),
        "force_estimation_step": _estimation(quick),
        "rod_vs_pyelastica": rod_vs_pyelastica(quick),
    }
