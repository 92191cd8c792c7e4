"""Batched forward dynamics of the trunk: M q'' + K0(q) + F_act(q) = F_ext.

Contract: :func:`simulate_batch` advances B trunks at once with velocity Verlet
(kick-drift-kick; one force evaluation per step, second order, symplectic without damping).
Inputs are per-segment forces (B, n_ctrl, 9, 3) = (dF_L, F_mL, F_R), or per-rod active
tensions (B, n_ctrl, R), held constant over each control interval of 1/control_hz s (the
paper drives its model at 100 Hz). It returns a :class:`BatchTrajectory` sampled at
record_hz. Same inputs give the same output; no randomness here.

Time step: the default is the explicit bound of :func:`trunklab.datagen.elephant.rods.stable_time_step`
rounded down so that it divides the control and record periods exactly. Velocity-dependent
forces (Kelvin-Voigt, drag) use the half-step velocity, the usual explicit treatment
(first order in the damping force only; the measured tip gap to solve_ivp stays far below
1 mm, see ``trunklab bench``).

Initial state: the static equilibrium under the first control interval's forces (computed
once per distinct first control), at rest, unless positions/velocities are given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np
from trunklab.datagen.progress import progress_bar

from trunklab.datagen.elephant.geometry import NODES_PER_SECTION
from trunklab.datagen.elephant.kernel import BatchKernel, padded_batch
from trunklab.datagen.elephant.node_forces import batch_node_forces
from trunklab.datagen.elephant.rods import stable_time_step
from trunklab.datagen.elephant.statics import static_equilibrium
from trunklab.datagen.elephant.trunk import ElephantTrunk
from trunklab.datagen.errors import InputError

CONTROL_HZ = 100.0


@dataclass(frozen=True)
class BatchTrajectory:
    """Recorded motion of a batch of trunks."""

    t_s: np.ndarray  # (n_t,)
    positions_m: np.ndarray  # (B, n_t, N, 3)
    velocities_m_s: np.ndarray | None  # (B, n_t, N, 3); None when not recorded
    dt_s: float
    controls_N: np.ndarray  # (B, n_ctrl, R) active tensions per control interval
    record_control: np.ndarray  # (n_t,) index of the control applied at each record

    @property
    def active_tension_N(self) -> np.ndarray:
        """(B, n_t, R): the active tensions applied at each recorded instant."""
        return self.controls_N[:, self.record_control]

    @property
    def centres_m(self) -> np.ndarray:
        """Backbone centres O of the sections, (B, n_t, n_sections, 3)."""
        return self.positions_m[:, :, ::NODES_PER_SECTION, :]


def default_time_step(trunk: ElephantTrunk, record_hz: float = 100.0,
                      control_hz: float = CONTROL_HZ) -> float:
    """The stable step, rounded down to divide the control and record periods."""
    bound = stable_time_step(trunk.rod_system, trunk.rest_positions_m)
    period = 1.0 / math.lcm(int(round(record_hz)), int(round(control_hz)))
    return period / math.ceil(period / bound)


def capped_time_step(trunk: ElephantTrunk, record_hz: float = 100.0,
                     control_hz: float = CONTROL_HZ) -> float:
    """:func:`default_time_step`, never longer than the uniform 1e6 Pa trunk's.

    Why the cap: the bound is computed at rest, and active tension adds geometric stiffness
    T / l that does not soften with E; a softened trunk (a gradient, softer regions,
    anisotropy) would get a longer step that its tensed reaches do not tolerate (on
    ``sweeps/elephant_gradients.toml`` every row that went unstable at its own 2-2.5 ms step
    runs at the 1 ms cap). The sweeps and the diagnosis both use it.
    """
    return min(default_time_step(trunk, record_hz, control_hz), _uniform_step(record_hz, control_hz))


@lru_cache(maxsize=None)
def _uniform_step(record_hz: float, control_hz: float) -> float:
    return default_time_step(ElephantTrunk(), record_hz, control_hz)


def _equilibria(trunks: list, first_tensions: np.ndarray) -> np.ndarray:
    out = np.empty((first_tensions.shape[0], trunks[0].n_nodes, 3))
    cache: dict[tuple, np.ndarray] = {}
    for b, tens in enumerate(first_tensions):
        trunk = trunks[b % len(trunks)]
        key = (id(trunk), tens.tobytes())
        if key not in cache:
            cache[key] = static_equilibrium(trunk.rod_system, tens,
                                            rest_positions_m=trunk.rest_positions_m)
        out[b] = cache[key]
    return out


def _as_trunks(trunk, batch_hint: int | None) -> list:
    """One trunk for the whole batch, or one per batch member sharing one geometry."""
    if isinstance(trunk, ElephantTrunk):
        return [trunk]
    trunks = list(trunk)
    if not trunks or not all(isinstance(t, ElephantTrunk) for t in trunks):
        raise InputError("trunk must be an ElephantTrunk or a sequence of them")
    first = trunks[0].topology
    for t in trunks[1:]:
        if not (np.array_equal(t.topology.rod_rest_length_m, first.rod_rest_length_m)
                and np.array_equal(t.topology.node_mass_kg, first.node_mass_kg)
                and t.baseline_drag_per_s == trunks[0].baseline_drag_per_s):
            raise InputError("trunks batched together must share geometry, masses and drag")
    if batch_hint is not None and len(trunks) != batch_hint:
        raise InputError(f"{len(trunks)} trunks for a batch of {batch_hint}")
    return trunks


@dataclass(frozen=True)
class _Clock:
    """Steps of one simulation: how many, and every how many steps a record and a control
    switch fall."""

    dt_s: float
    n_steps: int
    per_record: int
    per_control: int
    n_ctrl: int

    def control_at(self, step: int) -> int:
        return min(step // self.per_control, self.n_ctrl - 1)


def _batch_controls(trunk: ElephantTrunk, segment_forces, rod_tensions_N) -> np.ndarray:
    """Active tensions (B, n_ctrl, R) from per-segment forces or given per rod, checked."""
    if rod_tensions_N is None:
        if segment_forces is None:
            raise InputError("give segment_forces (B, n_ctrl, 9, 3) or rod_tensions_N")
        f = np.asarray(segment_forces, dtype=float)
        if f.ndim != 4:
            raise InputError(f"segment_forces must be (B, n_ctrl, 9, 3), got shape {f.shape}")
        return trunk.rod_tensions(f)  # clipped; the force map is shared
    controls = np.asarray(rod_tensions_N, dtype=float)
    if controls.ndim != 3 or controls.shape[2] != trunk.topology.n_rods:
        raise InputError(f"rod_tensions_N must be (B, n_ctrl, {trunk.topology.n_rods})")
    if not np.all(np.isfinite(controls)):
        raise InputError("rod_tensions_N contain NaN or inf")
    return controls


def _kernel(trunks: list, pad: np.ndarray) -> BatchKernel:
    """The accelerations of the padded batch: per-member stiffness and damping where the
    trunks differ, and the effects' node-force hooks where any has one."""
    per_member = None
    if len(trunks) > 1:
        per_member = (np.stack([trunks[b].rod_stiffness_N_m for b in pad], axis=1),
                      np.stack([trunks[b].rod_damping_N_s_m for b in pad], axis=1))
    members = np.minimum(pad, len(trunks) - 1)  # one trunk for all, or one per member
    return BatchKernel(trunks[0].rod_system, pad.size, per_member, batch_node_forces(trunks, members))


