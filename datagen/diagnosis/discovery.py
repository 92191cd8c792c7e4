"""Discovery: which force terms at T8 a human model still lacks, by sparse regression.

Contract: :func:`discover(adapter, base_x) <discover>` takes a
:class:`~trunklab.datagen.diagnosis.human_model.HumanDiagnosisModel` and its full base vector
and returns None, or the few terms of :func:`library`
(:mod:`trunklab.datagen.diagnosis.discovery_terms`) whose forces explain what the model
still misfits on the held-out force levels, each with its coefficient in physical units, 95 %
interval and time constant or shape displacement. :func:`write_discovered_effect` writes them
as a plug-in effect. The human loop runs it on the last model of the stepwise search, the
accepted effects in it: on the foreign contact stop, which strain_stiffening passes with 76
chi^2 per held-out value left, the stop is then proposed (docs/foreign_data.md).

The linearisation: every force here resists motion at T8, so the trunk's displacement is
H * (F - f), H the model's linear T8 receptance (its tangent where effects were accepted,
under Limits), and a model lacking f leaves the residual r = y_meas - H * F ~ -H * f. A term phi_j, evaluated on the model's smooth motion (never on
the noisy data), gives the column c_j = -H * phi_j(u, v), filtered by the model's own exact
linear recursion, and r ~ J dx + sum_j theta_j c_j is linear in theta, with the baseline's
parameters free beside it (J their Jacobian: the baseline was fitted without the term and has
absorbed part of it). A support's fit is iterated: the terms (a hysteresis's state too) are
re-evaluated on the motion that fit predicts, to the fixed point u = H * (F - f(u)), the
step shortened where the passes oscillate (a stop stiffer than the trunk), and H and J are
re-linearised where the fit moved the baseline (Gauss-Newton, steps halved until they behave
linearly). Terms enter greedily (orthogonal matching pursuit on standardised columns,
fitting levels only); the held-out levels decide which are kept (:func:`_pursuit`).

Limits:

- Where effects were accepted, H is the whole model's tangent along its own trajectory (the
  response to each term's force as a small extra load, by central differences through the
  model's own Newmark, :data:`TANGENT_STEP`), so the accepted effects' tangent stiffness and
  damping are in the columns. With the linear H alone, the contact stop (3 k = 20.5 kN/m
  beyond 12 mm) after strain_stiffening came back as (u - 12 mm)_+ at 6.7 kN/m beside a
  negative u^3, explaining 0.66 of the held-out excess; with the tangent, 17.3 kN/m beside
  a u^3 of -1.23e7 N/m^3 (a partial negative of the accepted cubic), explaining 0.98
  (docs/foreign_data.md). A term that replaces an accepted effect still comes with a
  partial negative of it: the accepted strength is refitted beside the terms only to first
  order.
- Dry friction that sticks is beyond the iteration: a model that never sticks is a poor
  point to linearise at, and another term may be proposed in its place. A presliding loop
  (Dahl's) is within it: its state is carried along the model's motion.
- Hysteresis is Dahl's loop alone (exponential approach to +-z_c, z_c on a grid of
  fractions of the motion's peak); neighbouring z_c combine, sometimes with a negative one,
  to shape other loops, so read the sliding forces' sum, not each term. A stop is one-sided
  forward only (the push's direction), with gaps on a grid of fractions of the peak.
- A flexible linear baseline (an approximation with a relaxation or reflex element, spare
  modes) absorbs linear memory, which is then not proposed, or proposed weakened; against the
  FE trunk, whose own linear misfit is large, linear terms are proposed for that misfit.
- The baseline's parameters (the accepted strengths among them) stay within their bounds
  in every fit (:meth:`_Problem.solve`). The claimed held-out error is the linearised
  model's, though, and a large step of the parameters can leave the real model far from
  it. A foreign reflex against a one-mode baseline claimed 0.0064 with two delayed terms;
  the model with the written effect gave 0.0154 at the same parameters.
- Intervals are Wald intervals from the noise alone (sigma^2 (C^T C)^-1, the baseline's
  parameters included): a misfit the library cannot express is not in them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunklab.datagen.diagnosis.decide import EXCESS_FRACTION, MIN_HELDOUT_CHI2_DROP, Z95
from trunklab.datagen.diagnosis.discovery_terms import library
from trunklab.datagen.diagnosis.human_batch import simulate_rows
from trunklab.datagen.diagnosis.metrics import relative_rms

MAX_TERMS = 4  # a longer sum is no diagnosis
FIXED_POINT_PASSES = 16  # at most (3-5 on most foreign cases), until the fit moves < CONVERGED
MIN_RELAXATION = 1.0 / 16  # the shortest step of a fixed-point pass that oscillates
CONVERGED = 1e-4
RELINEARISATIONS, HALVINGS = 3, 4
LINEARITY = 0.2  # a step is trusted while the prediction moves within 20 % of J's first order
RCOND = 1e-6  # on standardised columns: no step along a direction the data barely see
DEPENDENT = 1e-6  # a column this close (relative norm) to the chosen ones' span adds nothing


TANGENT_STEP = 1e-3  # the input step of a tangent column, relative to the largest measured force


class _Linearised:
    """The model at base parameters x: prediction on every trial, its Jacobian in x (forward
    steps), and H: the structure's modes and its own linear elements, and, where effects were
    accepted, the tangent of the whole model along its own trajectory."""

    def __init__(self, adapter, x):
        p = len(adapter.structure.names)
        self.adapter, self.x, self.dt = adapter, x, adapter.dt_s
        self.row = adapter.structure.rows(x[:p])
        own = getattr(adapter.structure, "terms", None)  # a relaxation or reflex element's force
        self.linear_terms = () if own is None else tuple(own(x[:p]))
        accepted = adapter.accepted_classes() if getattr(adapter, "accepted", ()) else []
        self.accepted_terms = tuple(zip(accepted, map(float, x[p:])))
        step = np.asarray(adapter.base_step, float)
        step = step if step.shape == x.shape else 1e-4 * np.maximum(np.abs(x), 1.0)
        self.every = list(range(len(adapter.trials)))
        pred = adapter.predict(self.every, np.vstack([x, x + np.diag(step)]), None, np.zeros(x.size + 1))
        self.predicted, self.jacobian = pred[0], ((pred[1:] - pred[0]) / step[:, None]).T
        bounds = np.cumsum([0] + [t.n_samples for t in adapter.trials])
        self.spans = list(zip(bounds[:-1], bounds[1:]))  # each trial's values in the concatenation

    def motion(self, u):
        """(u, v) per trial of a smooth displacement given on all trials' values."""
        return [(u[a:b], np.gradient(u[a:b], self.dt)) for a, b in self.spans]

    def columns(self, terms, motion) -> np.ndarray:
        """(n values, len(terms)): -H * phi_j(u, v), every term and trial in one batched pass."""
        n_max = self.adapter.forces.shape[1]
        phi = np.zeros((len(terms), len(motion), n_max))
        for k, term in enumerate(terms):
            for i, (u, v) in enumerate(motion):
                phi[k, i, : u.size] = term.phi(u, v, self.dt)  # zeros after: H is causal
        if any(s != 0.0 for _, s in self.accepted_terms):
            out = self._tangent(phi)
        else:
            out = -simulate_rows([self.row], [self.linear_terms], phi.reshape(-1, n_max), self.dt)[0]
        out = out.reshape(len(terms), len(motion), n_max)
        return np.concatenate([out[:, i, : b - a].T for i, (a, b) in enumerate(self.spans)])

    def _tangent(self, phi) -> np.ndarray:
        """The whole model's response to the term forces phi (n_terms, n_trials, n_max) as a
        small extra load against the measured push, by central differences of the input:
        the accepted effects' tangent stiffness and damping along the trajectory are in it,
        which the linear H lacks (a stop found after strain_stiffening came out at a third of
        its stiffness without them)."""
        forces = self.adapter.forces  # the model's own (low-passed) inputs
        if phi.shape[0] == 0:
            return np.zeros_like(phi)
        peak = np.max(np.abs(phi), axis=(1, 2))
        eps = np.where(peak > 0, TANGENT_STEP * np.max(np.abs(forces)) / np.where(peak > 0, peak, 1.0), 0.0)
        loads = eps[:, None, None] * phi
        inputs = np.stack([forces[None] - loads, forces[None] + loads]).reshape(-1, forces.shape[1])
        y = simulate_rows([self.row], [self.linear_terms + self.accepted_terms], inputs, self.dt)[0]
        y = y.reshape(2, *phi.shape)
        return (y[0] - y[1]) / np.where(eps > 0, 2.0 * eps, 1.0)[:, None, None]


