"""``rod_vs_pyelastica``: our compiled rod batch against PyElastica on the same trunk, in one process.

Contract: :func:`rod_vs_pyelastica(quick)` returns the ratio entry ``{"speedup": ..., "accuracy":
{...}, ...}`` (``speedup``: PyElastica's seconds per trajectory over ours at batch 32), or
``{"speedup": None, "status": "skipped", ...}`` where PyElastica (the ``peers`` extra) is not
installed. Not a test: nothing here asserts a time.

The same trunk on both sides: 1.85 m, 100 kg, radius 0.20 -> 0.05 m, E = 1e6 Pa (PyElastica's
shear modulus E/3, incompressible tissue), base clamped, gravity, mass-proportional drag
2 /s (ours ``baseline_drag_per_s``; PyElastica's ``AnalyticalLinearDamper``). PyElastica's
rod has 45 elements (46 nodes along the axis against our 10 sections of 5 nodes; the
sections fall on every fifth node), is stepped by its ``PositionVerlet`` at its recommended
dt = 0.01 dx (rounded down to divide the 10 ms frame), and is bent by the same muscle
moments as ours: a bending stress on the dorsal side, M_i = sigma pi r_i^3 / 8 per
segment i (Gaussian along the trunk), which our truss carries as a pure couple on the
segment's dorsal and ventral rods (+-M_i / (2 r_i), no tone, no net axial force) and
PyElastica as an internal active couple (rest curvature M / B) on the joints of that
segment. The reach: the moment rises by a minimum-jerk blend over 1.6 s and holds to 2 s.

Timing: PyElastica's JIT warm-up (its first construction and step, numba compiling or
loading its cache) and its settling to the hanging equilibrium are excluded and reported;
our compiled kernel is warmed by one call first. PyElastica runs one trajectory at a time;
ours is timed at batch 32 (per trajectory) and at batch 1, each from the static equilibrium
of its start (ours solves it inside the call, which is timed).

Accuracy: section 5 (mid-trunk, 0.82 m from the base) and tip positions of both models on a
static case (the full moment held; PyElastica settled with an extra drag) and over the
reach; and, to say which model the static gap comes from, both without gravity against the
continuum's closed form (:func:`closed_form_bend_m`, kappa = M / (E I)). They are different models: a pin-jointed truss whose segments have the bending,
shear and axial stiffness of the continuum cylinder they stand for, against a Cosserat
rod with the same E I, G A, E A of its own cross-sections; the truss's segment stiffness
is uniform per segment and its diagonals and core add their own compliance, so the two
bend alike to some percent, not to the integrators' tolerance.
"""

from __future__ import annotations

import math
import time

import numpy as np

LENGTH_M, MASS_KG, BASE_RADIUS_M, TIP_RADIUS_M = 1.85, 100.0, 0.20, 0.05
YOUNGS_MODULUS_PA, GRAVITY_M_S2, DRAG_PER_S = 1.0e6, 9.81, 2.0
N_ELEMENTS, N_SEGMENTS = 45, 9
FRAME_HZ = 100.0
BEND_KPA, BUMP_CENTRE, BUMP_WIDTH = 200.0, 0.6, 0.3
DURATION_S, RISE_S = 2.0, 1.6
SETTLE_S, SETTLE_DRAG_PER_S = 1.5, 30.0
BATCH = 32
MID_SECTION = 5  # 1-based, base to tip


def _segment_moments_Nm() -> np.ndarray:
    """The held muscle moment of each segment (N m): sigma pi r^3 / 8 on a Gaussian."""
    x = (np.arange(N_SEGMENTS) + 0.5) / N_SEGMENTS
    r = BASE_RADIUS_M + (TIP_RADIUS_M - BASE_RADIUS_M) * x
    return BEND_KPA * 1e3 * math.pi * r**3 / 8.0 * np.exp(-0.5 * ((x - BUMP_CENTRE) / BUMP_WIDTH) ** 2)


def _blend(t: np.ndarray) -> np.ndarray:
    u = np.clip(np.asarray(t, dtype=float) / RISE_S, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)


def pyelastica_dt() -> float:
    frame = 1.0 / FRAME_HZ
    return frame / math.ceil(frame / (0.01 * LENGTH_M / N_ELEMENTS))


