"""The effect contract, checked by running an effect through its family's real dynamics.

Contract: :func:`check_effect(cls)` runs four checks (six on a stateful one) on an effect class (a registered name,
a class or ``"package.module:Class"``) and returns an :class:`EffectCheck`; with
``raise_on_failure`` (the default) a failed check raises :class:`EffectContractError`
naming every failure and its figure. The checks:

- ``baseline_at_zero``: at strength 0 the effect's hooks change nothing, and the response
  run through the effect's own path (the nonlinear Newmark step of the human model, the rod
  arrays of the elephant model) equals the baseline's;
- ``continuous``: the response's change from the baseline shrinks with the strength (at a
  hundredth of ``typical`` it is at most :data:`CONTINUITY_RATIO` of the change at
  ``typical``, or at round-off level);
- ``visible_at_typical``: at ``typical`` the response's change, measured with the family's
  realistic instrument noise (:data:`trunklab.datagen.measurements.noise.REALISTIC`: the
  laser at T8, the markers on the trunk), is worth a chi^2 of at least :data:`VISIBLE_CHI2`
  over the probe's samples: the held-out rule's threshold, so a refit can start there;
- ``rows_independent``: one row of a batch gives the same response whatever the other
  rows' strengths are (the diagnosis batches candidates at many strengths).

A stateful human effect (one that overrides ``initial_state``,
:mod:`trunklab.datagen.effects.human`) is held to two more:

- ``state_contract``: along the probe's own T8 motion, for a batch of three rows, the state at
  rest has the batch's shape in front and is finite; ``force`` (with its derivatives) leaves
  the state it is given as it was (the Newton iteration evaluates it several times per
  step) and returns one finite value per row; ``advance`` returns a finite array of the
  state's shape and leaves its input as it was. The figure is the number of steps at which
  any of this failed;
- ``repeatable``: a second run of the same strengths gives the same response (a state kept
  anywhere but in the array the step hands the effect, on the class or in a global, carries
  over from run to run).

The human probe pushes P1's calibrated trunk at T8 with a 100 N step (25 ms rise, 1 s at
1 kHz, the response of seed 000's Table 2 tests); the elephant probe runs two short reaches
(0.6 s) of the rod model with fixed synergy numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trunklab.datagen.effects.base import effect_class
from trunklab.datagen.measurements.noise import REALISTIC

VISIBLE_CHI2 = 25.0  # the held-out decision's chi^2 drop (trunklab.datagen.diagnosis.decide)
CONTINUITY_RATIO = 0.1
ZERO_TOLERANCE = 1e-9  # relative RMS: round-off of two integrations of the same equations


class EffectContractError(AssertionError):
    """An effect broke the contract; the message names each failed check."""


@dataclass(frozen=True)
class CheckOutcome:
    name: str
    passed: bool
    figure: float
    requirement: str


@dataclass(frozen=True)
class EffectCheck:
    effect: str
    model: str
    outcomes: tuple[CheckOutcome, ...] = field(default_factory=tuple)

    @property
    def passed(self) -> bool:
        return all(o.passed for o in self.outcomes)

    def failures(self) -> list[str]:
        return [f"{o.name}: {o.figure:.3g} ({o.requirement})" for o in self.outcomes if not o.passed]

    def raise_if_failed(self) -> "EffectCheck":
        if not self.passed:
            raise EffectContractError(f"effect {self.effect!r} breaks the contract: " + "; ".join(self.failures()))
        return self

    def to_json(self) -> dict:
        return {"effect": self.effect, "model": self.model, "passed": self.passed,
                "checks": [o.__dict__ for o in self.outcomes]}


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    scale = float(np.sqrt(np.mean(np.square(b))))
    return float(np.sqrt(np.mean(np.square(a - b)))) / max(scale, 1e-300)


def _probe_strengths(cls) -> tuple[float, float, float]:
    lo, hi = cls.allowed
    typical = float(np.clip(cls.typical, lo, hi))
    small = float(np.clip(0.01 * typical, lo, hi))
    other = float(np.clip(2.0 * typical, lo, hi))
    return typical, small, other


def _human_simulator():
    from trunklab.datagen.diagnosis.human_batch import modal_rows, simulate_groups
    from trunklab.datagen.human import calibrated_parameters
    from trunklab.datagen.human.anthropometry import subject_anthropometry

    anthropometry = subject_anthropometry("P1")
    p = calibrated_parameters("P1")
    x = np.array([p.stiffness_scale, p.mass_scale, p.damping_ratio])
    dt, n_t = 1e-3, 1000
    t = np.arange(n_t) * dt
    force = 100.0 * np.clip(t / 0.025, 0.0, 1.0)

    def run(cls, strengths):
        strengths = np.asarray(strengths, dtype=float)
        return simulate_groups(anthropometry, np.repeat(x[None], len(strengths), 0),
                               [cls] * len(strengths), strengths, force[None], dt)[:, 0]

    def baseline():
        return simulate_groups(anthropometry, x[None], [None], [0.0], force[None], dt)[0, 0]

    def nonlinear_path_at_zero(cls):
        # The effect's own Newmark path, forced at strength 0 (the batch skips it there).
        from trunklab.datagen.diagnosis.human_batch import _nonlinear

        return _nonlinear([modal_rows(anthropometry, x)], [0], [((cls, 0.0),)], force[None], dt)[0]

    def state_failures(cls, strengths):
        return _state_failures(cls, strengths, baseline(), modal_rows(anthropometry, x).static_stiffness, dt)

    run.state_failures = state_failures
    return run, baseline, nonlinear_path_at_zero, REALISTIC.laser_sd_m


STATE_PROBE_STEPS = 200


def _state_failures(cls, strengths, motion, static_stiffness_N_per_m, dt) -> int:
    """Steps (of :data:`STATE_PROBE_STEPS` along ``motion``) at which the state contract of the
    module docstring failed, for three rows moving a little differently."""
    from trunklab.datagen.effects.human import HumanEffectContext

    strengths = np.asarray(strengths, dtype=float)
    rows = strengths.size
    context = HumanEffectContext(np.full(rows, static_stiffness_N_per_m), dt)
    effect = cls(0.0)
    u_all = motion[None, :STATE_PROBE_STEPS] * np.linspace(0.8, 1.2, rows)[:, None]
    v_all = np.gradient(u_all, dt, axis=1)
    try:
        state = np.asarray(effect.initial_state(strengths, (rows,), context), dtype=float)
    except Exception:
        return STATE_PROBE_STEPS
    if state.shape[:1] != (rows,) or not np.all(np.isfinite(state)):
        return STATE_PROBE_STEPS
    failures = 0
    for n in range(STATE_PROBE_STEPS):
        u, v = u_all[:, n], v_all[:, n]
        before = state.copy()
        try:
            out = [np.broadcast_to(np.asarray(a, dtype=float), (rows,))
                   for a in effect.force_with_derivatives(strengths, u, v, context, state)]
            kept = np.array_equal(state, before) and all(np.all(np.isfinite(a)) for a in out)
            new = np.asarray(effect.advance(strengths, u, v, context, state), dtype=float)
            kept = kept and np.array_equal(state, before) and new.shape == state.shape and np.all(np.isfinite(new))
        except Exception:
            return failures + STATE_PROBE_STEPS - n
        failures += not kept
        state = new
    return failures


def _elephant_simulator():
    from trunklab.datagen.diagnosis.elephant_sim import simulate_centres
    from trunklab.datagen.elephant.synergy import Synergy
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    reaches = np.array([Synergy(60.0, 40.0, 250.0, 0.6, 0.3, 40.0, 20.0, 60.0).as_array(),
                        Synergy(40.0, 30.0, 180.0, 0.5, 0.25, 200.0, 10.0, 0.0).as_array()])
    durations = np.array([0.6, 0.6])

    def trunks_at(cls, strength):
        return ElephantTrunk(effects=(cls(strength).validate(),))

    def run(cls, strengths):
        trunks = [trunks_at(cls, float(s)) for s in strengths for _ in durations]
        out = simulate_centres(trunks, np.tile(reaches, (len(strengths), 1)),
                               np.tile(durations, len(strengths)))
        return out.reshape(len(strengths), -1)

    def baseline():
        return simulate_centres([ElephantTrunk()] * len(durations), reaches, durations).reshape(-1)

    def nonlinear_path_at_zero(cls):
        # Strength 0 must leave every rod array of the model as the baseline's, bit for bit.
        with_effect, plain = trunks_at(cls, 0.0), ElephantTrunk()
        same = (np.array_equal(with_effect.rod_youngs_modulus_Pa, plain.rod_youngs_modulus_Pa)
                and np.array_equal(with_effect.rod_damping_N_s_m, plain.rod_damping_N_s_m)
                and with_effect.bulk_modulus_Pa == plain.bulk_modulus_Pa)
        return run(cls, [0.0])[0] if same else np.full(1, np.nan)

    return run, baseline, nonlinear_path_at_zero, REALISTIC.marker_sd_m


_SIMULATORS = {"human": _human_simulator, "elephant": _elephant_simulator}


def check_effect(spec, raise_on_failure: bool = True) -> EffectCheck:
    """Run the contract checks on an effect class (four; six for a stateful human effect);
    see the module docstring."""
    cls = effect_class(spec)
    run, baseline, at_zero, noise_sd = _SIMULATORS[cls.model]()
    typical, small, other = _probe_strengths(cls)
    y0 = baseline()
    zero = at_zero(cls)
    zero_error = _relative(zero.reshape(y0.shape), y0) if np.all(np.isfinite(zero)) else np.inf
    batch = run(cls, [other, typical, small])
    alone = run(cls, [typical])[0]
    change_typical = _relative(batch[1], y0)
    change_small = _relative(batch[2], y0)
    chi2_typical = float(np.sum(np.square((batch[1] - y0) / noise_sd)))
    ratio = change_small / change_typical if change_typical > 0 else np.inf
    dependence = _relative(batch[1], alone) if np.all(np.isfinite(alone)) else np.inf
    outcomes = (
        CheckOutcome("baseline_at_zero", bool(zero_error <= ZERO_TOLERANCE), zero_error,
                     f"relative RMS change at strength 0 <= {ZERO_TOLERANCE:g}"),
        CheckOutcome("continuous", bool((np.isfinite(ratio) and ratio <= CONTINUITY_RATIO)
                                        or change_small <= ZERO_TOLERANCE), ratio,
                     f"change at {small:g} / change at {typical:g} <= {CONTINUITY_RATIO:g}"),
        CheckOutcome("visible_at_typical", bool(chi2_typical >= VISIBLE_CHI2), chi2_typical,
                     f"chi^2 of the change at typical {typical:g}, realistic noise, >= {VISIBLE_CHI2:g}"),
        CheckOutcome("rows_independent", bool(dependence <= ZERO_TOLERANCE), dependence,
                     f"relative RMS between a row batched and alone <= {ZERO_TOLERANCE:g}"),
    )
    if getattr(cls, "is_stateful", lambda: False)():
        failures = run.state_failures(cls, [other, typical, small])
        again = run(cls, [other, typical, small])
        repeat = _relative(again, batch) if np.all(np.isfinite(again)) else np.inf
        outcomes += (
            CheckOutcome("state_contract", failures == 0, float(failures),
                         f"steps of {STATE_PROBE_STEPS} where the state was changed by force, "
                         "misshapen or not finite == 0"),
            CheckOutcome("repeatable", bool(repeat <= ZERO_TOLERANCE), repeat,
                         f"relative RMS between two runs of the same strengths <= {ZERO_TOLERANCE:g}"),
        )
    result = EffectCheck(cls.name, cls.model, outcomes)
    return result.raise_if_failed() if raise_on_failure else result