class _Problem:
    """r ~ J dx + sum_j theta_j c_j on all trials' values, columns standardised once (their
    norms on the fitting values at the baseline), so that coefficients stay comparable."""

    def __init__(self, adapter, base_x, residual_fit):
        self.adapter = adapter
        self.base = _Linearised(adapter, base_x)
        # Stops and loops are sized by the motion they would shape: the model's own peak.
        self.terms = library(adapter.dt_s, float(np.max(self.base.predicted)))
        fit_units, held_units = adapter.split()
        self.fit, self.held = (np.concatenate([np.arange(*self.base.spans[i]) for i in units])
                               for units in (fit_units, held_units))
        self.data = np.concatenate([t.displacement_m for t in adapter.trials])
        if residual_fit is not None:  # the caller's residual at base_x: the data it stands for
            self.data[self.fit] = self.base.predicted[self.fit] + np.asarray(residual_fit, float)
        self.lower, self.upper = np.asarray(adapter.base_lower, float), np.asarray(adapter.base_upper, float)
        norms = lambda M: np.where(np.linalg.norm(M, axis=0) > 0, np.linalg.norm(M, axis=0), 1.0)  # noqa: E731
        self.scale_x = norms(self.base.jacobian[self.fit])
        self.scale = norms(self.base.columns(self.terms, self.base.motion(self.base.predicted))[self.fit])

    def residual(self, lin, coef, design):
        return self.data - lin.predicted - design @ coef

    def solve(self, A, b, lin) -> np.ndarray:
        """Least squares of b on A, whose first columns are the baseline's parameters (scaled)
        and the rest terms: truncated SVD (:data:`RCOND`), or where that moves a parameter past
        its bound (a negative residual compliance, a negative accepted strength), bounded
        least squares with the parameters held within their bounds and the terms free. An
        unbounded step can claim a held-out error that no physical baseline reaches (a
        reflex's delayed term beside a negative residual compliance: 0.0061 claimed, and the
        bounded refit of the written effect then worse than the baseline)."""
        coef = np.linalg.lstsq(A, b, rcond=RCOND)[0]
        q = lin.x.size
        lo = np.minimum((self.lower - lin.x) * self.scale_x, 0.0)
        hi = np.maximum((self.upper - lin.x) * self.scale_x, 0.0)
        if np.all(coef[:q] >= lo) and np.all(coef[:q] <= hi):
            return coef
        from scipy.optimize import lsq_linear

        free = np.full(A.shape[1] - q, np.inf)
        return lsq_linear(A, b, bounds=(np.concatenate([lo, -free]), np.concatenate([hi, free])),
                          method="bvls").x

    def fixed_point(self, support, lin, motion):
        """Fit the support, its terms re-evaluated on the motion that fit predicts, to the
        fixed point u = u_lin + J dx - H * f(u) (f on the baseline's motion alone biases a
        strong term); (fitting RSS, (lin, coef, design, motion)) of the last pass, or
        (inf, None) if none was finite."""
        r, state, omega, last_change = self.data - lin.predicted, None, 1.0, np.inf
        for _ in range(FIXED_POINT_PASSES):
            columns = lin.columns([self.terms[j] for j in support], motion) / self.scale[support]
            design = np.hstack([lin.jacobian / self.scale_x, columns])
            coef = self.solve(design[self.fit], r[self.fit], lin)
            fitted = lin.predicted + design @ coef
            if not np.all(np.isfinite(fitted)):
                break  # diverged: keep the last finite fit
            state = (lin, coef, design, motion)
            u_prev = np.concatenate([u for u, _ in motion])
            change = np.linalg.norm(fitted - u_prev)
            if change <= CONVERGED * np.linalg.norm(fitted):
                break
            # A strong stiffening or a stiff presliding loop feeds back through H with a gain
            # above 1 (the stop's stiffness over the trunk's), and the plain iteration
            # oscillates: where a pass moves more than the last, take a shorter step.
            if change > last_change:
                omega = max(0.5 * omega, MIN_RELAXATION)
            last_change = change
            motion = lin.motion(u_prev + omega * (fitted - u_prev))
        if state is None:
            return np.inf, None
        rest = (r - state[2] @ state[1])[self.fit]
        return float(rest @ rest), state

    def refine(self, support, lin, motion):
        """The fixed point, then Gauss-Newton in the baseline's parameters: H and J again where
        the fit moved them (the baseline had absorbed part of the term, e.g. in its damping
        ratio, and H at the old parameters biases the term's coefficient)."""
        best = self.fixed_point(support, lin, motion)
        for _ in range(RELINEARISATIONS if best[1] is not None else 0):
            trial = self._step(support, best)
            if trial is None:
                break
            best, gain = trial, best[0] - trial[0]
            if gain < 1e-3 * trial[0]:
                break
        return best[1]

    def _step(self, support, best):
        """The fit at the parameters the last fit moved to, the step halved until the prediction
        moves as J said and the fitting RSS falls (a fitted modal approximation has directions
        the data barely see, along which a full step wanders off); None if there is none."""
        lin, coef, _, motion = best[1]
        step = coef[: lin.x.size] / self.scale_x
        for _ in range(HALVINGS + 1):
            x = np.clip(lin.x + step, self.lower, self.upper)
            if np.allclose(x, lin.x, rtol=1e-9, atol=0.0):
                return None
            expected = lin.jacobian @ (x - lin.x)
            moved = self.adapter.predict(lin.every, x[None, :], None, np.zeros(1))[0] - lin.predicted
            if np.linalg.norm(moved - expected) <= LINEARITY * np.linalg.norm(expected):
                trial = self.fixed_point(support, _Linearised(self.adapter, x), motion)
                if trial[0] < best[0]:
                    return trial
            step = 0.5 * step
        return None


