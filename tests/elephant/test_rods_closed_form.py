"""Rod physics against closed forms: a hanging rod (stretch, axial and pendulum frequencies)
and a two-bar truss (bar force, apex deflection, vertical and horizontal frequencies)."""

import math

import numpy as np
import pytest

from trunklab.datagen.elephant.rods import RodSystem, internal_forces
from trunklab.datagen.elephant.statics import natural_frequencies_hz, static_equilibrium

G = 9.81


def hanging_rod(k=500.0, rest=0.8, mass=2.0):
    return RodSystem(rods=np.array([[0, 1]]), stiffness_N_m=np.array([k]),
                     rest_length_m=np.array([rest]), damping_N_s_m=np.zeros(1),
                     node_mass_kg=np.array([1.0, mass]), fixed=np.array([True, False]),
                     gravity_m_s2=np.array([0.0, 0.0, -G]))


def test_hanging_rod_stretch_and_frequencies():
    k, rest, mass = 500.0, 0.8, 2.0
    system = hanging_rod(k, rest, mass)
    x = static_equilibrium(system, rest_positions_m=np.array([[0, 0, 0], [0, 0, -rest]], float))
    length = rest + mass * G / k  # Hooke: the rod carries the weight
    assert x[1, 2] == pytest.approx(-length, rel=1e-10)
    freqs, _ = natural_frequencies_hz(system, x)
    pendulum = math.sqrt(G / length) / (2 * math.pi)  # geometric stiffness T / l, T = m g
    axial = math.sqrt(k / mass) / (2 * math.pi)
    assert freqs == pytest.approx([pendulum, pendulum, axial], rel=1e-9)


def test_active_tension_shortens_rod_by_hooke():
    k, rest, mass, active = 500.0, 0.8, 2.0, 7.5
    system = hanging_rod(k, rest, mass)
    x = static_equilibrium(system, np.array([active]),
                           rest_positions_m=np.array([[0, 0, 0], [0, 0, -rest]], float))
    # k (l - L0) + T_active = m g
    assert -x[1, 2] == pytest.approx(rest + (mass * G - active) / k, rel=1e-10)


@pytest.mark.parametrize("half_angle_deg", [30.0, 50.0])
def test_two_bar_truss(half_angle_deg):
    theta = math.radians(half_angle_deg)
    bar, ea, mass, load = 1.0, 2.0e5, 3.0, 5.0  # small load: linear regime
    half_span, height = bar * math.sin(theta), bar * math.cos(theta)
    rest = np.array([[-half_span, 0, 0], [half_span, 0, 0], [0, 0, -height]])
    system = RodSystem(rods=np.array([[0, 2], [1, 2]]), stiffness_N_m=np.full(2, ea / bar),
                       rest_length_m=np.full(2, bar), damping_N_s_m=np.zeros(2),
                       node_mass_kg=np.array([1.0, 1.0, mass]), fixed=np.array([True, True, False]),
                       gravity_m_s2=np.array([0.0, 0.0, -load / mass]))
    x = static_equilibrium(system, rest_positions_m=rest)
    deflection = load * bar / (2 * ea * math.cos(theta) ** 2)
    assert -(x[2, 2] + height) == pytest.approx(deflection, rel=2e-3)
    _, tension = internal_forces(system, x, None, None)
    assert tension == pytest.approx(np.full(2, load / (2 * math.cos(theta))), rel=2e-3)
    freqs, _ = natural_frequencies_hz(system, x)
    k_vertical = 2 * ea / bar * math.cos(theta) ** 2
    k_horizontal = 2 * ea / bar * math.sin(theta) ** 2
    expected = sorted([math.sqrt(k_vertical / mass), math.sqrt(k_horizontal / mass)])
    # The out-of-plane direction has only geometric stiffness (tension / length), ~0.
    assert freqs[1:] * 2 * math.pi == pytest.approx(expected, rel=2e-3)
    assert freqs[0] < 0.05 * freqs[1]