class _PyElasticaTrunk:
    """One PyElastica simulation of the trunk: built, settled, then stepped by frames."""

    def __init__(self, static: bool, gravity_m_s2: float = GRAVITY_M_S2):
        import elastica as ea

        class Collection(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
            pass

        edges = np.linspace(0.0, 1.0, N_ELEMENTS + 1)
        radius = BASE_RADIUS_M + (TIP_RADIUS_M - BASE_RADIUS_M) * 0.5 * (edges[1:] + edges[:-1])
        density = MASS_KG / float(np.sum(np.pi * radius**2 * LENGTH_M / N_ELEMENTS))
        rod = ea.CosseratRod.straight_rod(N_ELEMENTS, np.zeros(3), np.array([0.0, 0.0, -1.0]),
                                          np.array([1.0, 0.0, 0.0]), LENGTH_M, radius, density,
                                          youngs_modulus=YOUNGS_MODULUS_PA, shear_modulus=YOUNGS_MODULUS_PA / 3)
        # Joint j sits at node j + 1; a joint on a section boundary takes the mean of both segments.
        per_segment = N_ELEMENTS // N_SEGMENTS
        moments = _segment_moments_Nm()
        joint = np.arange(1, N_ELEMENTS)
        inner = moments[np.minimum(joint // per_segment, N_SEGMENTS - 1)]
        before = moments[np.maximum((joint - 1) // per_segment, 0)]
        joint_moment = np.where(joint % per_segment == 0, 0.5 * (inner + before), inner)
        self.dt = pyelastica_dt()
        owner = self

        class Muscles(ea.NoForces):
            def apply_forces(self, system, time=0.0):
                t = float(time) - owner.t_start
                if t < 0.0:
                    system.external_forces[...] -= SETTLE_DRAG_PER_S * system.mass * system.velocity_collection
                level = 1.0 if static else float(_blend(max(t, 0.0)))
                system.rest_kappa[1] = level * joint_moment / system.bend_matrix[1, 1]

        self.t_start = SETTLE_S if not static else 1e9
        sim = Collection()
        sim.append(rod)
        sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
        sim.add_forcing_to(rod).using(ea.GravityForces, acc_gravity=np.array([0.0, 0.0, -gravity_m_s2]))
        sim.add_forcing_to(rod).using(Muscles)
        sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=DRAG_PER_S, time_step=self.dt)
        sim.finalize()
        self.sim, self.rod, self.stepper, self.time = sim, rod, ea.PositionVerlet(), 0.0
        self.per_frame = int(round(1.0 / (FRAME_HZ * self.dt)))

    def sections_m(self) -> np.ndarray:
        return self.rod.position_collection[:, :: N_ELEMENTS // N_SEGMENTS].T.copy()

    def run_frames(self, n_frames: int) -> np.ndarray:
        """Section centres (n_frames + 1, 10, 3), the current state first."""
        out = [self.sections_m()]
        for _ in range(n_frames):
            for _ in range(self.per_frame):
                self.time = self.stepper.step(self.sim, self.time, self.dt)
            out.append(self.sections_m())
        return np.array(out)


def _our_tensions(trunk, levels: np.ndarray) -> np.ndarray:
    """Rod tensions (n_ctrl, R): the segment moments as pure couples on dorsal/ventral rods."""
    topo = trunk.topology
    r = trunk.geometry.radius_at(topo.rest_positions_m[::5, 2] * -1.0)
    out = np.zeros((levels.size, topo.n_rods))
    moments = _segment_moments_Nm()
    for kind, sign in (("dorsal", 1.0), ("ventral", -1.0)):
        rods = np.flatnonzero(topo.rod_kind == kind)
        seg = topo.rod_segment[rods]
        arm = 0.5 * (r[seg] + r[seg + 1])
        out[:, rods] = sign * levels[:, None] * moments[seg] / (2.0 * arm)
    return out


def closed_form_bend_m(n: int = 4000) -> np.ndarray:
    """The 10 section centres (10, 3) of the trunk without gravity under the held muscle
    moments, from the continuum's own law: an internal couple M on an inextensible,
    unshearable rod gives the curvature kappa = M / (E I), I = pi r^4 / 4, so the
    centreline is the integral of the angle theta(s) = int kappa ds (exact, no small-angle
    approximation; midpoint rule on ``n`` steps)."""
    ds = LENGTH_M / n
    x = (np.arange(n) + 0.5) / n
    r = BASE_RADIUS_M + (TIP_RADIUS_M - BASE_RADIUS_M) * x
    moment = _segment_moments_Nm()[np.minimum((x * N_SEGMENTS).astype(int), N_SEGMENTS - 1)]
    theta = np.cumsum(moment / (YOUNGS_MODULUS_PA * math.pi * r**4 / 4.0)) * ds
    px = np.concatenate([[0.0], np.cumsum(np.sin(theta)) * ds])
    pz = np.concatenate([[0.0], -np.cumsum(np.cos(theta)) * ds])
    idx = np.round(np.linspace(0, n, N_SEGMENTS + 1)).astype(int)
    return np.stack([px[idx], np.zeros(idx.size), pz[idx]], axis=-1)


def _gaps(ours: np.ndarray, theirs: np.ndarray) -> dict:
    tip = np.linalg.norm(ours[:, -1] - theirs[:, -1], axis=-1)
    mid = np.linalg.norm(ours[:, MID_SECTION - 1] - theirs[:, MID_SECTION - 1], axis=-1)
    travel = float(np.max(np.linalg.norm(theirs[:, -1] - theirs[0, -1], axis=-1)))
    return {"tip_max_gap_m": float(tip.max()), "tip_final_gap_m": float(tip[-1]),
            "mid_max_gap_m": float(mid.max()), "mid_final_gap_m": float(mid[-1]),
            "tip_travel_pyelastica_m": travel}


def rod_vs_pyelastica(quick: bool = True) -> dict:
    try:
        import elastica  # noqa: F401
    except ImportError:
        return {"speedup": None, "status": "skipped",
                "reason": "PyElastica is not installed (pip install -e '.[peers]')"}
    from trunklab.datagen.elephant.dynamics import CONTROL_HZ, simulate_batch
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    trunk = ElephantTrunk()
    n_frames = int(round(DURATION_S * FRAME_HZ))
    n_ctrl = int(round(DURATION_S * CONTROL_HZ))
    reach = _our_tensions(trunk, _blend(np.arange(n_ctrl) / CONTROL_HZ))[None]
    held = _our_tensions(trunk, np.ones(1))[None]

    start = time.perf_counter()
    _PyElasticaTrunk(static=False).run_frames(1)
    warmup = time.perf_counter() - start
    start = time.perf_counter()
    peer = _PyElasticaTrunk(static=False)
    peer.run_frames(int(round(SETTLE_S * FRAME_HZ)))  # to the hanging equilibrium, untimed
    settle = time.perf_counter() - start
    start, start_cpu = time.perf_counter(), time.process_time()
    theirs = peer.run_frames(n_frames)
    t_peer, cpu_peer = time.perf_counter() - start, time.process_time() - start_cpu

    simulate_batch(trunk, None, 0.02, rod_tensions_N=np.repeat(reach, BATCH, 0)[:, :2])  # compiled-code warm-up
    repeats = 1 if quick else 3
    one, big, cpu_big = [], [], []
    for _ in range(repeats):
        start = time.perf_counter()
        ours = simulate_batch(trunk, None, DURATION_S, rod_tensions_N=reach, record_velocities=False)
        one.append(time.perf_counter() - start)
        start, start_cpu = time.perf_counter(), time.process_time()
        simulate_batch(trunk, None, DURATION_S, rod_tensions_N=np.repeat(reach, BATCH, 0), record_velocities=False)
        big.append((time.perf_counter() - start) / BATCH)
        cpu_big.append((time.process_time() - start_cpu) / BATCH)
    t_one, t_big = float(np.median(one)), float(np.median(big))

    static_peer = _PyElasticaTrunk(static=True)
    static_theirs = static_peer.run_frames(int(round(3.0 * FRAME_HZ)))[-1:]  # settled under the extra drag
    static_ours = simulate_batch(trunk, None, 0.01, rod_tensions_N=held, record_velocities=False)
    ours_reach = ours.positions_m[0, :, ::5]
    # Which model the static gap comes from: both without gravity against the closed form.
    exact = closed_form_bend_m()[None]
    weightless = ElephantTrunk(gravity_m_s2=0.0)
    ours_weightless = simulate_batch(weightless, None, 0.01, rod_tensions_N=_our_tensions(weightless, np.ones(1))[None],
                                     record_velocities=False).positions_m[0, :1, ::5]
    theirs_weightless = _PyElasticaTrunk(static=True, gravity_m_s2=0.0).run_frames(int(round(3.0 * FRAME_HZ)))[-1:]
    return {
        "speedup": t_peer / t_big,
        "speedup_single_trajectory": t_peer / t_one,
        "seconds_per_trajectory_pyelastica": t_peer,
        "seconds_per_trajectory_batch32": t_big,
        "seconds_per_trajectory_batch1": t_one,
        # On a shared machine CPU time estimates the uncontended wall time (both single-threaded).
        "cpu_speedup": cpu_peer / float(np.median(cpu_big)),
        "cpu_seconds_per_trajectory_pyelastica": cpu_peer,
        "cpu_seconds_per_trajectory_batch32": float(np.median(cpu_big)),
        "pyelastica_jit_warmup_s": warmup,
        "pyelastica_settle_s": settle,
        "pyelastica_dt_s": peer.dt,
        "pyelastica_steps": int(n_frames * peer.per_frame),
        "ours_dt_s": float(ours.dt_s),
        "duration_s": DURATION_S,
        "batch_size": BATCH,
        "n_elements_pyelastica": N_ELEMENTS,
        "accuracy": {"static": _gaps(static_ours.positions_m[0, :1, ::5], static_theirs),
                     "reach": _gaps(ours_reach, theirs[: ours_reach.shape[0]]),
                     "no_gravity_ours_vs_closed_form": _gaps(ours_weightless, exact),
                     "no_gravity_pyelastica_vs_closed_form": _gaps(theirs_weightless, exact)},
        "accuracy_note": ("section 5 (mid-trunk) and tip of a pin-jointed truss against a Cosserat rod "
                          "under the same muscle moments; they differ as models, not as integrators. "
                          "Without gravity both are compared with the closed form kappa = M / (E I): "
                          "the one further from it carries the static gap"),
    }
