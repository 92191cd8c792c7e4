"""The foreign truth generators against closed forms, and one diagnosis on a foreign file.

The generators (tests/foreign/human_truth.py) never import trunklab; these tests check them
with numpy/scipy closed forms only, except the last one, which runs the diagnosis.
"""

from __future__ import annotations

import ast
import builtins
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import human_truth as ht  # noqa: E402

SHORT = ht.Protocol(force_levels_N=(60.0, 140.0), duration_s=0.6, sample_rate_hz=500.0,
                    onset_s=0.1, rise_s=0.028)
STEP = ht.Protocol(force_levels_N=(100.0,), duration_s=1.5, sample_rate_hz=500.0,
                   onset_s=0.1, rise_s=0.0, release_s=0.9)
TINY = ht.Protocol(force_levels_N=(140.0,), duration_s=0.4, sample_rate_hz=500.0, onset_s=0.05,
                   rise_s=0.028, release_s=0.22)
HOLD = ht.Protocol(force_levels_N=(120.0,), duration_s=4.0, sample_rate_hz=200.0,
                   onset_s=0.1, rise_s=0.028, release_s=10.0)


def _sdof_step(t, m, k, c, t0):
    """Unit-force step response of m u'' + c u' + k u = H(t - t0)."""
    wn = math.sqrt(k / m)
    z = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - z * z)
    tau = np.clip(t - t0, 0.0, None)
    h = (1 - np.exp(-z * wn * tau) * (np.cos(wd * tau) + z / math.sqrt(1 - z * z) * np.sin(wd * tau))) / k
    return np.where(t >= t0, h, 0.0)


def test_sdof_null_is_the_damped_oscillators_step_response():
    st = ht.STRUCTURES["sdof"]
    t, _, disp = ht.simulate(st, None, 0.0, STEP)
    F = STEP.force_levels_N[0]
    exact = F * (_sdof_step(t, st.m_kg, st.k_N_per_m, st.c_N_s_per_m, STEP.onset_s)
                 - _sdof_step(t, st.m_kg, st.k_N_per_m, st.c_N_s_per_m, STEP.release))
    assert np.max(np.abs(disp[0] - exact)) < 1e-6 * np.max(np.abs(exact))


def test_sdof_matches_p2_of_table_2():
    st = ht.STRUCTURES["sdof"]
    wn = math.sqrt(st.k_N_per_m / st.m_kg)
    z = st.c_N_s_per_m / (2 * math.sqrt(st.k_N_per_m * st.m_kg))
    assert abs(wn * math.sqrt(1 - z * z) / (2 * math.pi) - 3.5) < 0.01
    assert abs(z - 0.3) < 0.002
    _, truth = ht.make_case("sdof", protocol=ht.Protocol(force_levels_N=(100.0,), duration_s=1.2,
                                                          sample_rate_hz=1000.0))
    assert abs(truth["peak_compliance_mm_per_N"][0] - 0.2) < 0.002


@pytest.mark.parametrize("structure", ["two_dof", "pad"])
def test_linear_structures_match_the_matrix_exponential(structure):
    st = ht.STRUCTURES[structure]
    t, _, disp = ht.simulate(st, None, 0.0, STEP)
    A, B = st.linear_matrices()
    # Exact discretisation for a force that is constant between samples (the steps fall on
    # samples): x_{k+1} = Phi x_k + A^-1 (Phi - I) B F_k, Phi = e^{A h}.
    h = 1.0 / STEP.sample_rate_hz
    phi = expm(A * h)
    gamma = np.linalg.solve(A, (phi - np.eye(len(B))) @ B)
    force = STEP.force_levels_N[0] * ((t >= STEP.onset_s - 1e-9) & (t < STEP.release - 1e-9))
    x = np.zeros(len(B))
    exact = np.empty(t.size)
    for k in range(t.size):
        exact[k] = x[st.t8]
        x = phi @ x + gamma * force[k]
    assert np.max(np.abs(disp[0] - exact)) < 1e-6 * np.max(np.abs(exact))