def _pursuit(problem: _Problem, sigma2: float):
    """Greedy support, the baseline's parameters always free; (support, (lin, coef, design,
    motion)). A term is kept only if the held-out RSS then falls by MIN_HELDOUT_CHI2_DROP
    sigma^2 and, after the first, by EXCESS_FRACTION of the held-out misfit beyond noise the
    earlier terms left. Why the share: with 10^3 held-out values a sliver of systematic misfit
    (the baseline's own distortion, what the linearisation leaves) is worth far more than 25 in
    chi^2, and each further term absorbs one; a term the data call for removes most of it."""
    fit, held = problem.fit, problem.held
    noise = held.size * sigma2
    state = problem.refine([], problem.base, problem.base.motion(problem.base.predicted))
    rest = problem.residual(*state[:3])
    support, rss_held = [], float(rest[held] @ rest[held])
    while len(support) < MAX_TERMS:
        lin, coef, design, motion = state
        A = lin.columns(problem.terms, motion)[fit] / problem.scale
        U, s, _ = np.linalg.svd(design[fit], full_matrices=False)
        Q = U[:, s > 1e-10 * s[0]]  # what the baseline's parameters and chosen terms span
        A_perp = A - Q @ (Q.T @ A)
        norm = np.linalg.norm(A_perp, axis=0)
        # What each term adds beyond them (rest is a least-squares residual, orthogonal to Q);
        # a column in their span (relax_u next to u and relax_v) adds nothing, and is passed over.
        gain = np.where(norm > DEPENDENT, (A_perp.T @ rest[fit] / np.maximum(norm, DEPENDENT)) ** 2, -1.0)
        gain[support] = -1.0
        j = int(np.argmax(gain))
        if gain[j] <= 0:
            break
        trial = problem.refine(support + [j], lin, motion)
        if trial is None:
            break  # its fit diverged
        trial_rest = problem.residual(*trial[:3])
        drop = rss_held - float(trial_rest[held] @ trial_rest[held])
        sliver = bool(support) and drop < EXCESS_FRACTION * (rss_held - noise)
        if drop < MIN_HELDOUT_CHI2_DROP * sigma2 or sliver:
            break  # the fitting levels' favourite does not carry over, or adds a sliver: stop
        support, state, rest, rss_held = support + [j], trial, trial_rest, rss_held - drop
    return support, state


