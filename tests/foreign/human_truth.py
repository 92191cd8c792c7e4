"""Truth data for the human diagnosis from simulators that are not trunklab's.

Nothing here imports trunklab: the trunks are lumped ODEs integrated with
``scipy.integrate.solve_ivp``, the files are written with pandas in the columns the
diagnosis reads (``subject, trial, age_y, mass_kg, height_cm, force_max_N, t_s, force_N,
displacement_mm``), and the truth goes to its own JSON file beside the measurements
(``<stem>.truth.json``), which the diagnosis must never open.

Structures (all tuned to subject P2 of Table 2 of the paper, seed 000: damped frequency
3.5 Hz, damping ratio 0.3, peak compliance max|d|/F = 0.2 mm/N for the protocol's push):

- ``sdof``: one mass at T8 on a spring and a viscous dashpot to ground.
- ``two_dof``: two masses in series, ground - (k2, c2) - lower mass - (k1, c1) - T8 mass; the
  force acts on T8, the laser looks at T8. Modes 3.5 Hz (zeta 0.30) and 9.0 Hz (zeta 0.36);
  the damping is not proportional.
- ``pad``: the ``sdof`` trunk behind a compliant contact pad. The load cell sits on a pusher
  head of 0.8 kg, which presses T8 through a pad (a spring and a dashpot, 30 kN/m and
  40 N s/m); the laser looks at T8. The force that reaches T8 is not the recorded one.

Planted effects, each a force at T8 that resists forward motion (N, SI inside):

in trunklab's library (same physical meaning, written from its documentation):
  ``stiffness_softening``  -s k u^3 / (u_ref^2 + u^2), u_ref = 20 mm, k the static stiffness at T8
  ``quadratic_damping``    c2 v |v|                  (strength c2 in N s^2/m^2)
  ``coulomb_friction``     Fc tanh(v / 5 mm/s)       (strength Fc in N)
outside it:
  ``strain_stiffening``    +s k u^3 / u_ref^2
  ``maxwell_relaxation``   a spring s k in series with a dashpot (s k) tau_M, tau_M = 0.2 s,
                           between T8 and ground (internal state z: dz/dt = (u - z) / tau_M)
  ``delayed_reflex``       g k u(t - tau_r), tau_r = 60 ms (method of steps)
  ``contact_stop``         s k delta softplus((u - u_c) / delta): a one-sided stop engaging past
                           u_c = 12 mm (delta = 0.5 mm smooths the corner)
  ``dahl_friction``        Fd z with Dahl's presliding state dz/dt = (v / x_d)(1 - z sgn v),
                           x_d = 1 mm: friction with hysteresis, not a function of (u, v)

Every run integrates the same state (structure's states, the Maxwell dashpot's z and Dahl's
state) over
the same segments (at most 20 ms, with breaks at the ramps' corners), and a strength of 0
makes the planted force exactly 0, so strength 0 reproduces the null file bit for bit.

Noise as trunklab's synthetic data: white Gaussian, 0.05 mm on the laser, 0.5 N on the load
cell (times ``noise_scale``); per trial, first the force's noise, then the displacement's,
from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

U_REF_M = 0.020
COULOMB_V_EPS = 0.005
MAXWELL_TAU_S = 0.2
REFLEX_DELAY_S = 0.060
SEGMENT_S = 0.020           # <= the reflex delay, so the delayed state is always known
LASER_SD_MM = 0.05
LOAD_CELL_SD_N = 0.5

# Subject P2 of Table 1 (age, mass, height), as the measurement file carries it.
P2_ANTHROPOMETRY = {"age_y": 38.0, "mass_kg": 75.0, "height_cm": 178.0}

LIBRARY_EFFECTS = {              # name: (weaker, stronger) strength
    "stiffness_softening": (0.15, 0.3),
    "quadratic_damping": (300.0, 800.0),
    "coulomb_friction": (8.0, 15.0),
    "strain_stiffening": (0.1, 0.25),
}
OUTSIDE_EFFECTS = {
    "maxwell_relaxation": (0.25, 0.5),
    "delayed_reflex": (0.1, 0.25),
    "contact_stop": (1.0, 3.0),
    "dahl_friction": (8.0, 15.0),
}
EFFECTS = {**LIBRARY_EFFECTS, **OUTSIDE_EFFECTS}
STRENGTH_UNITS = {"stiffness_softening": "1", "quadratic_damping": "N*s^2/m^2",
                  "coulomb_friction": "N", "strain_stiffening": "1",
                  "maxwell_relaxation": "1 (spring k_M / k)", "delayed_reflex": "1 (gain g)",
                  "contact_stop": "1 (stop stiffness / k)", "dahl_friction": "N"}
CONTACT_U_M, CONTACT_SMOOTH_M, DAHL_X_M = 0.012, 0.0005, 0.001


# ------------------------------------------------------------------------ protocol
@dataclass(frozen=True)
class Protocol:
    """Push and release at T8. ``rise_s`` 0 gives ideal steps (for closed-form checks);
    ``release_s`` None releases at min(1.1 s, 0.55 duration)."""

    force_levels_N: tuple[float, ...] = (60.0, 80.0, 100.0, 120.0, 140.0)
    duration_s: float = 2.0
    sample_rate_hz: float = 2000.0
    onset_s: float = 0.1
    rise_s: float = 0.028
    release_s: float | None = None

    @property
    def release(self) -> float:
        return min(1.1, 0.55 * self.duration_s) if self.release_s is None else self.release_s

    def times(self) -> np.ndarray:
        return np.arange(int(round(self.duration_s * self.sample_rate_hz))) / self.sample_rate_hz

    def corners(self) -> list[float]:
        out = [self.onset_s, self.onset_s + self.rise_s, self.release, self.release + self.rise_s]
        return [c for c in out if 0.0 < c < self.duration_s]


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)   # C2 quintic: a smooth rise


def applied_force(protocol: Protocol, level_N: float, t, side_of=None):
    """Force (N) the pusher applies at times ``t``. With ``rise_s`` 0 the steps' side is
    decided by ``side_of`` (a time inside the current segment) so that an integrator step
    ending on a jump sees one side only."""
    t = np.asarray(t, float)
    if protocol.rise_s > 0:
        up = _smoothstep((t - protocol.onset_s) / protocol.rise_s)
        down = _smoothstep((t - protocol.release) / protocol.rise_s)
    else:
        ref = t if side_of is None else np.full_like(t, side_of)
        up = (ref >= protocol.onset_s).astype(float)
        down = (ref >= protocol.release).astype(float)
    return level_N * (up - down)


# ------------------------------------------------------------------------ structures
@dataclass(frozen=True)
class SDOF:
    name: str = "sdof"
    m_kg: float = 12.8854
    k_N_per_m: float = 6847.8
    c_N_s_per_m: float = 178.23

    n_states = 2        # u, v (T8)
    t8 = 0

    @property
    def static_stiffness(self) -> float:
        return self.k_N_per_m

    def rhs(self, y, force, f_t8):
        u, v = y[0], y[1]
        return [v, (force - self.c_N_s_per_m * v - self.k_N_per_m * u - f_t8) / self.m_kg]

    def linear_matrices(self):
        """(A, B) of dx/dt = A x + B F for the structure without effects."""
        m, k, c = self.m_kg, self.k_N_per_m, self.c_N_s_per_m
        return np.array([[0.0, 1.0], [-k / m, -c / m]]), np.array([0.0, 1.0 / m])


@dataclass(frozen=True)
class TwoDOF:
    name: str = "two_dof"
    m1_kg: float = 10.8616          # T8
    m2_kg: float = 9.0
    k1_N_per_m: float = 15925.7     # between T8 and the lower mass
    k2_N_per_m: float = 12011.9     # lower mass to ground
    c1_N_s_per_m: float = 60.0
    c2_N_s_per_m: float = 410.99

    n_states = 4        # u1, v1 (T8), u2, v2
    t8 = 0

    @property
    def static_stiffness(self) -> float:
        return 1.0 / (1.0 / self.k1_N_per_m + 1.0 / self.k2_N_per_m)

    def rhs(self, y, force, f_t8):
        u1, v1, u2, v2 = y[0], y[1], y[2], y[3]
        link = self.k1_N_per_m * (u1 - u2) + self.c1_N_s_per_m * (v1 - v2)
        return [v1, (force - link - f_t8) / self.m1_kg,
                v2, (link - self.k2_N_per_m * u2 - self.c2_N_s_per_m * v2) / self.m2_kg]

    def linear_matrices(self):
        m1, m2, k1, k2, c1, c2 = (self.m1_kg, self.m2_kg, self.k1_N_per_m, self.k2_N_per_m,
                                  self.c1_N_s_per_m, self.c2_N_s_per_m)
        A = np.array([[0, 1, 0, 0],
                      [-k1 / m1, -c1 / m1, k1 / m1, c1 / m1],
                      [0, 0, 0, 1],
                      [k1 / m2, c1 / m2, -(k1 + k2) / m2, -(c1 + c2) / m2]], float)
        return A, np.array([0.0, 1.0 / m1, 0.0, 0.0])


@dataclass(frozen=True)
class PadSDOF:
    name: str = "pad"
    trunk: SDOF = field(default_factory=SDOF)
    head_kg: float = 0.8
    pad_k_N_per_m: float = 30000.0
    pad_c_N_s_per_m: float = 40.0

    n_states = 4        # u, v (T8), uh, vh (pusher head)
    t8 = 0

    @property
    def static_stiffness(self) -> float:
        return self.trunk.k_N_per_m

    def rhs(self, y, force, f_t8):
        u, v, uh, vh = y[0], y[1], y[2], y[3]
        tr = self.trunk
        pad = self.pad_k_N_per_m * (uh - u) + self.pad_c_N_s_per_m * (vh - v)
        return [v, (pad - tr.c_N_s_per_m * v - tr.k_N_per_m * u - f_t8) / tr.m_kg,
                vh, (force - pad) / self.head_kg]

    def linear_matrices(self):
        tr = self.trunk
        m, k, c, mh, kp, cp = (tr.m_kg, tr.k_N_per_m, tr.c_N_s_per_m, self.head_kg,
                               self.pad_k_N_per_m, self.pad_c_N_s_per_m)
        A = np.array([[0, 1, 0, 0],
                      [-(k + kp) / m, -(c + cp) / m, kp / m, cp / m],
                      [0, 0, 0, 1],
                      [kp / mh, cp / mh, -kp / mh, -cp / mh]], float)
        return A, np.array([0.0, 0.0, 0.0, 1.0 / mh])


STRUCTURES = {"sdof": SDOF(), "two_dof": TwoDOF(), "pad": PadSDOF()}


# ------------------------------------------------------------------------ simulation
def _check(effect: str | None, strength: float) -> None:
    if effect is not None and effect not in EFFECTS:
        raise ValueError(f"unknown effect {effect!r}; known: {', '.join(EFFECTS)}")
    if effect is None and strength != 0:
        raise ValueError("a strength needs an effect")


def simulate_trial(structure, effect: str | None, strength: float, protocol: Protocol,
                   level_N: float, rtol: float = 1e-9, atol: float = 1e-12) -> np.ndarray:
    """Noise-free T8 displacement (m) at the protocol's sample times for one force level."""
    _check(effect, strength)
    t = protocol.times()
    k = structure.static_stiffness
    s = float(strength)
    ns, i8 = structure.n_states, structure.t8
    w = {name: (s if name == effect else 0.0) for name in EFFECTS}
    past: list[tuple[float, float, object]] = []   # (start, end, dense solution)

    def delayed_u(tq: float) -> float:
        if tq <= 0.0:
            return 0.0                                # at rest before the record
        for a, b, sol in reversed(past):
            if a <= tq <= b:
                return float(sol(tq)[i8])
        raise RuntimeError("delayed state outside the integrated history")

    def rhs_factory(side):
        def rhs(tt, y):
            u, v, z = y[i8], y[i8 + 1], y[ns]
            force = float(applied_force(protocol, level_N, tt, side_of=side))
            f = 0.0
            if w["stiffness_softening"]:
                f -= w["stiffness_softening"] * k * u ** 3 / (U_REF_M ** 2 + u * u)
            if w["strain_stiffening"]:
                f += w["strain_stiffening"] * k * u ** 3 / U_REF_M ** 2
            if w["quadratic_damping"]:
                f += w["quadratic_damping"] * v * abs(v)
            if w["coulomb_friction"]:
                f += w["coulomb_friction"] * np.tanh(v / COULOMB_V_EPS)
            if w["maxwell_relaxation"]:
                f += w["maxwell_relaxation"] * k * (u - z)
            if w["delayed_reflex"]:
                f += w["delayed_reflex"] * k * delayed_u(tt - REFLEX_DELAY_S)
            if w["contact_stop"]:
                f += w["contact_stop"] * k * CONTACT_SMOOTH_M * np.logaddexp(0.0, (u - CONTACT_U_M) / CONTACT_SMOOTH_M)
            dahl = 0.0
            if w["dahl_friction"]:   # the state moves only where it is planted: the null stays bit for bit
                zd = y[ns + 1]
                f += w["dahl_friction"] * zd
                dahl = (v / DAHL_X_M) * (1.0 - zd * np.sign(v))
            return list(structure.rhs(y, force, f)) + [(u - z) / MAXWELL_TAU_S, dahl]
        return rhs

    grid = np.arange(0.0, protocol.duration_s, SEGMENT_S)
    breaks = np.unique(np.round(np.concatenate([grid, protocol.corners(), [protocol.duration_s]]), 12))
    y = np.zeros(ns + 2)
    out = np.empty(t.size)
    for a, b in zip(breaks[:-1], breaks[1:]):
        sol = solve_ivp(rhs_factory(0.5 * (a + b)), (a, b), y, method="RK45", rtol=rtol,
                        atol=atol, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"integration failed at {a:.3f} s: {sol.message}")
        past.append((a, b, sol.sol))
        inside = (t >= a) & ((t < b) | (b == breaks[-1]))
        if inside.any():
            out[inside] = sol.sol(t[inside])[i8]
        y = sol.y[:, -1]
    return out


