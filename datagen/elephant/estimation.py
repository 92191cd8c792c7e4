"""Active-force estimation from motion: one small convex problem per time step (cvxpy).

Contract: :func:`estimate_forces(trunk, t_s, positions_m)` returns a :class:`ForceEstimate`
with the per-segment forces (n_t, 9, 3) = (dF_L, F_mL, F_R) that best explain the
measured node accelerations given the current rod geometry, plus a per-step report
(relative residual, active bounds, solver status) and a ``failed`` mask. A failed or
inaccurate solve is flagged, never hidden or silently replaced (a failed step leaves the
smoothness anchor f_prev at the last good step).

Why per segment and not per rod: the per-rod forces of the 72 muscle rods are in principle
identifiable from all 50 nodes' accelerations (the muscle sub-truss has no self-stress
state), but measurements give only the 10 backbone centres, from which the outer nodes are
reconstructed by rule rather than measured; single lateral or radial rods are then not
identifiable, while the paper's three per-segment variables are. So this estimator works in
the paper's variables, and the 2 % recovery target applies to dF_L, F_mL and F_R.

Each step k solves (the paper's lsqnonlin inside ode45, replaced by a convex problem)::

    minimise  ||G_k f - r_k||^2 / F0^2 + lam_T ||W f||^2 + lam_S ||W (f - f_{k-1})||^2
    s.t.      F_mL -+ dF_L / 2 >= 0          (dorsal and ventral rods only pull)
              F_mL +- dF_L / 2 <= F_max,L    (physiological upper bound)
              0 <= F_R <= F_max,R

r_k = M a_k - F_passive(q_k, v_k) - m g + drag is the force the muscles must supply,
G_k (135 x 27) maps the per-segment forces through the current rod directions, F0 = m_total
g, and W = diag(1 / bound) makes the weights dimensionless. The solver works in u = W f
(each force over its bound). With G / F0 = Q R, the three quadratic terms are folded into
one ||R' u - c'||^2 (R' the Cholesky factor of S R^T R S + (lam_T + lam_S) I, S = W^-1,
27 x 27), so the problem has one atom, one constant matrix inequality and two small
Parameters.

Solving: :class:`StepProblem` is a DPP cvxpy problem built once. By default each step is
re-solved from its canonical data (:mod:`canonical_solve`: cvxpy canonicalises once, each
step refreshes only the parameter-dependent solver data and calls Clarabel directly): about
a quarter of the CPU time of ``problem.solve(warm_start=True)`` (``trunklab bench``), which
stays available (``fast=False``) and gives the same numbers (same canonical data, solver
and settings).

Differentiation: positions (for the rod geometry), velocities and accelerations come from
one Savitzky-Golay filter (window 11 samples = 0.11 s at 100 Hz, cubic), which smooths
marker noise while following 1-3 s reaches; the window is a documented choice, not tuned
per trial.

Weights: lam_T = 1e-6 only keeps the problem strictly convex. lam_S is chosen by the
L-curve (:func:`choose_smoothness_weight`): the corner of maximum curvature of
(log residual, log roughness) over a log grid. Bounds: F_max = 300 kPa (peak isometric
stress of vertebrate skeletal muscle, about 0.2-0.3 MPa) times the rod's rest area.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_triangular
from scipy.signal import savgol_filter

from trunklab.datagen.elephant.rods import internal_forces
from trunklab.datagen.elephant.synthetic import muscle_areas_m2
from trunklab.datagen.elephant.trunk import ElephantTrunk
from trunklab.datagen.errors import InputError

MAX_MUSCLE_STRESS_PA = 3.0e5
SG_WINDOW, SG_POLYORDER = 11, 3
TIKHONOV_WEIGHT = 1e-6
OK_STATUSES = ("optimal",)
# Clarabel settings, the same on the fast and the problem.solve path. Iterative refinement
# of the KKT solves is off: in the scaled variables the KKT system is well conditioned, and
# with it off the solutions change by 2e-13 to 3e-10 and agree with scipy's bounded least
# squares exactly as well (1.3e-8 median, 1.1e-6 worst over 15 steps with active bounds),
# for a quarter less time per step.
SOLVER_SETTINGS = {"iterative_refinement_enable": False}


@dataclass(frozen=True)
class ForceEstimate:
    """Estimated per-segment forces and the per-step solver report."""

    t_s: np.ndarray  # (n_t,)
    segment_forces_N: np.ndarray  # (n_t, 9, 3) dF_L, F_mL, F_R
    residual_rel: np.ndarray  # (n_t,) ||G f - r|| / ||r||
    n_active_bounds: np.ndarray  # (n_t,) constraints active at the solution
    status: list  # solver status per step
    failed: np.ndarray  # (n_t,) bool: status not optimal
    smoothness_weight: float
    solve_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def report(self) -> dict:
        return {
            "n_steps": int(self.t_s.size),
            "n_failed": int(self.failed.sum()),
            "failed_steps": [int(k) for k in np.flatnonzero(self.failed)],
            "residual_rel_median": float(np.median(self.residual_rel)),
            "residual_rel_max": float(np.max(self.residual_rel)),
            "steps_with_active_bounds": int(np.sum(self.n_active_bounds > 0)),
            "smoothness_weight": self.smoothness_weight,
            "solve_time_ms_median": float(1e3 * np.median(self.solve_time_s)) if self.solve_time_s.size else None,
        }


def force_bounds_N(trunk: ElephantTrunk) -> tuple[np.ndarray, np.ndarray]:
    """Upper bounds (9,) on a longitudinal rod's and a radial rod's tension."""
    a_long, a_rad = muscle_areas_m2(trunk)
    return MAX_MUSCLE_STRESS_PA * a_long, MAX_MUSCLE_STRESS_PA * a_rad


def differentiate(t_s: np.ndarray, positions_m: np.ndarray):
    """Savitzky-Golay smoothed positions, velocities and accelerations of (n_t, ...) samples."""
    t = np.asarray(t_s, dtype=float)
    dt = np.diff(t)
    if t.size < SG_WINDOW:
        raise InputError(f"trajectory has {t.size} samples; at least {SG_WINDOW} needed")
    if np.any(dt <= 0):
        raise InputError("t_s must increase strictly")
    if np.ptp(dt) > 1e-6 * dt.mean():
        raise InputError("t_s must be uniformly sampled for Savitzky-Golay differentiation")
    h = float(dt.mean())
    pos = savgol_filter(positions_m, SG_WINDOW, SG_POLYORDER, deriv=0, axis=0)
    vel = savgol_filter(positions_m, SG_WINDOW, SG_POLYORDER, deriv=1, delta=h, axis=0)
    acc = savgol_filter(positions_m, SG_WINDOW, SG_POLYORDER, deriv=2, delta=h, axis=0)
    return pos, vel, acc


class StepProblem:
    """The per-step problem, built once with cp.Parameter and re-solved from its canonical data.

    ``solve`` (``fast=True``, the default) re-solves through :class:`CanonicalClarabel`:
    canonicalised once, then per step only the parameter-dependent solver data are refreshed
    and Clarabel is called directly. ``fast=False`` keeps ``problem.solve(warm_start=True)``;
    both give the same canonical problem to the same solver with the same settings.
    """

    def __init__(self, trunk: ElephantTrunk, solver: str = "CLARABEL", fast: bool = True,
                 solver_settings: dict | None = None):
        import cvxpy as cp

        from trunklab.datagen.elephant.canonical_solve import SOLVER, CanonicalClarabel

        nseg = trunk.n_segments
        self.n = 3 * nseg
        long_max, rad_max = force_bounds_N(trunk)
        scale = np.empty((nseg, 3))
        scale[:, 0], scale[:, 1], scale[:, 2] = long_max, long_max, rad_max
        self.force_scale_N = scale.ravel()
        self.w = 1.0 / self.force_scale_N
        # The variable is u = W f (each force over its bound, so of order one): in newtons
        # the solver's KKT system is badly scaled, and on a typical step Clarabel needed 12
        # iterations instead of 7 for the same solution. W f = u, so the weights become
        # plain ||u||^2 terms.
        self.u = cp.Variable(self.n, name="scaled_segment_forces")
        # The three quadratic terms are folded into one least squares ||R' u - c'||^2 with
        # R'^T R' = S R^T R S + (lam_T + lam_S) I and R'^T c' = S R^T c + lam_S u_prev (S =
        # diag(force_scale_N); equal up to a constant): one atom and a 27 x 27 Parameter keep
        # the canonical problem small. R' enters as a Parameter times the Variable: DPP.
        self.R = cp.Parameter((self.n, self.n), name="R_combined")
        self.c = cp.Parameter(self.n, name="c_combined")
        # Tension-only and upper bounds as one constant matrix inequality A u <= b: dorsal
        # (F_mL + dF_L/2) and ventral (F_mL - dF_L/2) in [0, F_max,L], F_R in [0, F_max,R],
        # each row divided by its bound, so b is 1 or 0.
        rows, row_bound_N = [], []
        for s_ in range(nseg):
            for coef, hi in (((0.5, 1.0, 0.0), long_max[s_]), ((-0.5, 1.0, 0.0), long_max[s_]),
                             ((0.0, 0.0, 1.0), rad_max[s_])):
                row = np.zeros(self.n)
                row[3 * s_: 3 * s_ + 3] = coef
                rows += [row, -row]
                row_bound_N += [hi, hi]
        self.row_bound_N = np.array(row_bound_N)
        self.A = np.array(rows) * self.force_scale_N[None, :] / self.row_bound_N[:, None]
        self.b = np.tile([1.0, 0.0], self.A.shape[0] // 2)
        self.constraints = [self.A @ self.u <= self.b]
        objective = cp.sum_squares(self.R @ self.u - self.c)
        self.problem = cp.Problem(cp.Minimize(objective), self.constraints)
        if not self.problem.is_dcp(dpp=True):
            raise RuntimeError("force-estimation problem is not DPP")
        self.solver = solver
        if solver_settings is None:
            solver_settings = SOLVER_SETTINGS if solver == SOLVER else {}
        self.solver_settings = dict(solver_settings)
        self.fast = bool(fast) and solver == SOLVER
        self.canonical = CanonicalClarabel(self.problem, self.solver_settings) if self.fast else None

    def parameter_values(self, R, c, f_prev, lam_s) -> dict:
        """{Parameter: value} folding one step's (R, c), anchor f_prev (N) and weight lam_s."""
        S = self.force_scale_N
        normal = (R * S[None, :]).T @ (R * S[None, :])
        normal[np.diag_indices(self.n)] += TIKHONOV_WEIGHT + lam_s
        rhs = S * (R.T @ c) + lam_s * (self.w * f_prev)
        chol = np.linalg.cholesky(normal)  # lower L, L L^T = normal; R' = L^T
        return {self.R: chol.T, self.c: solve_triangular(chol, rhs, lower=True, check_finite=False)}

    def solve(self, R, c, f_prev, lam_s):
        """(forces (27,) N, solver status, number of active bounds) of one step."""
        values = self.parameter_values(R, c, f_prev, lam_s)
        if self.fast:
            status, primal, duals = self.canonical.solve(values, (self.u,), (self.constraints[0],))
            return self._result(status, primal[self.u], duals[self.constraints[0]])
        for param, value in values.items():
            param.value = value
        self.problem.solve(solver=self.solver, warm_start=True, **self.solver_settings)
        return self._result(self.problem.status, self.u.value, self.constraints[0].dual_value)

    def _result(self, status, u, dual):
        value = self.force_scale_N * u if u is not None else np.full(self.n, np.nan)
        # Duals back in the units of the unscaled rows (per newton), as the count always was.
        active = 0 if dual is None else int(np.sum(np.abs(dual / self.row_bound_N) > 1e-6))
        return value, status, active