def discover(adapter, base_x, residual_fit=None) -> dict | None:
    """The missing force terms at T8 that the held-out levels confirm, in the order chosen (the
    first explains most of the fitting misfit), or None where no term passes or the terms
    together explain less than half of the held-out misfit beyond noise (the candidates'
    rule, :data:`~trunklab.datagen.diagnosis.decide.EXCESS_FRACTION`).

    ``base_x``: the adapter's full base vector (the linear structure's parameters, then the
    accepted effects' strengths). ``residual_fit``: measured - predicted at ``base_x`` on the
    fitting levels (as ``adapter.data(fit_units)``) if the caller has it; it stands for the
    fitting data. Errors are relative RMS on the held-out levels (before: the model as given;
    after: with the terms, the baseline's parameters refitted with them). Each term also says
    the RMS displacement its force accounts for on the held-out levels
    (``heldout_displacement_rms_m``), what the held-out chi^2 rises by without it, the others
    refitted (``heldout_chi2_cost``), its shape displacement (a stop's gap, a loop's z_c) and
    its memoryless code (null for memory, delay and state). ``dominant_kind`` is the kind of
    the term that costs most to drop: not the largest displacement, since a term that
    partly cancels an accepted effect (a negative u^3 beside a stop, after strain_stiffening)
    or a neighbouring loop can be large and still be needed less. ``accepted_effects`` lists
    the model's accepted effects at the strengths refitted beside the terms (to first order,
    within their allowed ranges), which :func:`write_discovered_effect` puts beside the
    terms."""
    problem = _Problem(adapter, np.asarray(base_x, dtype=float), residual_fit)
    sigma2 = adapter.sigma**2
    support, (lin, coef, design, _) = _pursuit(problem, sigma2)
    if not support:
        return None
    X, q, scale = design[problem.fit], lin.x.size, problem.scale[support]
    sd = np.sqrt(np.diag(sigma2 * np.linalg.pinv(X.T @ X, rcond=1e-12))[q:]) / scale
    r_held = (problem.data - problem.base.predicted)[problem.held]
    after = problem.residual(lin, coef, design)[problem.held]
    noise, data = r_held.size * sigma2, problem.data[problem.held]
    excess = float(r_held @ r_held) - noise
    terms = []
    size = np.sqrt(np.mean((design[problem.held][:, q:] * coef[q:]) ** 2, axis=0))
    cost = _drop_one_costs(problem, lin, design, float(after @ after), sigma2)
    for j, c, s, rms, k in zip(support, coef[q:] / scale, sd, size, cost):
        term = problem.terms[j]
        terms.append({"term": term.name, "kind": term.kinds[0] if c >= 0 else term.kinds[1],
                      "coefficient": float(c), "units": term.units,
                      "ci95": [float(c - Z95 * s), float(c + Z95 * s)],
                      "time_constant_s": None if term.time_constant_s is None else float(term.time_constant_s),
                      "displacement_m": term.displacement_m, "code": term.code,
                      "heldout_displacement_rms_m": float(rms), "heldout_chi2_cost": k})
    explained = float(1.0 - (after @ after - noise) / excess) if excess > 0 else 0.0
    if explained < EXCESS_FRACTION:
        return None  # the held-out rule of the candidates: at least half of the misfit beyond noise
    dominant = max(terms, key=lambda t: t["heldout_chi2_cost"])
    # The accepted effects at the strengths refitted beside the terms: with the terms, the
    # whole force the model lacked (what the effect file refits as one).
    # Within the bounds by the fit (Problem.solve); not clipped, so that the file holds the
    # sum that was fitted.
    x_after = lin.x + coef[:q] / problem.scale_x
    p = len(adapter.structure.names)
    accepted = [{"effect": name, "strength": float(s)} for name, s in zip(adapter.accepted, x_after[p:])]
    return {"terms": terms, "dominant_kind": dominant["kind"], "heldout_error": relative_rms(after, data),
            "heldout_error_before": relative_rms(r_held, data),
            "heldout_excess_explained": explained, "accepted_effects": accepted, "effect_file": None}