def _integrate(accelerations: BatchKernel, x, v, ctrl_T, clock: _Clock, record_velocities: bool,
               progress: bool):
    """Velocity Verlet in place on x and v; returns the records (n_rec, N, 3, B) of positions
    and (optionally) velocities, and the control index applied at each record."""
    n_rec = clock.n_steps // clock.per_record + 1
    rec_x = np.empty((n_rec,) + x.shape)
    rec_v = np.empty_like(rec_x) if record_velocities else None
    rec_tension_idx = np.empty(n_rec, dtype=np.int64)
    rec_x[0], rec_tension_idx[0] = x, 0
    if rec_v is not None:
        rec_v[0] = v
    acc = accelerations(x, v, ctrl_T[0])
    # Steps are taken in chunks between events (a control switch, a record); within a
    # chunk the control is constant and the kernel runs the steps in one compiled loop.
    chunk = math.gcd(clock.per_control, clock.per_record)
    bar = progress_bar(total=clock.n_steps, enabled=progress, desc="rod dynamics", mininterval=0.5, leave=False)
    step = 0
    while step < clock.n_steps:
        n = min(chunk, clock.n_steps - step)
        # Every step's closing half-kick uses the control of the interval it integrates.
        acc = accelerations.advance(x, v, acc, ctrl_T[clock.control_at(step)], n, clock.dt_s)
        step += n
        bar.update(n)
        # At a control switch the opening half-kick of the next step gets a fresh evaluation
        # with the new control (otherwise each switch costs an O(dt) impulse error).
        next_ctrl = clock.control_at(step)
        if step % clock.per_control == 0 and next_ctrl != (step - 1) // clock.per_control:
            acc = accelerations(x, v, ctrl_T[next_ctrl])
        if step % clock.per_record == 0:
            r = step // clock.per_record
            rec_x[r] = x
            if rec_v is not None:
                rec_v[r] = v
            rec_tension_idx[r] = next_ctrl
    bar.close()
    return rec_x, rec_v, rec_tension_idx