def simulate(structure, effect: str | None, strength: float, protocol: Protocol) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_s, applied force (levels, n) N, T8 displacement (levels, n) m), noise-free."""
    t = protocol.times()
    forces = np.stack([applied_force(protocol, lv, t) for lv in protocol.force_levels_N])
    disp = np.stack([simulate_trial(structure, effect, strength, protocol, lv)
                     for lv in protocol.force_levels_N])
    return t, forces, disp


def make_case(structure: str, effect: str | None = None, strength: float = 0.0,
              noise_scale: float = 1.0, seed: int = 0, protocol: Protocol = Protocol(),
              subject: str = "P2") -> tuple[pd.DataFrame, dict]:
    """(measurement table, truth dict) of one foreign case."""
    st = STRUCTURES[structure]
    t, forces, disp = simulate(st, effect, strength, protocol)
    rng = np.random.default_rng(seed)
    frames = []
    for k, level in enumerate(protocol.force_levels_N):
        f_meas = forces[k] + rng.normal(0.0, LOAD_CELL_SD_N * noise_scale, t.size)
        d_meas = disp[k] * 1e3 + rng.normal(0.0, LASER_SD_MM * noise_scale, t.size)
        frames.append(pd.DataFrame({
            "subject": subject, "trial": f"F{level:g}", **P2_ANTHROPOMETRY,
            "force_max_N": level, "t_s": t, "force_N": f_meas, "displacement_mm": d_meas,
        }))
    truth = {
        "generator": "tests/foreign/human_truth.py", "structure": structure,
        "structure_parameters": asdict(st), "effect": effect, "strength": float(strength),
        "strength_units": None if effect is None else STRENGTH_UNITS[effect],
        "in_library": None if effect is None else effect in LIBRARY_EFFECTS,
        "noise": {"laser_mm": LASER_SD_MM * noise_scale, "load_cell_N": LOAD_CELL_SD_N * noise_scale},
        "noise_scale": noise_scale, "seed": seed,
        "protocol": {**asdict(protocol), "release_s": protocol.release},
        "constants": {"u_ref_m": U_REF_M, "coulomb_v_eps_m_per_s": COULOMB_V_EPS,
                      "maxwell_tau_s": MAXWELL_TAU_S, "reflex_delay_s": REFLEX_DELAY_S,
                      "contact_u_m": CONTACT_U_M, "contact_smooth_m": CONTACT_SMOOTH_M,
                      "dahl_presliding_m": DAHL_X_M},
        "peak_compliance_mm_per_N": [float(np.abs(disp[k]).max() * 1e3 / lv)
                                     for k, lv in enumerate(protocol.force_levels_N)],
    }
    return pd.concat(frames, ignore_index=True), truth


def truth_path(measurements: Path) -> Path:
    return measurements.with_name(measurements.stem + ".truth.json")


def write_case(out: str | Path, structure: str, effect: str | None = None, strength: float = 0.0,
               noise_scale: float = 1.0, seed: int = 0, protocol: Protocol = Protocol()) -> tuple[Path, Path]:
    """Write the measurement CSV and its truth beside it; (measurement path, truth path)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    frame, truth = make_case(structure, effect, strength, noise_scale, seed, protocol)
    frame.to_csv(out, index=False)
    tp = truth_path(out)
    tp.write_text(json.dumps(truth, indent=2), encoding="utf-8")
    return out, tp


if __name__ == "__main__":   # python tests/foreign/human_truth.py STRUCTURE [EFFECT STRENGTH] OUT.csv
    import sys

    args = sys.argv[1:]
    if len(args) == 2:
        print(*write_case(args[1], args[0]))
    elif len(args) == 4:
        print(*write_case(args[3], args[0], args[1], float(args[2])))
    else:
        raise SystemExit("usage: human_truth.py STRUCTURE [EFFECT STRENGTH] OUT.csv")