def test_two_dof_modes_are_as_documented():
    A, _ = ht.STRUCTURES["two_dof"].linear_matrices()
    ev = np.linalg.eigvals(A)
    ev = sorted(ev[ev.imag > 0], key=abs)
    f = [abs(e.imag) / (2 * math.pi) for e in ev]
    z = [-e.real / abs(e) for e in ev]
    assert abs(f[0] - 3.5) < 0.01 and abs(z[0] - 0.3) < 0.005
    assert abs(f[1] - 9.0) < 0.05 and abs(z[1] - 0.36) < 0.01


_NULLS: dict = {}


@pytest.mark.parametrize("effect", list(ht.EFFECTS))
def test_strength_zero_reproduces_the_null_file_exactly(effect):
    for structure in ht.STRUCTURES:
        if structure not in _NULLS:
            _NULLS[structure] = ht.make_case(structure, None, 0.0, seed=3, protocol=TINY)[0]
        null = _NULLS[structure]
        zero, _ = ht.make_case(structure, effect, 0.0, seed=3, protocol=TINY)
        assert null.equals(zero), (structure, effect)
    # and the planted strength does change the record (by more than 0.05 mm somewhere)
    planted, _ = ht.make_case("sdof", effect, ht.EFFECTS[effect][1], seed=3, protocol=TINY)
    assert np.max(np.abs(_NULLS["sdof"]["displacement_mm"] - planted["displacement_mm"])) > 0.05


def test_noise_is_seeded_and_has_the_documented_size():
    a, _ = ht.make_case("sdof", None, 0.0, seed=11, protocol=TINY)
    b, _ = ht.make_case("sdof", None, 0.0, seed=11, protocol=TINY)
    c, _ = ht.make_case("sdof", None, 0.0, seed=12, protocol=TINY)
    assert a.equals(b) and not a.equals(c)
    t, forces, disp = ht.simulate(ht.STRUCTURES["sdof"], None, 0.0, TINY)
    dn = a["displacement_mm"].to_numpy() - disp.ravel() * 1e3
    fn = a["force_N"].to_numpy() - forces.ravel()
    assert abs(dn.std() - ht.LASER_SD_MM) < 0.15 * ht.LASER_SD_MM
    assert abs(fn.std() - ht.LOAD_CELL_SD_N) < 0.15 * ht.LOAD_CELL_SD_N
    assert list(a.columns) == ["subject", "trial", "age_y", "mass_kg", "height_cm", "force_max_N",
                               "t_s", "force_N", "displacement_mm"]


@pytest.mark.parametrize("effect, static", [
    ("stiffness_softening", lambda u, k, s: k * u - s * k * u ** 3 / (ht.U_REF_M ** 2 + u * u)),
    ("strain_stiffening", lambda u, k, s: k * u + s * k * u ** 3 / ht.U_REF_M ** 2),
    ("delayed_reflex", lambda u, k, s: (1 + s) * k * u),
    ("maxwell_relaxation", lambda u, k, s: k * u),        # the dashpot has relaxed
    ("quadratic_damping", lambda u, k, s: k * u),
    ("contact_stop", lambda u, k, s: k * u + s * k * ht.CONTACT_SMOOTH_M
     * np.logaddexp(0.0, (u - ht.CONTACT_U_M) / ht.CONTACT_SMOOTH_M)),
])
def test_static_equilibrium_after_a_long_hold(effect, static):
    st = ht.STRUCTURES["sdof"]
    s = ht.EFFECTS[effect][1]
    _, _, disp = ht.simulate(st, effect, s, HOLD)
    u = disp[0, -1]
    F = HOLD.force_levels_N[0]
    assert abs(static(u, st.k_N_per_m, s) - F) < 1e-4 * F


