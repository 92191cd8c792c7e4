"""Discovery's library: the candidate force terms at T8 and the states some of them carry.

Contract: :func:`library(dt_s, peak_m) <library>` returns the :class:`Term` list that
:mod:`trunklab.datagen.diagnosis.discovery` regresses over. Each term is a force phi(u, v)
per unit of coefficient (positive resists forward motion), evaluated on a displacement u (m)
and velocity v (m/s) sampled every dt_s from rest. ``peak_m``, the largest forward
displacement of the model's motion, sets the scale of the terms whose shape is a displacement
(a stop's gap, a hysteresis's characteristic displacement), so that the grid covers the
motion of any trunk and force level; without it those terms are left out.

- memoryless: u, v, u^3, v|v|, tanh(v / 5 mm/s); and one-sided stops (u - g)_+, the stretch
  of a spring that engages beyond a gap g (a contact stop: a stiffening), g on a grid of
  fractions of ``peak_m``;
- memory: exponential memories of u and v (relaxation) over a grid of time constants, u
  delayed over a grid of latencies (a reflex's feedback);
- a hysteretic state: Dahl's presliding displacement z, dz = du (1 - sign(du) z / z_c),
  which follows u with slope 1 after each reversal and saturates at +-z_c (a rate-independent
  loop: friction with hysteresis, force = coefficient * z, the coefficient a presliding
  stiffness, coefficient * z_c the sliding force), z_c on a grid of fractions of ``peak_m``.
  :func:`dahl_state` integrates it exactly for motion that is monotonic between samples.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np

FRICTION_V_EPS_M_PER_S = 0.005  # the library's Coulomb regularisation (coulomb_friction)
RELAXATION_TIME_CONSTANTS_S = (0.05, 0.1, 0.2, 0.5, 1.0)
FEEDBACK_LATENCIES_S = (0.02, 0.04, 0.06, 0.08, 0.12)
# A stop anywhere in the motion's range; a gap near 0 is a one-sided spring.
STOP_GAP_FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
# From a loop that saturates almost at once (a Coulomb friction with a stiff presliding
# branch) to one that never saturates within the motion (nearly a linear spring).
HYSTERESIS_FRACTIONS = (0.01, 0.02, 0.05, 0.1, 0.2)
_EXP_RANGE = 500.0  # exp() of at most this in dahl_state's closed form, far from overflow


def _lowpass(u: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """z with dz/dt = (u - z) / tau from rest (trapezoidal rule: tau need not be >> dt)."""
    from scipy.signal import lfilter

    a, b = (2.0 * tau - dt) / (2.0 * tau + dt), dt / (2.0 * tau + dt)
    return lfilter([b, b], [1.0, -a], u)


def _delayed(u: np.ndarray, shift: int) -> np.ndarray:
    # The trunk is at rest before the record starts (the push comes after an onset).
    return np.concatenate([np.zeros(min(shift, u.size)), u[: max(u.size - shift, 0)]])


def dahl_state(u: np.ndarray, z_c: float, z0: float = 0.0) -> np.ndarray:
    """Dahl's state z(u) along the samples of u, from z0 at u = 0 before the first sample.

    Between samples the motion is taken monotonic (u linear in time), where
    dz/du = 1 - s z / z_c (s the sign of the step) has the exact solution
    z_n = s z_c + (z_{n-1} - s z_c) exp(-|du| / z_c): a recursion z_n = a_n z_{n-1} + b_n,
    linear in z because s depends on u alone. It is summed in closed form,
    z_n = e^{L_n} (z_0 + sum_{k<=n} b_k e^{-L_k}) with L_n = -sum |du| / z_c, over stretches
    short enough that e^{-L} stays finite (every term is then at most the last one: no
    cancellation)."""
    u = np.asarray(u, dtype=float)
    du = np.diff(u, prepend=0.0)
    travel = np.abs(du) / z_c
    b = np.sign(du) * z_c * -np.expm1(-travel)  # s z_c (1 - a_n), accurate for small steps
    out = np.empty_like(u)
    cum = np.cumsum(travel)
    start, z = 0, float(z0)
    while start < u.size:
        base = cum[start - 1] if start else 0.0
        stop = int(np.searchsorted(cum, base + _EXP_RANGE, side="right"))
        stop = max(stop, start + 1)
        L = -(cum[start:stop] - base)
        out[start:stop] = np.exp(L) * (z + np.cumsum(b[start:stop] * np.exp(-L)))
        z, start = float(out[stop - 1]), stop
    return out


class Term(NamedTuple):
    """One library force phi(u, v) at T8 (N per unit of coefficient, positive resists motion)."""

    name: str
    kinds: tuple[str, str]  # the kind where the coefficient is positive, where negative
    units: str  # the coefficient's
    time_constant_s: float | None
    phi: Callable[[np.ndarray, np.ndarray, float], np.ndarray]  # (u m, v m/s, dt s) -> force
    code: str | None = None  # the memoryless force in Python (u, v), for the effect file
    displacement_m: float | None = None  # a stop's gap or a hysteresis's z_c


def _mm(x_m: float) -> float:
    """A shape displacement rounded to 3 significant digits in mm (what its name says is
    what is used)."""
    return float(f"{1e3 * x_m:.3g}") * 1e-3


def library(dt_s: float, peak_m: float | None = None) -> list[Term]:
    """The candidate terms. Memories are in metres, so their coefficients are stiffnesses:
    ``relax_v(tau)`` = int exp(-(t-s)/tau) v(s) ds = u - z, the stretch of a Maxwell element's
    spring (coefficient its stiffness k_M, its dashpot k_M tau); ``relax_u(tau)`` = z, the
    displacement low-passed at tau (a stiffness that acts late); ``u(t-d)``, the displacement
    fed back after a latency d (a reflex's gain); ``(u-g)_+`` a stop's spring beyond the gap
    g; ``dahl(z_c)`` the hysteretic state. With u free, relax_u = u - relax_v."""
    def one(kind):
        return (kind, kind)

    def dissipative(kind):
        # A force along v that feeds energy in (a negative coefficient) is no damping or
        # friction: the misfit of something else, named "other".
        return (kind, "other")

    terms = [
        Term("u", one("other"), "N/m", None, lambda u, v, dt: u, "u"),
        Term("v", dissipative("viscous"), "N s/m", None, lambda u, v, dt: v, "v"),
        Term("u^3", ("stiffening", "softening"), "N/m^3", None, lambda u, v, dt: u**3, "u**3"),
        Term("v|v|", dissipative("quadratic_damping"), "N s^2/m^2", None, lambda u, v, dt: v * np.abs(v),
             "v * np.abs(v)"),
        Term("tanh(v/5 mm/s)", dissipative("dry_friction"), "N", None,
             lambda u, v, dt: np.tanh(v / FRICTION_V_EPS_M_PER_S), f"np.tanh(v / {FRICTION_V_EPS_M_PER_S!r})"),
    ]
    for tau in RELAXATION_TIME_CONSTANTS_S:
        terms.append(Term(f"relax_v({tau:g} s)", one("relaxation"), "N/m", tau,
                          lambda u, v, dt, tau=tau: u - _lowpass(u, tau, dt)))
        terms.append(Term(f"relax_u({tau:g} s)", one("relaxation"), "N/m", tau,
                          lambda u, v, dt, tau=tau: _lowpass(u, tau, dt)))
    for latency in FEEDBACK_LATENCIES_S:
        shift = max(1, int(round(latency / dt_s)))
        terms.append(Term(f"u(t-{1e3 * shift * dt_s:g} ms)", one("delayed_feedback"), "N/m",
                          shift * dt_s, lambda u, v, dt, shift=shift: _delayed(u, shift)))
    if peak_m is None or not np.isfinite(peak_m) or peak_m <= 0:
        return terms
    for gap in sorted({_mm(f * peak_m) for f in STOP_GAP_FRACTIONS}):
        terms.append(Term(f"(u-{1e3 * gap:g} mm)_+", ("stiffening", "softening"), "N/m", None,
                          lambda u, v, dt, gap=gap: np.maximum(u - gap, 0.0),
                          f"np.maximum(u - {gap!r}, 0.0)", gap))
    for z_c in sorted({_mm(f * peak_m) for f in HYSTERESIS_FRACTIONS}):
        # A loop that feeds energy in (a negative coefficient) is no friction: "other".
        terms.append(Term(f"dahl(z_c {1e3 * z_c:g} mm)", dissipative("hysteresis"), "N/m", None,
                          lambda u, v, dt, z_c=z_c: dahl_state(u, z_c), None, z_c))
    return terms