def step_system(trunk: ElephantTrunk, x, v, a):
    """(G (135, 27), r (135,)) at one instant: G f = r balances the measured motion."""
    system = trunk.rod_system
    free = system.free_dofs
    passive, _ = internal_forces(system, x, v, None)
    mass = system.node_mass_kg[:, None]
    external = mass * system.gravity_m_s2[None, :] - system.drag_per_s * mass * v
    r = (mass * a - passive - external).reshape(-1)[free]
    i, j = system.rods[:, 0], system.rods[:, 1]
    muscles = trunk.muscle_rods
    d = x[j[muscles]] - x[i[muscles]]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    cols = np.zeros((trunk.n_nodes, 3, muscles.size))
    idx = np.arange(muscles.size)
    cols[i[muscles], :, idx] += u  # a pulling rod draws node i towards j ...
    cols[j[muscles], :, idx] -= u  # ... and node j towards i
    G = cols.reshape(-1, muscles.size)[free] @ trunk.force_map[muscles]
    return G, r


def estimate_forces(trunk: ElephantTrunk, t_s, positions_m, smoothness_weight: float = 1e-4,
                    problem: StepProblem | None = None, progress: bool = False) -> ForceEstimate:
    """Per-step convex estimate of (dF_L, F_mL, F_R) from node positions (n_t, 50, 3)."""
    import time

    from trunklab.datagen.progress import progress_bar

    x_all = np.asarray(positions_m, dtype=float)
    if x_all.ndim != 3 or x_all.shape[1:] != (trunk.n_nodes, 3):
        raise InputError(f"positions must be (n_t, {trunk.n_nodes}, 3), got {x_all.shape}")
    if not np.all(np.isfinite(x_all)):
        raise InputError("positions contain NaN or inf")
    # The smoothed positions also give the rod geometry: the passive rod forces are large
    # (stiff short radial rods), so raw marker noise in lengths would swamp the estimate.
    x_all, vel, acc = differentiate(t_s, x_all)
    problem = problem or StepProblem(trunk)
    force_ref = trunk.total_mass_kg * trunk.gravity_m_s2
    n_t = x_all.shape[0]
    out = np.empty((n_t, problem.n))
    resid, active, times = np.empty(n_t), np.zeros(n_t, dtype=int), np.empty(n_t)
    statuses = []
    f_prev = np.zeros(problem.n)
    for k in progress_bar(range(n_t), enabled=progress, desc="force estimation", leave=False):
        G, r = step_system(trunk, x_all[k], vel[k], acc[k])
        q, R = np.linalg.qr(G / force_ref)
        lam = smoothness_weight if k > 0 else 0.0
        start = time.perf_counter()
        f, status, n_act = problem.solve(R, q.T @ (r / force_ref), f_prev, lam)
        times[k] = time.perf_counter() - start
        out[k], active[k] = f, n_act
        statuses.append(status)
        resid[k] = np.linalg.norm(G @ f - r) / max(np.linalg.norm(r), 1e-12)
        if status in OK_STATUSES:
            f_prev = f
    failed = np.array([s not in OK_STATUSES for s in statuses])
    return ForceEstimate(np.asarray(t_s, float), out.reshape(n_t, -1, 3), resid, active,
                         statuses, failed, float(smoothness_weight), times)


