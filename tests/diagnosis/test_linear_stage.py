"""The linear stage: a fitted modal approximation against closed forms and foreign trunks.

Independent references: the damped oscillator's closed-form step response, scipy's
``solve_ivp`` on a Duffing oscillator (a nonlinear T8 force through the approximation's
modes), and the foreign truth generators of tests/foreign (no trunklab code).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from trunklab.datagen.diagnosis.human_batch import simulate_rows
from trunklab.datagen.diagnosis.linear_approximation import ModalApproximation
from trunklab.datagen.effects.human import StrainStiffening

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "foreign"))
import human_truth as ht  # noqa: E402

M_KG, K_N_PER_M, C_N_S_PER_M = 12.0, 7000.0, 170.0
DT = 1e-3


def _one_mode(compliance_scale=1e-4):
    """The approximation's parameters of the oscillator M, K, C (residual compliance 0)."""
    wn = math.sqrt(K_N_PER_M / M_KG)
    zeta = C_N_S_PER_M / (2 * math.sqrt(K_N_PER_M * M_KG))
    structure = ModalApproximation(1, compliance_scale, DT)
    x = np.array([(1.0 / K_N_PER_M) / compliance_scale, wn / (2 * math.pi), zeta, 0.0, 0.0])
    return structure, x, wn, zeta


def test_one_mode_is_the_damped_oscillator():
    structure, x, wn, zeta = _one_mode()
    t = np.arange(0, 1.5, DT)
    force = np.where(t >= 0.1, 100.0, 0.0)
    u = simulate_rows([structure.rows(x)], [()], force[None], DT)[0, 0]
    wd = wn * math.sqrt(1 - zeta**2)
    tau = np.clip(t - 0.1, 0, None)
    exact = np.where(t >= 0.1, 100.0 / K_N_PER_M * (1 - np.exp(-zeta * wn * tau) * (
        np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))), 0.0)
    # Trapezoidal rule: second order; one step's lag at the jump costs ~ dt * peak speed.
    assert np.max(np.abs(u - exact)) < 0.02 * np.max(exact)
    assert abs(u[-1] - exact[-1]) < 1e-3 * exact[-1]
    assert abs(1e-3 * structure.describe(x)["static_compliance_mm_per_N"] - 1 / K_N_PER_M) < 1e-12


def test_a_nonlinear_force_through_the_approximation_is_the_duffing_oscillator():
    structure, x, _, _ = _one_mode()
    t = np.arange(0, 1.0, DT)
    force = 120.0 * np.clip((t - 0.05) / 0.03, 0, 1)
    strength = 0.5
    u = simulate_rows([structure.rows(x)], [((StrainStiffening, strength),)], force[None], DT)[0, 0]
    u_ref = StrainStiffening.reference_displacement_m

    def rhs(tt, y):
        f = 120.0 * min(max((tt - 0.05) / 0.03, 0.0), 1.0)
        cubic = strength * K_N_PER_M * y[0] ** 3 / u_ref**2
        return [y[1], (f - C_N_S_PER_M * y[1] - K_N_PER_M * y[0] - cubic) / M_KG]

    ref = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-9, atol=1e-12, max_step=DT).y[0]
    assert np.max(np.abs(u - ref)) < 5e-3 * np.max(np.abs(ref))
    linear = simulate_rows([structure.rows(x)], [()], force[None], DT)[0, 0]
    assert np.max(np.abs(linear - ref)) > 10 * np.max(np.abs(u - ref))  # the cubic term shows


def test_a_negative_residue_mode_is_read_out_with_its_sign():
    structure = ModalApproximation(2, 1e-4, DT)
    x = np.array([1.0, 3.0, 0.3, 0.0, -0.2, 20.0, 0.2, 0.0, 0.1])
    row = structure.rows(x)
    assert row.output[1] < 0 and np.all(row.phi == 1.0)
    t = np.arange(0, 3.0, DT)
    u = simulate_rows([row], [()], np.ones((1, t.size)), DT)[0, 0]
    assert abs(u[-1] - 1e-4 * (1.0 - 0.2 + 0.1)) < 1e-4 * 1e-3  # static: the compliances' sum


def _adapter(tmp_path, structure, effect=None, strength=0.0):
    from trunklab.datagen.diagnosis.run import load_human_measurements

    protocol = ht.Protocol(force_levels_N=(60.0, 100.0, 140.0), duration_s=1.2, sample_rate_hz=500.0)
    meas, _ = ht.write_case(tmp_path / f"{structure}.csv", structure, effect, strength, 1.0, 11, protocol)
    return load_human_measurements(meas)[0]


def test_the_linear_stage_fits_a_foreign_two_mass_trunk_to_the_noise(tmp_path):
    from trunklab.datagen.diagnosis.linear_stage import linear_stage

    _, adapter, stage = linear_stage(_adapter(tmp_path, "two_dof"))
    fe, chosen = stage["tried"][0], next(t for t in stage["tried"] if t["name"] == stage["chosen"])
    assert stage["replaces_fe"] and adapter.structure.name == "linear_approximation"
    assert fe["chi2_per_dof"] > 20
    assert chosen["chi2_per_dof"] < 1.5 and chosen["heldout_chi2_per_dof"] < 1.5
    assert stage["superposition"]["linear"]


def test_superposition_fails_where_the_trunk_stiffens(tmp_path):
    from trunklab.datagen.diagnosis.linear_stage import superposition

    stiff = superposition(_adapter(tmp_path, "sdof", "strain_stiffening", 0.25))
    assert not stiff["linear"] and stiff["chi2_per_dof"] > 5
    # Stiffening: the largest push moves least per newton.
    spread = stiff["relative_spread_by_level"]
    assert spread[-1] > 0 and spread[0] > 0
