"""The linear elements (relaxation, reflex) of the compiled Newmark against a foreign simulator.

Reference: tests/foreign/human_truth.py (scipy ``solve_ivp``, no trunklab code) on its
one-mass trunk with a Maxwell branch (spring s k, dashpot s k tau, tau 0.2 s) or a delayed
restoring force g k u(t - 60 ms); here the same trunk is a one-mode approximation and the
element a compiled term.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from trunklab.datagen.diagnosis.human_batch import simulate_rows
from trunklab.datagen.diagnosis.linear_approximation import ModalApproximation
from trunklab.datagen.diagnosis.linear_elements import WithLinearElement

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "foreign"))
import human_truth as ht  # noqa: E402

PROTOCOL = ht.Protocol(force_levels_N=(100.0,), duration_s=1.6, sample_rate_hz=2000.0)


def _sdof_structure(dt):
    st = ht.STRUCTURES["sdof"]
    wn = math.sqrt(st.k_N_per_m / st.m_kg)
    zeta = st.c_N_s_per_m / (2 * math.sqrt(st.k_N_per_m * st.m_kg))
    scale = 1.0 / st.k_N_per_m
    return ModalApproximation(1, scale, dt), np.array([1.0, wn / (2 * math.pi), zeta, 0.0, 0.0])


@pytest.mark.parametrize("element, truth, strength, parameter", [
    ("viscoelastic_relaxation", "maxwell_relaxation", 0.5, ht.MAXWELL_TAU_S),
    ("reflex_feedback", "delayed_reflex", 0.25, ht.REFLEX_DELAY_S),
])
def test_element_matches_the_foreign_simulator(element, truth, strength, parameter):
    t, forces, disp = ht.simulate(ht.STRUCTURES["sdof"], truth, strength, PROTOCOL)
    dt = t[1] - t[0]
    base, x = _sdof_structure(dt)
    structure = WithLinearElement(base, element)
    x_el = structure.start(x, strength, parameter)
    u = simulate_rows([structure.rows(x_el)], [structure.terms(x_el)], forces, dt)[0, 0]
    plain = simulate_rows([base.rows(x)], [()], forces, dt)[0, 0]
    peak = np.abs(disp[0]).max()
    assert np.max(np.abs(u - disp[0])) < 5e-3 * peak
    assert np.max(np.abs(plain - disp[0])) > 10 * np.max(np.abs(u - disp[0]))  # the element shows


def test_strength_zero_is_the_base_and_the_latency_is_smooth():
    dt = 1e-3
    base, x = _sdof_structure(dt)
    structure = WithLinearElement(base, "reflex_feedback")
    force = 100.0 * np.clip((np.arange(800) * dt - 0.05) / 0.03, 0, 1)[None]
    rows = lambda xs: simulate_rows([structure.rows(v) for v in xs], [structure.terms(v) for v in xs],  # noqa: E731
                                    force, dt)[:, 0]
    zero, plain = rows([structure.start(x, 0.0, 0.06)])[0], simulate_rows([base.rows(x)], [()], force, dt)[0, 0]
    np.testing.assert_array_equal(zero, plain)
    # Between samples the response moves with the latency (interpolated delay line).
    a, b, c = rows([structure.start(x, 0.3, d) for d in (0.0600, 0.0604, 0.0608)])
    first, second = b - a, c - b
    assert np.abs(first).max() > 0
    assert np.linalg.norm(second - first) < 0.05 * np.linalg.norm(first)