def simulate_batch(
    trunk: "ElephantTrunk | Sequence[ElephantTrunk]",
    segment_forces: np.ndarray | None,
    duration_s: float,
    dt_s: float | None = None,
    record_hz: float = 100.0,
    control_hz: float = CONTROL_HZ,
    rod_tensions_N: np.ndarray | None = None,
    initial_positions_m: np.ndarray | None = None,
    initial_velocities_m_s: np.ndarray | None = None,
    progress: bool = False,
    record_velocities: bool = True,
) -> BatchTrajectory:
    """Simulate B trunks for ``duration_s`` seconds; see the module docstring.

    ``trunk`` may be one model for the whole batch or a sequence of B models that share
    the geometry (for example one per effect strength of a sweep): their stiffness and
    damping then differ per batch member and the step is the smallest stable one.
    ``record_velocities=False`` leaves ``velocities_m_s`` None (one large array fewer for
    callers that use positions only).
    """
    n_given = None if isinstance(trunk, ElephantTrunk) else len(trunk)
    trunks = _as_trunks(trunk, None)
    controls = _batch_controls(trunks[0], segment_forces, rod_tensions_N)
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s must be > 0, got {duration_s!r}")
    batch, n_ctrl, _ = controls.shape
    if n_given is not None and n_given != batch:
        raise InputError(f"{n_given} trunks for a batch of {batch}")
    dt = min(default_time_step(t, record_hz, control_hz) for t in trunks) if dt_s is None else float(dt_s)
    if not dt > 0:
        raise InputError(f"dt_s must be > 0, got {dt_s!r}")
    clock = _Clock(dt_s=dt, n_steps=int(round(duration_s / dt)),
                   per_record=max(1, int(round(1.0 / (record_hz * dt)))),
                   per_control=max(1, int(round(1.0 / (control_hz * dt)))), n_ctrl=n_ctrl)
    x0 = _equilibria(trunks, controls[:, 0]) if initial_positions_m is None else \
        np.broadcast_to(np.asarray(initial_positions_m, float), (batch, trunks[0].n_nodes, 3))
    v0 = np.zeros_like(x0) if initial_velocities_m_s is None else \
        np.broadcast_to(np.asarray(initial_velocities_m_s, float), x0.shape)
    # The kernel runs a padded batch (copies of the last member, dropped at the end).
    pad = np.minimum(np.arange(padded_batch(batch)), batch - 1)
    # Internal layout (node, xyz, batch): rod end gathers are contiguous row takes.
    x = np.ascontiguousarray(np.transpose(x0[pad], (1, 2, 0)))  # writable copies
    v = np.ascontiguousarray(np.transpose(v0[pad], (1, 2, 0)))
    # (n_ctrl, R, B), filled in place: large per-call arrays are kept few, because a Dask
    # worker (MALLOC_TRIM_THRESHOLD_ set) maps and first-touches every one of them afresh.
    ctrl_T = np.empty((n_ctrl, controls.shape[2], pad.size))
    ctrl_T[..., :batch] = np.transpose(controls, (1, 2, 0))
    ctrl_T[..., batch:] = controls[-1][..., None]  # padding: copies of the last member
    rec_x, rec_v, rec_tension_idx = _integrate(_kernel(trunks, pad), x, v, ctrl_T, clock,
                                                record_velocities, progress)
    return BatchTrajectory(
        t_s=np.arange(rec_x.shape[0]) * clock.per_record * dt,
        positions_m=np.transpose(rec_x[..., :batch], (3, 0, 1, 2)),
        velocities_m_s=None if rec_v is None else np.transpose(rec_v[..., :batch], (3, 0, 1, 2)),
        dt_s=dt,
        controls_N=controls,
        record_control=rec_tension_idx,
    )