def _drop_one_costs(problem, lin, design, rss_held, sigma2) -> list[float]:
    """Per chosen term: the held-out chi^2 rise when it is left out and the rest (the baseline's
    parameters and the other terms, at the same motion) refitted on the fitting levels."""
    r, q = problem.data - lin.predicted, lin.x.size
    out = []
    for k in range(design.shape[1] - q):
        keep = np.delete(np.arange(design.shape[1]), q + k)
        coef = problem.solve(design[problem.fit][:, keep], r[problem.fit], lin)
        rest = (r - design[:, keep] @ coef)[problem.held]
        out.append(float((rest @ rest - rss_held) / sigma2))
    return out


_EFFECT_FILE = '''"""A discovered human-trunk effect, written by trunklab.datagen.diagnosis.discovery.

Load it with ``--effects {file_name}`` and refit the whole discovered force with
``--add discovered_effect``. Strength 1 is the discovered force at T8 (N, positive resisting
forward motion; u in m, v in m/s), the sum of the discovered terms

{lines}

and of the effects accepted before them (the terms were found on the model with these in):

{accepted_lines}

The memoryless terms are in ``memoryless``. The others carry a state along the model's
Newmark step (the stateful effect contract of trunklab.effects.HumanEffect): a relaxation
its displacement low-passed at its time constant, z' = (u - z) / tau (trapezoidal rule);
a feedback the displacements of its latency, a delay line; a hysteresis its presliding
displacement z, dz = du (1 - sign(du) z / z_c), exact for a motion monotonic within a step.
Edit the tables to change or drop a term.

Held-out relative RMS error {before:.4g} before, {after:.4g} after; share of the held-out
misfit beyond noise explained {explained:.3g}.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.effects import HumanEffect

# (coefficient N/m, time constant s, "v" or "u"): relax_v = u - z, the stretch of a Maxwell
# element's spring; relax_u = z, the displacement low-passed at the time constant.
RELAXATIONS = {relaxations}
# (coefficient N/m, latency s): the displacement u(t - latency), fed back.
DELAYS = {delays}
# (coefficient N/m, z_c m): Dahl's presliding displacement z; coefficient * z_c is its sliding force.
LOOPS = {loops}
# The effects the diagnosis had accepted, at the strengths refitted beside the terms above:
# the terms were found on the model with them, so the whole missing force is both. The
# hooks take the strength explicitly: an edited strength is evaluated as written, even one
# outside the effect's allowed range.
ACCEPTED = {accepted}


def memoryless(u, v):
    return {expression}


def _delay_steps(dt_s):
    return [max(1, int(round(latency / dt_s))) for _, latency in DELAYS]


def state_size(dt_s):
    """T8's last displacement, one value per relaxation and loop, each delay line."""
    return 1 + len(RELAXATIONS) + len(LOOPS) + sum(_delay_steps(dt_s))


def memory(u, state, dt_s):
    """(force of the terms with a state, the state after a step to displacement u)."""
    u_last, k = state[..., 0], 1
    force, columns = 0.0 * (u + u_last), [u + 0.0 * u_last]
    for coefficient, tau, of in RELAXATIONS:
        a, b = (2.0 * tau - dt_s) / (2.0 * tau + dt_s), dt_s / (2.0 * tau + dt_s)
        z = a * state[..., k] + b * (u + u_last)
        force = force + coefficient * (u - z if of == "v" else z)
        columns.append(z)
        k += 1
    for coefficient, z_c in LOOPS:
        du = u - u_last
        s = np.sign(du)
        z = s * z_c + (state[..., k] - s * z_c) * np.exp(-np.abs(du) / z_c)
        force = force + coefficient * z
        columns.append(z)
        k += 1
    for (coefficient, _), steps in zip(DELAYS, _delay_steps(dt_s)):
        line = state[..., k:k + steps]  # u(t - steps dt), ..., u(t - dt)
        force = force + coefficient * line[..., 0]
        columns += [line[..., j] for j in range(1, steps)] + [u]
        k += steps
    return force, np.stack(np.broadcast_arrays(*columns), axis=-1)


def accepted_effects():
    """(effect, strength) of each accepted effect."""
    from trunklab.effects import make_effect

    return [(make_effect(name, 0.0, model="human"), strength) for name, strength in ACCEPTED]


def accepted_parts(shape, context):
    """(effect, strength, its state at rest or None) of each accepted effect."""
    return [(e, s, e.initial_state(s, shape, context)) for e, s in accepted_effects()]


@dataclass(frozen=True)
class DiscoveredEffect(HumanEffect):
    name: ClassVar[str] = "discovered_effect"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 10.0)
    typical: ClassVar[float] = 1.0
    # Refitted by --add discovered_effect, not ranked beside the effects it contains.
    diagnosis_candidate: ClassVar[bool] = False
{methods}'''

