"""Reference integrator: scipy ``solve_ivp`` (RK45, the paper's ode45) for one trunk.

Contract: :func:`simulate_reference` integrates the same equations as
:func:`trunklab.datagen.elephant.dynamics.simulate_batch` (same forces, damping, gravity and
piecewise-constant controls) for a single trunk with adaptive RK45 and tight tolerances,
and returns positions (n_t, N, 3) at the record times. It is slow by design and serves as
the accuracy reference for the batched integrator.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from trunklab.datagen.elephant.dynamics import CONTROL_HZ
from trunklab.datagen.elephant.rods import accelerations
from trunklab.datagen.elephant.trunk import ElephantTrunk


def simulate_reference(trunk: ElephantTrunk, rod_tensions_N: np.ndarray, duration_s: float,
                       initial_positions_m: np.ndarray, record_hz: float = 100.0,
                       control_hz: float = CONTROL_HZ, rtol: float = 1e-7, atol: float = 1e-10):
    """(t_s, positions (n_t, N, 3)) for controls (n_ctrl, R) from rest at the given positions."""
    system = trunk.rod_system
    n = trunk.n_nodes
    controls = np.asarray(rod_tensions_N, dtype=float)
    t_rec = np.arange(int(round(duration_s * record_hz)) + 1) / record_hz
    y = np.concatenate([np.asarray(initial_positions_m, float).ravel(), np.zeros(3 * n)])
    out = [np.asarray(initial_positions_m, float)]
    # Integrate interval by interval so every control switch is a step boundary (RK45
    # would otherwise smear the discontinuity in the force).
    n_ctrl_total = int(round(duration_s * control_hz))
    for c in range(n_ctrl_total):
        t0, t1 = c / control_hz, (c + 1) / control_hz
        tension = controls[min(c, controls.shape[0] - 1)]

        def rhs(_t, state, tension=tension):
            x, v = state[: 3 * n].reshape(n, 3), state[3 * n:].reshape(n, 3)
            return np.concatenate([v.ravel(), accelerations(system, x, v, tension).ravel()])

        inside = t_rec[(t_rec > t0 + 1e-12) & (t_rec <= t1 + 1e-12)]
        sol = solve_ivp(rhs, (t0, t1), y, method="RK45", t_eval=inside if inside.size else None,
                        rtol=rtol, atol=atol)
        y = sol.y[:, -1]
        for col in range(len(inside)):
            out.append(sol.y[: 3 * n, col].reshape(n, 3))
    return t_rec, np.stack(out)
