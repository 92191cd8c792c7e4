"""A human-trunk plug-in effect with a state: a viscoelastic Maxwell branch at T8.

Pass this file to the commands that diagnose the model, and the effect is available by name:

    trunklab diagnose human --effects examples/plugins/human_maxwell_branch.py \\
        --measurements meas.csv --out diag

Physics: a spring s * k in series with a dashpot s * k * tau, from T8 to ground (k the
trunk's static T8 stiffness, tau = 0.3 s): the force f follows a quick push like a spring
and then relaxes, f' + f / tau = s k u'. Strength 0 is no branch.

A force that depends on the past needs a state, which the effect does not keep itself: the
Newmark step hands it one (a row per batch row) and asks for the next one once a step's
displacement is solved. Here the state is (f, u) at the end of the last step, and the
trapezoidal rule over the step gives f_n = ((1 - a) f_{n-1} + s k (u_n - u_{n-1})) / (1 + a),
a = dt / (2 tau): the same rule as the Newmark step itself. Only ``force`` and ``advance`` are
written; the force's derivatives (at the fixed state) come from the contract's finite
differences. Check it with ``trunklab.effects.testing.check_effect(MaxwellBranch)``.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from trunklab.effects import HumanEffect


@dataclass(frozen=True)
class MaxwellBranch(HumanEffect):
    name: ClassVar[str] = "maxwell_branch"
    units: ClassVar[str] = "1"
    allowed: ClassVar[tuple[float, float]] = (0.0, 5.0)
    typical: ClassVar[float] = 0.2
    time_constant_s: ClassVar[float] = 0.3

    def initial_state(self, strength, shape, context):
        return np.zeros(tuple(shape) + (2,))  # (branch force N, T8 displacement m) at rest

    def force(self, strength, displacement_m, velocity_m_per_s, context, state):
        a = context.dt_s / (2.0 * self.time_constant_s)
        spring = strength * context.static_t8_stiffness_N_per_m
        return ((1.0 - a) * state[..., 0] + spring * (displacement_m - state[..., 1])) / (1.0 + a)

    def advance(self, strength, displacement_m, velocity_m_per_s, context, state):
        force = self.force(strength, displacement_m, velocity_m_per_s, context, state)
        return np.stack([force, np.broadcast_to(displacement_m, force.shape)], axis=-1)