_MEMORYLESS_METHODS = """
    def force(self, strength, displacement_m, velocity_m_per_s, context):
        u = np.asarray(displacement_m, dtype=float)
        v = np.asarray(velocity_m_per_s, dtype=float)
        accepted = sum(e.force(s, u, v, context) for e, s in accepted_effects())
        return strength * (memoryless(u, v) + accepted)
"""

_STATEFUL_METHODS = """
    # The state: the terms' own (state_size columns), then each stateful accepted effect's.
    def initial_state(self, strength, shape, context):
        own = np.zeros(tuple(shape) + (state_size(context.dt_s),))
        return np.concatenate([own] + [r for _, _, r in accepted_parts(shape, context) if r is not None], axis=-1)

    def _split(self, state, context):
        k, out = state_size(context.dt_s), []
        for effect, s, rest in accepted_parts(state.shape[:-1], context):
            width = 0 if rest is None else rest.shape[-1]
            out.append((effect, s, None if rest is None else state[..., k:k + width]))
            k += width
        return state[..., :state_size(context.dt_s)], out

    def force(self, strength, displacement_m, velocity_m_per_s, context, state):
        u = np.asarray(displacement_m, dtype=float)
        v = np.asarray(velocity_m_per_s, dtype=float)
        own, parts = self._split(state, context)
        accepted = sum(e.force(s, u, v, context) if r is None else e.force(s, u, v, context, r)
                       for e, s, r in parts)
        return strength * (memoryless(u, v) + memory(u, own, context.dt_s)[0] + accepted)

    def advance(self, strength, displacement_m, velocity_m_per_s, context, state):
        u = np.broadcast_to(np.asarray(displacement_m, dtype=float), state.shape[:-1])
        own, parts = self._split(state, context)
        return np.concatenate([memory(u, own, context.dt_s)[1]]
                              + [e.advance(s, u, velocity_m_per_s, context, r) for e, s, r in parts
                                 if r is not None], axis=-1)
"""


