"""A best linear approximation of the T8 receptance: a few fitted modes and a residual compliance.

Contract: :class:`ModalApproximation(n_modes, compliance_scale_m_per_N, dt_s)` is a baseline
structure for :class:`~trunklab.datagen.diagnosis.human_model.HumanDiagnosisModel` (the
``names``, bounds and finite-difference steps of its parameters, and ``rows(x)``, the modes
one parameter vector stands for). Force at T8 to T8 displacement is

    H(s) = sum_i (c_i w_i^2 + a_i w_i s) / (s^2 + 2 z_i w_i s + w_i^2) + r

with ``c_i`` the static compliance of mode i (m/N), ``w_i = 2 pi f_i``, ``z_i`` its damping
ratio, ``a_i`` its rate compliance (m/N; nonzero where damping is not proportional and the
mode's residue is complex) and ``r`` a residual compliance that answers at once. Why this form: it is what any
linear, lightly coupled mechanical trunk looks like from one point (a sum of modes), so a
trunk that is not our FE (one mass, two masses in series, a trunk behind a pad) is fitted by
one to three modes; and it is simulated by the same modal Newmark as the FE model, nonlinear
T8 effects included, so every candidate effect is judged against it exactly as against the
FE. The first mode's compliance is positive; the others may be negative (a force applied
through a pad or a pusher head reaches T8 filtered, which reads as a negative residue).

Parameters are relative to ``compliance_scale_m_per_N`` (the measured static compliance),
so that every parameter is of order one for the fit.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.diagnosis.human_batch import ModalRow

MAX_FREQUENCY_HZ = 200.0  # the trunk's modes that a 2 s step test shows lie far below
DAMPING_RANGE = (0.005, 3.0)  # overdamped modes too: a slow, creeping share of the response


class ModalApproximation:
    """``n_modes`` fitted modes plus a residual compliance (module docstring)."""

    name = "linear_approximation"

    def __init__(self, n_modes: int, compliance_scale_m_per_N: float, dt_s: float):
        if n_modes < 1:
            raise ValueError("a linear approximation needs at least one mode")
        self.n_modes = int(n_modes)
        self.scale = float(compliance_scale_m_per_N)
        f_max = min(MAX_FREQUENCY_HZ, 0.2 / dt_s)
        names, lower, upper, step = [], [], [], []
        for i in range(1, self.n_modes + 1):
            names += [f"mode{i}_compliance", f"mode{i}_frequency_hz", f"mode{i}_damping_ratio",
                      f"mode{i}_rate_compliance"]
            lower += [0.02 if i == 1 else -2.0, 0.1, DAMPING_RANGE[0], -2.0]
            upper += [20.0 if i == 1 else 2.0, f_max, DAMPING_RANGE[1], 2.0]
            step += [1e-3, 1e-3, 1e-4, 1e-3]
        names.append("residual_compliance")
        lower.append(0.0)
        upper.append(2.0)
        step.append(1e-4)
        self.names = tuple(names)
        self.lower, self.upper, self.step = np.array(lower), np.array(upper), np.array(step)

    def label(self) -> str:
        return f"{self.n_modes}-mode linear approximation"

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """(compliances m/N, frequencies Hz, damping ratios, rate compliances m/N, residual
        compliance m/N)."""
        x = np.asarray(x, float)
        modes = x[: 4 * self.n_modes].reshape(self.n_modes, 4)
        return (modes[:, 0] * self.scale, modes[:, 1], modes[:, 2], modes[:, 3] * self.scale,
                float(x[-1]) * self.scale)

    def rows(self, x: np.ndarray) -> ModalRow:
        compliance, frequency, zeta, rate, residual = self.split(x)
        omega = 2.0 * np.pi * frequency
        static = float(compliance.sum() + residual)
        # A static compliance <= 0 is no trunk; the stiffness an effect scales with stays finite.
        stiffness = 1.0 / max(static, 1e-6 * self.scale)
        return ModalRow(omega, zeta, np.ones(self.n_modes), stiffness, residual,
                        output=compliance * omega**2, output_rate=rate * omega)

    def describe(self, x: np.ndarray) -> dict:
        """The fitted modes in physical units, for the report."""
        compliance, frequency, zeta, rate, residual = self.split(x)
        return {"modes": [{"frequency_hz": float(f), "damping_ratio": float(z),
                           "static_compliance_mm_per_N": float(1e3 * c),
                           "rate_compliance_mm_per_N": float(1e3 * a)}
                          for c, f, z, a in zip(compliance, frequency, zeta, rate)],
                "residual_compliance_mm_per_N": 1e3 * residual,
                "static_compliance_mm_per_N": 1e3 * float(compliance.sum() + residual)}

    def extended(self, x: np.ndarray, frequency_hz: float, compliance: float,
                 damping_ratio: float = 0.3) -> np.ndarray:
        """``x`` of this approximation as the start of one with a mode more."""
        x = np.asarray(x, float)
        return np.concatenate([x[:-1], [compliance, frequency_hz, damping_ratio, 0.0], x[-1:]])
