"""Force programmes, and one effect strength, fitted to backbones by forward simulation.

Contract:

* :func:`fit_programmes` fits the eleven synergy numbers (:mod:`trunklab.datagen.elephant.synergy`)
  of each trial under a given trunk per trial (Levenberg-Marquardt, bounded), and returns a
  :class:`ProgrammeFit` with residuals and Jacobians *at the returned numbers*.
* :func:`fit_strengths` fits, for each candidate effect, one strength shared by all trials
  jointly with every trial's numbers, candidates side by side, and returns a
  :class:`StrengthFit` per candidate with the standard deviation of the strength, the
  trials' numbers profiled out, widened where the model leaves a misfit beyond the noise
  (:func:`misfit_robust_sd`).

Every iteration is one batch of rod-model runs: each trial's current point, one
finite-difference run per number and (for the joint fit) one with the strength moved; both
sides of every difference run in the same batch with the same time step, so differences
see the physics and not the integrator. Jacobians are fresh finite differences at every
accepted point (quasi-Newton updates were tried and stalled short of the optimum, which
biased the strengths).

Why forward simulation: only the 10 centres are measured, not the 50 nodes, so forces
cannot be estimated frame by frame without rebuilding the cross-sections (biased by the
radial contraction of elongating reaches); simulating the whole reach from eleven numbers
compares the model with exactly what was measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.diagnosis.decide import interval95
from trunklab.datagen.diagnosis.elephant_sim import MeasuredTrial, simulate_centres, time_step
from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.synergy import SYNERGY_LOWER, SYNERGY_UPPER, Synergy, synergy_programme

# The radial bump's centre and sharpness (synergy indices). A reach is fitted either with
# uniform radial contraction (sharpness exactly 0: both held) or localised (both free); the
# programme fit's start decides which (elephant_heldout.fit_from_grid). Why held: with them
# free on every reach, a planted anisotropy on our own data (uniform contraction) was
# refitted at 0.28 for 0.5, the bump's shape standing in for softer radial tissue.
RADIAL_SHAPE = (9, 10)
RADIAL_SHARPNESS = 10
# Finite-difference step of each number, in its own units (kPa, arc fraction, or 1 / arc
# fraction^2 for the radial sharpness).
FD_STEP = np.array([1.0, 0.5, 1.0, 0.004, 0.004, 1.0, 0.5, 1.0, 0.004, 0.004, 0.2])


@dataclass
class ProgrammeFit:
    numbers: np.ndarray  # (n_trials, 9)
    rss: np.ndarray  # (n_trials,) sum of squared centre residuals, m^2
    residual: list  # per trial (n,) measured - model
    jacobian: list  # per trial (n, 9) d model / d number, at ``numbers``
    centres_m: list  # per trial (n_t, 10, 3) simulated

    def subset(self, ks) -> "ProgrammeFit":
        return ProgrammeFit(self.numbers[ks], self.rss[ks], [self.residual[k] for k in ks],
                            [self.jacobian[k] for k in ks], [self.centres_m[k] for k in ks])

    @property
    def total_rss(self) -> float:
        return float(np.sum(self.rss))


@dataclass
class StrengthFit:
    strength: float
    strength_sd: float  # misfit-robust (misfit_robust_sd), numbers profiled out; inf when not identifiable
    programmes: ProgrammeFit
    stopped_behind: bool = False  # the race ended its iterations (see fit_strengths)
    sd_parts: dict | None = None  # misfit_robust_sd's parts: model-based, inflated, per-reach sandwich

    @property
    def ci95(self) -> tuple[float, float]:
        """The Wald 95 % interval of the strength (programmes profiled out)."""
        return interval95(self.strength, self.strength_sd)


@dataclass(frozen=True)
class EffectProblem:
    """One candidate: the model at any strength, its finite-difference step and range."""

    trunk_at: object  # callable theta -> ElephantTrunk
    theta_step: float
    allowed: tuple[float, float]

    def step_at(self, theta: float) -> float:
        return self.theta_step if theta + self.theta_step <= self.allowed[1] else -self.theta_step


def _sq(r: np.ndarray) -> float:
    """Sum of squares; a simulation that went unstable (NaN) counts as an infinite misfit."""
    value = float(r @ r)
    return value if np.isfinite(value) else np.inf


def _finite(column: np.ndarray) -> np.ndarray:
    """An unstable perturbed run carries no slope information: its column is left out."""
    return column if np.all(np.isfinite(column)) else np.zeros_like(column)


def linearise(trials, trunks, numbers, shifted=None, numbers_jacobian=True):
    """One batch: for each row k (trial ``trials[k]`` under ``trunks[k]`` at ``numbers[k]``)
    the centres, the residual, the 9-column Jacobian (``None`` where ``numbers_jacobian``,
    one flag or one per row, is false) and, when ``shifted`` gives ``(trunk, step)`` per
    row, the column d centres / d strength. Returns four lists.

    A number whose step leaves the force programme unchanged (the inactive branch of the
    longitudinal target's max, for example) gets an exact zero column without a run: the
    same programme on the same trunk and step gives the same motion. So do the radial
    bump's centre and sharpness of a reach whose radial contraction is uniform (sharpness
    exactly 0): such a reach stays uniform in every fit (see :data:`RADIAL_SHAPE`)."""
    rows, trunk_rows, steps, owners = [], [], [], []
    flags = np.broadcast_to(np.asarray(numbers_jacobian, dtype=bool), (len(trunks),))
    n_ctrl = int(round(max(trials[k].duration_s for k in range(len(trunks))) * CONTROL_HZ))
    for k, (tr, x) in enumerate(zip(trunks, numbers)):
        shift = None if shifted is None else shifted[k]
        dt = time_step(tr) if shift is None else min(time_step(tr), time_step(shift[0]))
        rows.append(x)
        trunk_rows.append(tr)
        steps.append(dt)
        owners.append((k, -1, 0.0))
        programme = synergy_programme(Synergy.from_array(x), tr, trials[k].duration_s, n_ctrl) if flags[k] else None
        for j in range(x.size if flags[k] else 0):
            if j in RADIAL_SHAPE and x[RADIAL_SHARPNESS] == 0.0:
                continue  # a uniform reach stays uniform: both columns exactly zero
            p = x.copy()
            h = FD_STEP[j] if p[j] + FD_STEP[j] <= SYNERGY_UPPER[j] else -FD_STEP[j]
            p[j] += h
            if np.array_equal(synergy_programme(Synergy.from_array(p), tr, trials[k].duration_s, n_ctrl), programme):
                continue  # its column stays exactly zero
            rows.append(p)
            trunk_rows.append(tr)
            steps.append(dt)
            owners.append((k, j, h))
        if shift is not None:
            rows.append(x)
            trunk_rows.append(shift[0])
            steps.append(dt)
            owners.append((k, x.size, shift[1]))
    durations = np.array([trials[k].duration_s for k, _, _ in owners])
    sim = simulate_centres(trunk_rows, np.array(rows), durations, time_steps_s=np.array(steps))
    n = len(trunks)
    centres, residual = [None] * n, [None] * n
    jac = [np.zeros((trials[k].centres_m.size, numbers[k].size)) if flags[k] else None for k in range(n)]
    theta_col = [None] * n
    for (k, j, h), c in zip(owners, sim):
        c = c[: trials[k].t_s.size]
        if j < 0:
            centres[k], residual[k] = c, (trials[k].centres_m - c).ravel()
        elif j < numbers[k].size:
            jac[k][:, j] = _finite((c - centres[k]).ravel() / h)
        else:
            theta_col[k] = _finite((c - centres[k]).ravel() / h)
    return centres, residual, jac, theta_col


def _lm_step(J, r, lam, extra=None):
    A = J.T @ J
    A = A + lam * np.diag(np.diag(A) + 1e-12)
    # lstsq: a number the data cannot see (a zero column) must not make A singular.
    if extra is None:
        return np.linalg.lstsq(A, J.T @ r, rcond=1e-12)[0]
    return [np.linalg.lstsq(A, rhs, rcond=1e-12)[0] for rhs in (J.T @ r, J.T @ extra)]


# After a rejection, these dampings (times the rejected one) are probed in one batch: a
# proposal costs one run per trial, a Jacobian ten, so probing four at once is cheap, and
# in the narrow curved valleys of strong stiffness effects the step that succeeds is often
# two orders of magnitude more damped than the one that failed (probing one damping per
# iteration spent half of a 12-iteration budget climbing to it).
PROBE_FACTORS = (4.0, 16.0, 64.0, 256.0)
MAX_DAMPING = 1e4
ACCEPT_FACTOR = 10.0  # an accepted step divides the damping by this
RACE_PACE_FACTOR = 4.0  # see fit_strengths


def _after_step(accepted: bool, gain: float, lam: float, with_jacobian: bool, rtol: float):
    """Levenberg-Marquardt bookkeeping shared by both fits: (damping, next mode, finished).

    ``lam`` is the damping of the accepted proposal, or the largest one that was rejected;
    an accepted step divides it by ``ACCEPT_FACTOR``.
    Modes: "step" (propose and linearise there at once), "probe" (after a rejection, run
    the proposals of every damping in ``PROBE_FACTORS`` and keep the best), "relinearise"
    (an accepted probe needs its Jacobian).
    """
    if accepted:
        # (Keeping an accepted probe's damping for the next step, to spare step-probe-
        # relinearise cycles, left a planted gradient crawling up its valley, 0.42 for 0.5.)
        return max(lam / ACCEPT_FACTOR, 1e-7), ("step" if with_jacobian else "relinearise"), gain < rtol
    return lam, "probe", lam * PROBE_FACTORS[0] > MAX_DAMPING


def _dampings(mode: str, lam: float) -> list[float]:
    return [lam] if mode == "step" else [lam * f for f in PROBE_FACTORS]


def _judge(mine: list[int], misfits: list[float], dampings: list, current: float):
    """Of one unit's proposals (row indices ``mine`` into ``misfits`` and ``dampings``), the
    best: (row, its misfit, accepted, relative gain, the damping to book)."""
    i = min(mine, key=lambda j: misfits[j])
    new = misfits[i]
    accepted = new < current
    gain = (current - new) / current if accepted else 0.0
    used = dampings[i] if accepted else max(dampings[j] for j in mine)
    return i, new, accepted, gain, used


def best_start(trials: list[MeasuredTrial], trunks: list, starts: list[np.ndarray]) -> np.ndarray:
    """Per row, whichever of the candidate start points (each (n_rows, 9)) fits best, all
    run in one batch without Jacobians."""
    n = len(trials)
    points = np.concatenate([np.clip(s, SYNERGY_LOWER, SYNERGY_UPPER) for s in starts])
    _, res, _, _ = linearise(trials * len(starts), trunks * len(starts), points, numbers_jacobian=False)
    rss = np.array([_sq(r) for r in res]).reshape(len(starts), n)
    pick = np.argmin(rss, axis=0)
    return np.array([points[pick[k] * n + k] for k in range(n)])


def profiled_numbers(numbers: np.ndarray, jac: list, theta_col: list, theta: float) -> np.ndarray:
    """Every trial's numbers moved by their linear answer to a strength change ``theta``
    from 0: minus theta times the least-squares fit of the strength's column by the
    numbers' columns (the profile the screen's score assumes), clipped to the bounds."""
    x = np.array([numbers[k] - theta * np.linalg.lstsq(J, j, rcond=None)[0]
                  for k, (J, j) in enumerate(zip(jac, theta_col))])
    return np.clip(x, SYNERGY_LOWER, SYNERGY_UPPER)


def fit_programmes(trials: list[MeasuredTrial], trunks: list, start: np.ndarray,
                   max_iter: int = 12, rtol: float = 1e-4) -> ProgrammeFit:
    """Each trial's nine numbers under its own trunk, side by side (see the module doc).

    One batch per iteration, in which each trial does one of three things: after an
    accepted step it proposes the next and linearises there at once (an accepted proposal
    arrives with its Jacobian); after a rejected step it only probes more damped proposals
    (one run each, not ten); after an accepted probe it linearises at its new point.
    A relative gain below ``rtol`` (1e-4 of a misfit of n sigma^2 is a chi^2 change of
    n / 1e4, far below any decision threshold) ends a trial's iterations.
    """
    n = len(trials)
    x = np.clip(np.array(start, dtype=float), SYNERGY_LOWER, SYNERGY_UPPER)
    centres, res, jac, _ = linearise(trials, trunks, x)
    rss = np.array([_sq(r) for r in res])
    lam = np.full(n, 1e-3)
    mode = {k: "step" for k in range(n) if np.isfinite(rss[k])}  # step | probe | relinearise
    done: set = set()
    for _ in range(max_iter):
        ks = [k for k in mode if k not in done or mode[k] == "relinearise"]
        if not ks:
            break
        rows = []  # (trial, damping or None, point)
        for k in ks:
            if mode[k] == "relinearise":
                rows.append((k, None, x[k]))
                continue
            for lm in _dampings(mode[k], lam[k]):
                step = np.nan_to_num(_lm_step(jac[k], res[k], lm))
                rows.append((k, lm, np.clip(x[k] + step, SYNERGY_LOWER, SYNERGY_UPPER)))
        c, r, J, _ = linearise([trials[k] for k, _, _ in rows], [trunks[k] for k, _, _ in rows],
                               np.array([p for _, _, p in rows]),
                               numbers_jacobian=[mode[k] != "probe" for k, _, _ in rows])
        misfits, dampings = [_sq(v) for v in r], [row[1] for row in rows]
        for k in ks:
            mine = [i for i, row in enumerate(rows) if row[0] == k]
            if mode[k] == "relinearise":
                i = mine[0]
                centres[k], res[k], jac[k], rss[k] = c[i], r[i], J[i], misfits[i]
                mode[k] = "step"
                continue
            i, new, accepted, gain, used = _judge(mine, misfits, dampings, rss[k])
            with_jacobian = mode[k] != "probe"
            if accepted:
                x[k], rss[k], centres[k], res[k] = rows[i][2], new, c[i], r[i]
                if with_jacobian:
                    jac[k] = J[i]
            lam[k], mode[k], finished = _after_step(accepted, gain, used, with_jacobian, rtol)
            if finished:
                done.add(k)
    stale = [k for k, m in mode.items() if m == "relinearise"]
    if stale:  # accepted probes still need their Jacobians
        c, r, J, _ = linearise([trials[k] for k in stale], [trunks[k] for k in stale], x[stale])
        for i, k in enumerate(stale):
            centres[k], res[k], jac[k], rss[k] = c[i], r[i], J[i], _sq(r[i])
    return ProgrammeFit(x, rss, res, jac, centres)


def strength_information(jac, theta_col) -> tuple[list, float]:
    """The strength's columns made orthogonal to the numbers' columns, trial by trial, and
    the information they carry, S = sum |perp|^2 (the Schur complement of the Gauss-Newton
    matrix; least squares on J itself, because J^T J squares the condition number and
    would hide near-degenerate directions)."""
    perps = [j - J @ np.linalg.lstsq(J, j, rcond=None)[0] for J, j in zip(jac, theta_col)]
    return perps, float(sum(p @ p for p in perps))


# Fewer reaches give the per-reach sandwich too few degrees of freedom to be trusted.
MIN_REACHES_FOR_SANDWICH = 6


def misfit_robust_sd(perps: list, residuals: list, sigma: float, n_numbers: int) -> tuple[float, dict]:
    """The strength's standard deviation where the model may be wrong, and its parts.

    * ``model``: Gauss-Newton, sigma / sqrt(S) (S from :func:`strength_information`): right
      only if the model is right and the residuals are the markers' white noise;
    * ``inflated``: times sqrt(chi^2/dof) where the fit leaves chi^2/dof above 1 (the
      quasi-likelihood scale: the misfit counted as noise);
    * ``sandwich``: the per-reach (cluster) sandwich, sqrt(n/(n-1) sum_k g_k^2) / S with g_k
      the profiled score of reach k, perp_k . r_k: a misfit correlated in time within a
      reach, the kind a model that is not the trunk leaves, counts once per reach and not
      once per sample.

    The reported sd is the largest of the three, the sandwich counted only with at least
    ``MIN_REACHES_FOR_SANDWICH`` reaches. Why: on data our rod model did not make (a Cosserat
    rod) the baseline left chi^2/dof 113, and the model-based interval of a stiffness
    gradient was 0.1 % wide. Why the minimum: with the model right the three agree only to
    the sandwich's sampling error, and with n reaches it has about n - 1 degrees of freedom
    (3 fitting reaches: a factor of 2 either way by chance), which widened the interval of a
    planted anisotropy on our own data until it took in 0 and lost its cross-validation."""
    info = float(sum(p @ p for p in perps))
    if not (info > 0 and np.isfinite(info)):
        return np.inf, {"model": np.inf, "inflated": np.inf, "sandwich": np.inf, "chi2_per_dof": np.nan}
    rss = float(sum(r @ r for r in residuals))
    dof = max(sum(r.size for r in residuals) - n_numbers - 1, 1)
    chi2 = rss / (sigma**2 * dof)
    model = sigma / np.sqrt(info)
    inflated = model * np.sqrt(max(chi2, 1.0))
    scores = np.array([p @ r for p, r in zip(perps, residuals)])
    n = scores.size
    sandwich = float(np.sqrt(n / (n - 1) * np.sum(scores**2)) / info) if n > 1 else 0.0
    parts = {"model": float(model), "inflated": float(inflated), "sandwich": sandwich,
             "chi2_per_dof": float(chi2)}
    if n < MIN_REACHES_FOR_SANDWICH:
        return float(max(model, inflated)), parts
    return float(max(model, inflated, sandwich)), parts


def _joint_proposal(lin, theta: float, numbers: np.ndarray, lam: float, allowed) -> tuple:
    """The damped Gauss-Newton step of (strength, every trial's numbers) from ``lin`` =
    (centres, residuals, Jacobians, strength columns): the strength's step from the Schur
    complement, then each trial's numbers given it."""
    _, res, jac, jt = lin
    num = den = 0.0
    pieces = []
    for J, j, r in zip(jac, jt, res):
        ab, ac = _lm_step(J, r, lam, extra=j)
        num += j @ r - (J.T @ j) @ ab
        den += j @ j - (J.T @ j) @ ac
        pieces.append((ab, ac))
    d = num / (den * (1.0 + lam)) if den > 0 and np.isfinite(num) else 0.0
    new_theta = float(np.clip(theta + d, *allowed))
    x = np.array([numbers[k] + np.nan_to_num(ab - ac * (new_theta - theta))
                  for k, (ab, ac) in enumerate(pieces)])
    return new_theta, np.clip(x, SYNERGY_LOWER, SYNERGY_UPPER)


def fit_strengths(trials: list, problems: list[EffectProblem], starts: list[float],
                  base: "ProgrammeFit | list[ProgrammeFit]", sigma_m: float, max_iter: int = 12,
                  rtol: float = 1e-4, race_after: int | None = 3,
                  race_margin_chi2: float = 25.0,
                  start_numbers: list | None = None) -> list[StrengthFit]:
    """For each candidate, the joint least squares of its strength and every trial's numbers
    (arrowhead normal equations solved by the Schur complement on the strength, a
    Levenberg-Marquardt damping per candidate), candidates side by side.

    ``trials`` is one list of trials for every candidate, or one list per candidate (all of
    one length; ``base`` then one baseline fit per candidate): the folds of a
    cross-validation refit side by side, in one batch per iteration.

    Start: the given strength with ``start_numbers[q]`` (default: the baseline's numbers);
    where its runs go unstable, the strength is halved and the numbers reset to the
    baseline's.

    A race: from iteration ``race_after`` on (3, the first with a pace over three
    iterations behind it; at 4 the 8-reach file spent one more iteration on a viscosity
    candidate stuck about 7000 sigma^2 behind, and the short scorecard was identical), a
    candidate that trails the leading one by
    more than ``race_margin_chi2`` sigma^2 plus ``RACE_PACE_FACTOR`` times what it would
    gain in the remaining iterations at its pace over the last three stops iterating, and
    is reported where it stopped (``stopped_behind``). Levenberg-Marquardt gains shrink as
    a fit converges, so the projection is generous; a candidate still gaining steadily, or
    recovering from a poor start, is not stopped (with a factor of 2, a planted gradient
    crawling up its valley at 100 sigma^2 per iteration was stopped 1000 behind a rival it
    would have overtaken). Why: the strongly damped candidate's explicit step
    is several-fold shorter, so finishing its refit far behind was the costliest part of
    a diagnosis and decided nothing. ``race_after=None`` iterates every candidate to the end.
    """
    race = _StrengthRace(trials, problems, base, sigma_m, start_numbers)
    race.start(starts)
    for iteration in range(max_iter):
        if race_after is not None and iteration >= max(race_after, 3):
            race.stop_the_trailing(iteration, max_iter, race_margin_chi2)
        if not race.iterate(rtol):
            break
    return race.results()


class _StrengthRace:
    """The state of :func:`fit_strengths`: per candidate its strength, every trial's numbers,
    the linearisation at that point, the Levenberg-Marquardt damping and mode, and the RSS
    history the race reads. Candidates are indexed ``q`` in the order of ``problems``."""

    def __init__(self, trials, problems, base, sigma_m, start_numbers):
        m = len(problems)
        self.per_problem = [list(t) for t in trials] if trials and isinstance(trials[0], (list, tuple)) \
            else [trials] * m
        self.bases = list(base) if isinstance(base, (list, tuple)) else [base] * m
        self.n = len(self.per_problem[0])
        if any(len(t) != self.n for t in self.per_problem) or len(self.per_problem) != m or len(self.bases) != m:
            raise ValueError("one trial list and one baseline per candidate, all lists of one length")
        self.problems, self.sigma_m, self.m = problems, sigma_m, m
        self.xs = [b.numbers.copy() for b in self.bases] if start_numbers is None else \
            [np.array(x, dtype=float) for x in start_numbers]
        self.lin: list = [None] * m  # (centres, residual, jac, theta_col) at the current point
        self.rss = [np.inf] * m
        self.lam = [1e-3] * m
        self.mode: dict = {}
        self.done: set = set()
        self.behind: set = set()
        self.history: list = []

    def linearise_at(self, qs, thetas_q, xs_q, full=None):
        """Rows of candidates ``qs`` at (theta, numbers); ``full[i]`` false: the point only."""
        n, problems = self.n, self.problems
        full = [True] * len(qs) if full is None else full
        trunks = [problems[q].trunk_at(th) for q, th in zip(qs, thetas_q) for _ in range(n)]
        shifted = [(problems[q].trunk_at(th + problems[q].step_at(th)), problems[q].step_at(th)) if f else None
                   for q, th, f in zip(qs, thetas_q, full) for _ in range(n)]
        flags = [f for f in full for _ in range(n)]
        rows_trials = [t for q in qs for t in self.per_problem[q]]
        c, r, J, jt = linearise(rows_trials, trunks, np.concatenate(xs_q), shifted, flags)
        return [(c[i * n:(i + 1) * n], r[i * n:(i + 1) * n], J[i * n:(i + 1) * n], jt[i * n:(i + 1) * n])
                for i in range(len(qs))]

    def start(self, starts) -> None:
        """Start where the model runs: a start strength whose runs go unstable is halved."""
        self.thetas = [float(np.clip(s, *pb.allowed)) for pb, s in zip(self.problems, starts)]
        for _ in range(6):
            qs = [q for q in range(self.m) if not np.isfinite(self.rss[q])]
            if not qs:
                break
            for q, found in zip(qs, self.linearise_at(qs, [self.thetas[q] for q in qs], [self.xs[q] for q in qs])):
                self.lin[q], self.rss[q] = found, sum(_sq(v) for v in found[1])
                if not np.isfinite(self.rss[q]):
                    self.thetas[q] *= 0.5
                    self.xs[q] = self.bases[q].numbers.copy()
        # As in fit_programmes: after an accepted step, propose and linearise at once; after a
        # rejection only probe (n runs per damping, not 11 n); after an accepted probe, relinearise.
        self.mode = {q: "step" for q in range(self.m) if np.isfinite(self.rss[q])}
        self.history = [[v] for v in self.rss]

    def stop_the_trailing(self, iteration: int, max_iter: int, margin_chi2: float) -> None:
        """The race (see :func:`fit_strengths`): stop a candidate that cannot catch the leader."""
        lead = int(np.argmin(self.rss))
        for q in self.mode:
            pace = (self.history[q][-4] - self.rss[q]) / 3.0
            catch_up = RACE_PACE_FACTOR * max(pace, 0.0) * (max_iter - iteration)
            if (q not in self.done and self.mode[q] != "relinearise"
                    and self.rss[q] - catch_up > self.rss[lead] + margin_chi2 * self.sigma_m**2):
                self.done.add(q)
                self.behind.add(q)

    def iterate(self, rtol: float) -> bool:
        """One iteration of every candidate still fitting, in one batch; False when none is."""
        qs = [q for q in self.mode if q not in self.done or self.mode[q] == "relinearise"]
        if not qs:
            return False
        rows = []  # (candidate, damping or None, strength, numbers)
        for q in qs:
            if self.mode[q] == "relinearise":
                rows.append((q, None, self.thetas[q], self.xs[q]))
                continue
            for lm in _dampings(self.mode[q], self.lam[q]):
                rows.append((q, lm, *_joint_proposal(self.lin[q], self.thetas[q], self.xs[q], lm,
                                                     self.problems[q].allowed)))
        found = self.linearise_at([row[0] for row in rows], [row[2] for row in rows], [row[3] for row in rows],
                                  [self.mode[row[0]] != "probe" for row in rows])
        misfits, dampings = [sum(_sq(v) for v in f[1]) for f in found], [row[1] for row in rows]
        for q in qs:
            self._update(q, [i for i, row in enumerate(rows) if row[0] == q], rows, found, misfits,
                         dampings, rtol)
        for q in range(self.m):
            self.history[q].append(self.rss[q])
        return True

    def _update(self, q, mine, rows, found, misfits, dampings, rtol) -> None:
        if self.mode[q] == "relinearise":
            self.lin[q], self.rss[q], self.mode[q] = found[mine[0]], misfits[mine[0]], "step"
            return
        i, new, accepted, gain, used = _judge(mine, misfits, dampings, self.rss[q])
        with_jacobian = self.mode[q] != "probe"
        if accepted:
            self.thetas[q], self.xs[q], self.rss[q] = rows[i][2], rows[i][3], new
            if with_jacobian:
                self.lin[q] = found[i]
        self.lam[q], self.mode[q], finished = _after_step(accepted, gain, used, with_jacobian, rtol)
        if finished:
            self.done.add(q)

    def results(self) -> list[StrengthFit]:
        stale = [q for q, md in self.mode.items() if md == "relinearise"]
        if stale:  # accepted probes still need their Jacobians (the interval is computed there)
            for q, f in zip(stale, self.linearise_at(stale, [self.thetas[q] for q in stale],
                                                     [self.xs[q] for q in stale])):
                self.lin[q], self.rss[q] = f, sum(_sq(v) for v in f[1])
        out = []
        for q in range(self.m):
            centres, res, jac, jt = self.lin[q]
            perps, _ = strength_information(jac, jt)
            sd, parts = misfit_robust_sd(perps, res, self.sigma_m, self.xs[q].size)
            fit = ProgrammeFit(self.xs[q], np.array([_sq(r) for r in res]), res, jac, centres)
            out.append(StrengthFit(self.thetas[q], sd, fit, stopped_behind=q in self.behind, sd_parts=parts))
        return out