def choose_smoothness_weight(trunk: ElephantTrunk, t_s, positions_m,
                             grid=tuple(np.logspace(-7, -1, 5))) -> dict:
    """L-curve corner over ``grid``: the weight of maximum curvature of
    (log ||G f - r||, log ||W diff f||), with the curve's points for the record."""
    problem = StepProblem(trunk)
    long_max, rad_max = force_bounds_N(trunk)
    w = 1.0 / np.stack([long_max, long_max, rad_max], axis=-1)
    rho, eta = [], []
    for lam in grid:
        est = estimate_forces(trunk, t_s, positions_m, lam, problem)
        rho.append(float(np.sqrt(np.mean(est.residual_rel**2))))
        eta.append(float(np.sqrt(np.mean((np.diff(est.segment_forces_N, axis=0) * w) ** 2))))
    lx, ly = np.log(np.maximum(rho, 1e-300)), np.log(np.maximum(eta, 1e-300))
    curvature = np.zeros(len(grid))
    for m in range(1, len(grid) - 1):  # Menger curvature of successive point triples
        p, q, s = (np.array([lx[m + d], ly[m + d]]) for d in (-1, 0, 1))
        area2 = abs((q - p)[0] * (s - p)[1] - (q - p)[1] * (s - p)[0])
        denom = np.linalg.norm(q - p) * np.linalg.norm(s - q) * np.linalg.norm(s - p)
        curvature[m] = 2 * area2 / denom if denom > 0 else 0.0
    best = int(np.argmax(curvature)) if len(grid) > 2 else 0
    return {"smoothness_weight": float(grid[best]), "grid": [float(g) for g in grid],
            "residual_rms": rho, "roughness_rms": eta, "curvature": curvature.tolist()}