def _line(term: dict) -> str:
    tau = "" if term["time_constant_s"] is None else f", time constant {term['time_constant_s']:g} s"
    if term["term"].startswith("dahl") and term.get("displacement_m"):  # coefficient * z_c
        tau += f", sliding force {term['coefficient'] * term['displacement_m']:.4g} N"
    return (f"- {term['coefficient']!r} {term['units']} * {term['term']} ({term['kind']}; "
            f"95 % CI [{term['ci95'][0]:.4g}, {term['ci95'][1]:.4g}]{tau})")


def _loop_z_c(term: dict) -> float:
    """A loop's z_c: its ``displacement_m``, or (an older dict) the millimetres its name says."""
    if term.get("displacement_m"):
        return float(term["displacement_m"])
    return 1e-3 * float(term["term"].split("z_c", 1)[1].split("mm", 1)[0])


def _stateful_tables(terms: list[dict]) -> tuple[list, list, list, list]:
    """(relaxations, delays, loops, terms of none of these forms) of the terms with a state."""
    relaxations, delays, loops, unknown = [], [], [], []
    for t in terms:
        name, c = t["term"], float(t["coefficient"])
        if name.startswith(("relax_v(", "relax_u(")):
            relaxations.append((c, float(t["time_constant_s"]), name[6]))
        elif name.startswith("u(t-"):
            delays.append((c, float(t["time_constant_s"])))
        elif name.startswith("dahl("):
            loops.append((c, _loop_z_c(t)))
        else:
            unknown.append(t)
    return relaxations, delays, loops, unknown


