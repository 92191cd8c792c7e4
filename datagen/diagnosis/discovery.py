"""Discovery: which force terms at T8 a human model still lacks, by sparse regression.

Contract: :func:`discover(adapter, base_x) <discover>` takes a
:class:`~trunklab.datagen.diagnosis.human_model.HumanDiagnosisModel` and its base parameters
(the linear structure's, then the accepted effects' strengths) and returns None, or the terms
whose sum best explains what the model still misfits, each with its coefficient in physical
units and 95 % interval (the dict of :func:`discover`). :func:`write_discovered_effect`
turns that into a plug-in effect file (``--effects FILE``).

The linearisation: every effect here is a force f at T8 that resists motion, so the trunk's
displacement is H * (F - f) with H the linear T8 receptance. If the model (prediction y =
H * F) lacks f, its residual is r = y_meas - y ~ -H * f, and f evaluated on the model's own
motion (u_m, v_m: smooth, unlike the noisy data) is to first order the truth's. A term
phi_j(u, v) of a library therefore contributes the column c_j = -H * phi_j(u_m, v_m),
computed with the model's exact linear filter, and r ~ sum_j theta_j c_j is linear in the
coefficients theta. Terms are chosen greedily (orthogonal matching pursuit on standardised
columns, fitting levels only) and each is kept only if the held-out levels' RSS falls by at
least MIN_HELDOUT_CHI2_DROP sigma^2, the held-out rule of the diagnosis.

Limits:

- First order: the missing force is evaluated on the model's motion, not on the true one,
  and filtered by the linear H; a term that changes the motion by tens of percent is found
  with its kind right but its coefficient biased (typically low).
- Where the model already has accepted (nonlinear) effects, the residual is against the
  full model, but the columns are filtered by the *linear* row alone (the accepted effects'
  tangent stiffness and damping are left out of H).
- The baseline's linear parameters were fitted without the missing term and have absorbed
  part of it; the linear terms ``u`` and ``v`` let the regression give that part back.
- Intervals are Wald intervals from the noise alone (sigma^2 (C^T C)^-1): a misfit the
  library cannot express is not in them.
- Hysteresis (a rate-independent loop with internal state) is not in the library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from trunklab.datagen.diagnosis.decide import EXCESS_FRACTION, MIN_HELDOUT_CHI2_DROP, Z95
from trunklab.datagen.diagnosis.human_batch import simulate_rows
from trunklab.datagen.diagnosis.metrics import relative_rms

FRICTION_V_EPS_M_PER_S = 0.005  # the library's Coulomb regularisation (coulomb_friction)
RELAXATION_TIME_CONSTANTS_S = (0.05, 0.1, 0.2, 0.5, 1.0)
FEEDBACK_LATENCIES_S = (0.02, 0.04, 0.06, 0.08, 0.12)
MAX_TERMS = 4  # a longer sum is no diagnosis anyway
REFINE_ITERATIONS = 8  # most passes of a support's fit (it converges in 3-5 on the foreign cases)
CONVERGED = 1e-4  # relative change of the fitted displacement that ends them
RELINEARISATIONS = 3  # Gauss-Newton steps in the baseline's parameters
HALVINGS = 4
LINEARITY = 0.2  # a step is trusted while the prediction moves within 20 % of J's first order
RCOND = 1e-6  # on standardised columns: no steps along directions the data barely see
DEPENDENT = 1e-6  # a column this close (relative norm) to the chosen ones' span adds nothing


def _lowpass(u: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """z with dz/dt = (u - z) / tau from rest (trapezoidal rule, so tau >> dt is not needed)."""
    from scipy.signal import lfilter

    a = (2.0 * tau - dt) / (2.0 * tau + dt)
    b = dt / (2.0 * tau + dt)
    return lfilter([b, b], [1.0, -a], u)


def _delayed(u: np.ndarray, shift: int) -> np.ndarray:
    # The trunk is at rest before the record starts (the push comes after an onset).
    return np.concatenate([np.zeros(min(shift, u.size)), u[: max(u.size - shift, 0)]])


class Term(NamedTuple):
    """One library force phi(u, v) at T8 (N per unit coefficient, positive resists motion)."""

    name: str
    kinds: tuple[str, str]  # (kind where the coefficient is positive, where negative)
    units: str  # the coefficient's
    time_constant_s: float | None
    phi: Callable[[np.ndarray, np.ndarray, float], np.ndarray]  # (u m, v m/s, dt s) -> array
    code: str | None = None  # the memoryless force as Python (u, v), for the effect file


def library(dt_s: float) -> list[Term]:
    """The candidate terms. Memories are in metres, so their coefficients are stiffnesses:
    ``relax_v(tau)`` = int exp(-(t-s)/tau) v(s) ds = u - z (the extension of a Maxwell
    element's spring, coefficient its stiffness k_M, its dashpot k_M tau); ``relax_u(tau)`` =
    z, the displacement low-passed at tau (a stiffness that acts late: creep-like);
    ``u(t-d)`` a displacement fed back after latency d (a reflex's gain, N/m)."""
    def same(kind):
        return (kind, kind)

    terms = [
        Term("u", ("linear_stiffness", "linear_stiffness"), "N/m", None, lambda u, v, dt: u, "u"),
        Term("v", same("viscous"), "N s/m", None, lambda u, v, dt: v, "v"),
        Term("u^3", ("stiffening", "softening"), "N/m^3", None, lambda u, v, dt: u**3, "u**3"),
        Term("v|v|", same("quadratic_damping"), "N s^2/m^2", None, lambda u, v, dt: v * np.abs(v),
             "v * np.abs(v)"),
        Term("tanh(v/5 mm/s)", same("dry_friction"), "N", None,
             lambda u, v, dt: np.tanh(v / FRICTION_V_EPS_M_PER_S), f"np.tanh(v / {FRICTION_V_EPS_M_PER_S!r})"),
    ]
    for tau in RELAXATION_TIME_CONSTANTS_S:
        terms.append(Term(f"relax_v({tau:g} s)", same("relaxation"), "N/m", tau,
                          lambda u, v, dt, tau=tau: u - _lowpass(u, tau, dt)))
        terms.append(Term(f"relax_u({tau:g} s)", same("relaxation"), "N/m", tau,
                          lambda u, v, dt, tau=tau: _lowpass(u, tau, dt)))
    for latency in FEEDBACK_LATENCIES_S:
        shift = max(1, int(round(latency / dt_s)))
        terms.append(Term(f"u(t-{1e3 * shift * dt_s:g} ms)", same("delayed_feedback"), "N/m",
                          shift * dt_s, lambda u, v, dt, shift=shift: _delayed(u, shift)))
    return terms


class _Linearised:
    """The model at base parameters x: its prediction on every trial, the prediction's
    Jacobian in x (forward steps) and its linear H (structure rows and own linear elements)."""

    def __init__(self, adapter, x):
        p = len(adapter.structure.names)
        self.adapter, self.x, self.dt = adapter, x, adapter.dt_s
        self.row = adapter.structure.rows(x[:p])  # the linear baseline, accepted effects or not
        # A structure may carry linear elements of its own (a relaxation, a reflex): part of H.
        own = getattr(adapter.structure, "terms", None)
        self.linear_terms = () if own is None else tuple(own(x[:p]))
        step = np.asarray(adapter.base_step, float)
        step = step if step.shape == x.shape else 1e-4 * np.maximum(np.abs(x), 1.0)
        X = np.vstack([x, x + np.diag(step)])
        pred = adapter.predict(list(range(len(adapter.trials))), X, None, np.zeros(len(X)))
        self.predicted, self.jacobian = pred[0], ((pred[1:] - pred[0]) / step[:, None]).T
        self.bounds = np.cumsum([0] + [t.n_samples for t in adapter.trials])

    def motion(self, u):
        """(u, v) per trial of a smooth displacement on all trials' values."""
        return [(u[a:b], np.gradient(u[a:b], self.dt)) for a, b in zip(self.bounds[:-1], self.bounds[1:])]

    def columns(self, terms, motion) -> np.ndarray:
        """(n values, len(terms)): -H * phi_j(u, v), all terms and trials in one batched pass."""
        n_max = self.adapter.forces.shape[1]
        phi = np.zeros((len(terms), len(motion), n_max))
        for k, term in enumerate(terms):
            for i, (u, v) in enumerate(motion):
                phi[k, i, : u.size] = term.phi(u, v, self.dt)  # zeros after: H is causal
        out = -simulate_rows([self.row], [self.linear_terms], phi.reshape(-1, n_max), self.dt)[0]
        out = out.reshape(len(terms), len(motion), n_max)
        return np.concatenate([out[:, i, : b - a].T for i, (a, b) in enumerate(zip(self.bounds[:-1], self.bounds[1:]))])


class _Problem:
    """r ~ J dx + sum_j theta_j c_j on all trials' values; columns standardised once, by
    their norms on the fitting values at the baseline (so coefficients stay comparable)."""

    def __init__(self, adapter, base_x, residual_fit):
        self.adapter, self.terms = adapter, library(adapter.dt_s)
        fit_units, held_units = adapter.split()
        self.base = _Linearised(adapter, base_x)
        bounds = self.base.bounds
        index = lambda units: np.concatenate([np.arange(bounds[i], bounds[i + 1]) for i in units])  # noqa: E731
        self.fit, self.held = index(fit_units), index(held_units)
        self.data = np.concatenate([t.displacement_m for t in adapter.trials])
        if residual_fit is not None:  # the caller's residual: the data it stands for
            self.data[self.fit] = self.base.predicted[self.fit] + np.asarray(residual_fit, float)
        self.lower, self.upper = np.asarray(adapter.base_lower, float), np.asarray(adapter.base_upper, float)
        self.scale_x = _norms(self.base.jacobian[self.fit])
        self.scale = _norms(self.base.columns(self.terms, self.base.motion(self.base.predicted))[self.fit])

    def design(self, lin, support, motion):
        return np.hstack([lin.jacobian / self.scale_x,
                          lin.columns([self.terms[j] for j in support], motion) / self.scale[support]])

    def _fixed_point(self, support, lin, motion):
        """Fit the support with the terms re-evaluated on the motion that fit predicts, to a
        fixed point u = u_lin + J dx - H * f(u) (f on the baseline's motion alone biases
        strong terms). (rss on the fitting values, (lin, coef, design, motion))."""
        r = self.data - lin.predicted
        state = None
        for _ in range(REFINE_ITERATIONS):
            design = self.design(lin, support, motion)
            coef = np.linalg.lstsq(design[self.fit], r[self.fit], rcond=RCOND)[0]
            fitted = lin.predicted + design @ coef
            if not np.all(np.isfinite(fitted)):
                break  # diverged: keep the last finite fit
            state = (lin, coef, design, motion)
            change = np.linalg.norm(fitted - np.concatenate([u for u, _ in motion]))
            motion = lin.motion(fitted)
            if change <= CONVERGED * np.linalg.norm(fitted):
                break
        rest = (r - state[2] @ state[1])[self.fit]
        return float(rest @ rest), state

    def refine(self, support, lin, motion):
        """The fixed point, then Gauss-Newton in the baseline's parameters: re-linearise (H and
        J) where the fit moved them (the baseline had absorbed part of the missing term, e.g.
        in its damping ratio, and H at the old parameters biases the term). A step is halved
        until the prediction moves as J said (within LINEARITY) and the fitting RSS falls:
        a fitted modal approximation has directions the data barely see, along which a full
        step would wander off."""
        best = self._fixed_point(support, lin, motion)
        every = list(range(len(self.adapter.trials)))
        for _ in range(RELINEARISATIONS):
            lin, coef, _, motion = best[1]
            step = coef[: lin.x.size] / self.scale_x
            for _ in range(HALVINGS + 1):
                x = np.clip(lin.x + step, self.lower, self.upper)
                expected = lin.jacobian @ (x - lin.x)
                moved = self.adapter.predict(every, x[None, :], None, np.zeros(1))[0] - lin.predicted
                if np.linalg.norm(moved - expected) <= LINEARITY * np.linalg.norm(expected):
                    trial = self._fixed_point(support, _Linearised(self.adapter, x), motion)
                    if trial[0] < best[0]:
                        break
                step = 0.5 * step
            else:
                break  # no step along the Gauss-Newton direction helps: converged, or stuck
            improvement = best[0] - trial[0]
            best = trial
            if improvement < 1e-3 * trial[0]:
                break
        return best[1]

    def residual(self, lin, coef, design):
        return self.data - lin.predicted - design @ coef


def _norms(M):
    n = np.linalg.norm(M, axis=0)
    return np.where(n > 0, n, 1.0)


def _basis(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the column space of M (its numerically independent part)."""
    U, s, _ = np.linalg.svd(M, full_matrices=False)
    return U[:, s > 1e-10 * s[0]] if s.size and s[0] > 0 else U[:, :0]


def _pursuit(problem: _Problem, sigma2: float):
    """Greedy support (orthogonal matching pursuit on the fitting values, the baseline's
    parameters always free); (support, (lin, coef, design, motion)). A term is kept only if
    the held-out RSS then falls by MIN_HELDOUT_CHI2_DROP sigma^2 and, after the first, by
    EXCESS_FRACTION of the held-out misfit beyond noise the earlier terms left. Why the
    share: with 10^3 held-out values, a sliver of systematic misfit (the baseline's own
    distortion, the first-order limits) is worth far more than 25 in chi^2, and each further
    term absorbs one; a term the data call for removes a large part of what is left."""
    fit, held = problem.fit, problem.held
    threshold, noise = MIN_HELDOUT_CHI2_DROP * sigma2, held.size * sigma2
    state = problem.refine([], problem.base, problem.base.motion(problem.base.predicted))
    rest = problem.residual(*state[:3])
    support, rss_held = [], float(rest[held] @ rest[held])
    while len(support) < MAX_TERMS:
        lin, coef, design, motion = state
        A = lin.columns(problem.terms, motion)[fit] / problem.scale
        Q = _basis(design[fit])
        r_perp = rest[fit]  # a least-squares residual: orthogonal to Q already
        A_perp = A - Q @ (Q.T @ A)
        norm = np.linalg.norm(A_perp, axis=0)
        # What each term adds beyond the chosen ones: a column in their span (relax_u = u -
        # relax_v, u next to a stiffness parameter) adds nothing and is passed over.
        gain = np.where(norm > DEPENDENT, (A_perp.T @ r_perp) ** 2 / np.maximum(norm, DEPENDENT) ** 2, -1.0)
        gain[support] = -1.0
        j = int(np.argmax(gain))
        if gain[j] <= 0:
            break
        trial = problem.refine(support + [j], lin, motion)
        trial_rest = problem.residual(*trial[:3])
        rss_new = float(trial_rest[held] @ trial_rest[held])
        drop = rss_held - rss_new
        if drop < threshold or (support and drop < EXCESS_FRACTION * (rss_held - noise)):
            break  # the fitting levels' favourite does not carry over, or adds a sliver: stop
        support, state, rest, rss_held = support + [j], trial, trial_rest, rss_new
    return support, state


def discover(adapter, base_x, residual_fit=None) -> dict | None:
    """The missing force terms at T8 that the held-out levels confirm, or None.

    ``base_x`` is the adapter's full base vector (linear structure's parameters, then the
    accepted effects' strengths). ``residual_fit``, if given, is measured - predicted at
    ``base_x`` on the fitting levels (concatenated as ``adapter.data(fit_units)``), e.g. a
    caller's own; it stands for the fitting data. Terms come in the order chosen (the first
    explains the most of the fitting misfit)."""
    problem = _Problem(adapter, np.asarray(base_x, dtype=float), residual_fit)
    sigma2 = adapter.sigma**2
    support, (lin, coef, design, _) = _pursuit(problem, sigma2)
    if not support:
        return None
    # Wald intervals of the joint fit (baseline parameters and terms), from the noise alone.
    X = design[problem.fit]
    q = lin.x.size
    scale = problem.scale[support]
    sd = np.sqrt(np.diag(sigma2 * np.linalg.pinv(X.T @ X, rcond=1e-12))[q:]) / scale
    theta = coef[q:] / scale
    r_held = (problem.data - problem.base.predicted)[problem.held]
    held_after = problem.residual(lin, coef, design)[problem.held]
    rss_before, rss_after = float(r_held @ r_held), float(held_after @ held_after)
    noise = r_held.size * sigma2
    excess = rss_before - noise
    data_held = problem.data[problem.held]
    found = []
    for j, c, s in zip(support, theta, sd):
        term = problem.terms[j]
        found.append({"term": term.name, "kind": term.kinds[0] if c >= 0 else term.kinds[1],
                      "coefficient": float(c), "units": term.units,
                      "ci95": [float(c - Z95 * s), float(c + Z95 * s)],
                      "time_constant_s": None if term.time_constant_s is None else float(term.time_constant_s)})
    return {"terms": found, "heldout_error": relative_rms(held_after, data_held),
            "heldout_error_before": relative_rms(r_held, data_held),
            "heldout_excess_explained": float(1.0 - (rss_after - noise) / excess) if excess > 0 else 0.0,
            "effect_file": None}


_EFFECT_TEMPLATE = '''"""A discovered human-trunk effect, written by trunklab.datagen.diagnosis.discovery.

Load it with ``--effects {file_name}``; strength 1 is the force the discovery fitted
(force at T8, N, positive resisting forward motion; u in m, v in m/s):

{memoryless}
Not expressible as a memoryless force (left out of ``force``; they need a state or a delay):

{memory}
Held-out relative RMS error {before:.4g} before, {after:.4g} after; share of the held-out
misfit beyond noise explained {explained:.3g}.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.effects import HumanEffect


@dataclass(frozen=True)
class DiscoveredEffect(HumanEffect):
    name: ClassVar[str] = "discovered_effect"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 10.0)
    typical: ClassVar[float] = 1.0

    def force(self, strength, displacement_m, velocity_m_per_s, context):
        u = np.asarray(displacement_m, dtype=float)
        v = np.asarray(velocity_m_per_s, dtype=float)
        return strength * ({expression})
'''


def _line(term: dict) -> str:
    lo, hi = term["ci95"]
    tau = "" if term["time_constant_s"] is None else f", time constant {term['time_constant_s']:g} s"
    return (f"- {term['coefficient']!r} {term['units']} * {term['term']} ({term['kind']}; "
            f"95 % CI [{lo:.4g}, {hi:.4g}]{tau})")


def write_discovered_effect(discovered: dict, path) -> Path:
    """Write ``discovered`` as a plug-in effect file at ``path``; sets its ``effect_file``."""
    path = Path(path)
    codes = {t.name: t.code for t in library(1e-3)}
    memoryless = [t for t in discovered["terms"] if codes.get(t["term"]) is not None]
    memory = [t for t in discovered["terms"] if codes.get(t["term"]) is None]
    expression = " + ".join(f"{t['coefficient']!r} * {codes[t['term']]}" for t in memoryless) or "0.0 * u"
    path.write_text(_EFFECT_TEMPLATE.format(
        file_name=path.name, expression=expression,
        memoryless="\n".join(map(_line, memoryless)) + "\n" if memoryless else "(none)\n",
        memory="\n".join(map(_line, memory)) if memory else "(none)",
        before=discovered["heldout_error_before"], after=discovered["heldout_error"],
        explained=discovered["heldout_excess_explained"]), encoding="utf-8")
    discovered["effect_file"] = path.name
    return path