def test_reflex_acts_only_after_its_delay():
    st = ht.STRUCTURES["sdof"]
    t, _, null = ht.simulate(st, None, 0.0, SHORT)
    _, _, refl = ht.simulate(st, "delayed_reflex", 0.25, SHORT)
    before = t <= SHORT.onset_s + ht.REFLEX_DELAY_S
    assert np.array_equal(null[:, before], refl[:, before])
    assert np.max(np.abs(null[:, ~before] - refl[:, ~before])) > 1e-4   # > 0.1 mm later


def test_library_effects_show_their_amplitude_fingerprint():
    """Softening: more compliance at higher force; quadratic damping: less overshoot per
    newton at higher force; Coulomb: relatively less at higher force (it rises with force)."""
    def compliance(effect, s):
        _, truth = ht.make_case("sdof", effect, s, protocol=SHORT)
        return truth["peak_compliance_mm_per_N"]
    lo, hi = compliance("stiffness_softening", 0.3)
    assert hi > lo * 1.05
    lo, hi = compliance("quadratic_damping", 800.0)
    assert hi < lo * 0.97
    lo, hi = compliance("coulomb_friction", 15.0)
    assert hi > lo * 1.05
    lo, hi = compliance(None, 0.0)
    assert abs(hi - lo) < 1e-9


def test_generator_source_never_imports_trunklab():
    tree = ast.parse((HERE / "human_truth.py").read_text(encoding="utf-8"))
    names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert names and not [n for n in names if n.split(".")[0] in ("trunklab", "datagen")]


def test_generating_loads_no_trunklab_module(tmp_path):
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import human_truth as h; "
            f"h.write_case({str(tmp_path / 'm.csv')!r}, 'pad', 'delayed_reflex', 0.1, "
            "protocol=h.Protocol(force_levels_N=(60.0,), duration_s=0.3, sample_rate_hz=200.0)); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('trunklab', 'datagen')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=tmp_path)
    assert out.stdout.strip() == "[]"
    assert (tmp_path / "m.csv").is_file() and (tmp_path / "m.truth.json").is_file()


def test_diagnosis_runs_on_a_foreign_null_sdof_file(tmp_path, monkeypatch):
    """End to end: the diagnosis on one small foreign null file (3 levels, 1.2 s at 500 Hz).

    Asserted: it runs, writes report.json, never opens the truth, and the baseline chi2/dof
    is finite. Not asserted: the issue's targets (see docs/foreign_data.md)."""
    from trunklab.datagen.diagnosis.run import diagnose

    protocol = ht.Protocol(force_levels_N=(60.0, 100.0, 140.0), duration_s=1.2, sample_rate_hz=500.0)
    meas, truth = ht.write_case(tmp_path / "null.csv", "sdof", None, 0.0, 1.0, 5, protocol)
    truth.write_text("{ not json: the diagnosis must not read this", encoding="utf-8")
    opened = []
    real_open, real_io_open = builtins.open, io.open

    def spy(open_fn):
        def wrapped(file, *a, **k):
            opened.append(str(file))
            return open_fn(file, *a, **k)
        return wrapped

    monkeypatch.setattr(builtins, "open", spy(real_open))
    monkeypatch.setattr(io, "open", spy(real_io_open))
    import pyarrow.csv  # the loader's CSV reader opens files in C++, past the two above

    monkeypatch.setattr(pyarrow.csv, "read_csv", spy(pyarrow.csv.read_csv))
    report = diagnose("human", meas, tmp_path / "diag", progress=False, recording=False)
    monkeypatch.undo()
    assert str(meas) in opened                      # the spy sees the loader's opens
    assert not [p for p in opened if "truth" in Path(p).name]
    written = json.loads((tmp_path / "diag" / "report.json").read_text(encoding="utf-8"))
    assert written["missing_effect"] == report["missing_effect"]
    chi2 = written["baseline"]["chi2_per_dof"]
    assert isinstance(chi2, float) and math.isfinite(chi2)
    # Not asserted: the target chi2/dof <= 2 is not met on this file (measured 451,
    # baseline relative error 0.099, nothing reported, quadratic_damping ranked first and
    # rejected); "no effect reported" held here but is left to the scorecard to count.