def write_discovered_effect(discovered: dict, path) -> Path:
    """Write ``discovered`` (what :func:`discover` returned) as a plug-in effect file named
    ``discovered_effect``: every term in its force, those with memory, delay or a loop through
    the stateful effect contract (a memoryless class where there are none), plus the
    accepted effects at their refitted strengths (``accepted_effects``), so that strength 1 is
    the whole force the baseline lacked and ``--add discovered_effect`` refits it; sets
    ``discovered["effect_file"]`` to its file name. One process can load one such file: a
    second one's class would take the same effect name."""
    path = Path(path)
    # A term carries its code (null for memory, delay and state); older dicts may lack it.
    codes = {t.name: t.code for t in library(1e-3)}  # names of memory terms vary with dt: none has code
    codes.update({t["term"]: t.get("code") for t in discovered["terms"] if "code" in t})
    memoryless = [t for t in discovered["terms"] if codes.get(t["term"])]
    relaxations, delays, loops, unknown = _stateful_tables(
        [t for t in discovered["terms"] if not codes.get(t["term"])])
    if unknown:
        raise ValueError(f"discovered terms of no known form: {[t['term'] for t in unknown]}")
    expression = " + ".join(f"{t['coefficient']!r} * {codes[t['term']]}" for t in memoryless) or "0.0 * u"
    accepted = [(a["effect"], float(a["strength"])) for a in discovered.get("accepted_effects", [])]
    from trunklab.datagen.effects import make_effect

    stateful = bool(relaxations or delays or loops) or any(
        make_effect(name, 0.0, model="human").is_stateful() for name, _ in accepted)
    path.write_text(_EFFECT_FILE.format(
        file_name=path.name, expression=expression,
        lines="\n".join(map(_line, discovered["terms"])) or "(none)",
        relaxations=repr(relaxations), delays=repr(delays), loops=repr(loops), accepted=repr(accepted),
        accepted_lines="\n".join(f"- {name} at strength {s!r} (accepted by the diagnosis)" for name, s in accepted)
        or "(no effect was accepted)",
        methods=_STATEFUL_METHODS if stateful else _MEMORYLESS_METHODS,
        before=discovered["heldout_error_before"], after=discovered["heldout_error"],
        explained=discovered["heldout_excess_explained"]), encoding="utf-8")
    discovered["effect_file"] = path.name
    return path
