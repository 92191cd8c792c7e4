"""Lab files through a map into our schema: units, scales, offsets, time base, onset, gaps, rings.

Every expectation is computed here from the signals the test wrote (closed forms, numpy), not
from the converter: a calibrated volt channel must come out in newtons, a laser's distance in
metres as T8's displacement in millimetres, a 2 kHz channel on a 500 Hz time base without the
700 Hz tone that would alias, the record started 0.1 s before the push's 5% crossing, and
rings of markers as their centres within the marker noise.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lab_writers as lw  # noqa: E402

from trunklab.datagen.errors import InputError  # noqa: E402
from trunklab.datagen.measurements.lab import convert_lab_file  # noqa: E402
from trunklab.datagen.measurements.lab.mapping import mapping_from_dict  # noqa: E402
from trunklab.datagen.measurements.lab.signals import resample  # noqa: E402

SUBJECT = {"name": "S1", "age_y": 30.0, "mass_kg": 70.0, "height_cm": 175.0}
ONSET_S, RISE_S, LEVEL_N, COMPLIANCE_M_PER_N = 0.337, 0.03, 80.0, 2e-4
NEWTON_PER_VOLT, LASER_STANDOFF_M = 40.0, 0.25


def _quintic(x):
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x * x)


def _push(t):
    return LEVEL_N * _quintic((t - ONSET_S) / RISE_S)


def _human_map(**time_base):
    return mapping_from_dict({
        "model": "human", "subject": SUBJECT,
        "force": {"channel": "Load", "unit": "N", "scale": NEWTON_PER_VOLT, "offset": "baseline"},
        "displacement": {"channel": "Laser", "unit": "m", "offset": "baseline"},
        "time_base": time_base, "trials": [{"name": "F80", "force_max_N": LEVEL_N}],
    })


def _human_c3d(tmp_path, rate=2000.0, duration=1.2, tone_N=0.0, laser_gap=None):
    t = np.arange(int(duration * rate)) / rate
    force = _push(t) + tone_N * np.sin(2 * np.pi * 700.0 * t)
    distance = LASER_STANDOFF_M + COMPLIANCE_M_PER_N * _push(t)  # a laser reads distance
    if laser_gap is not None:
        distance[laser_gap] = np.nan
    volts = force / NEWTON_PER_VOLT + 0.02  # an amplifier offset the baseline removes
    return lw.write_c3d(tmp_path / "p.c3d", {"Load": (volts, "V"), "Laser": (distance, "m")},
                        analog_rate=rate, point_rate=rate / 10), t


def test_calibrated_volts_and_a_laser_distance_become_newtons_and_t8_millimetres(tmp_path):
    path, _ = _human_c3d(tmp_path, tone_N=5.0)
    out = convert_lab_file(path, _human_map(sample_rate_hz=500.0, pre_onset_s=0.1, duration_s=0.6))
    frame = out.frame
    assert list(frame["trial"].unique()) == ["F80"] and len(frame) == 300
    np.testing.assert_allclose(np.diff(frame["t_s"]), 1 / 500.0)
    crossing = ONSET_S + RISE_S * brentq(lambda x: _quintic(x) - 0.05, 0, 1)
    t_file = crossing - 0.1 + frame["t_s"].to_numpy()  # the record starts 0.1 s before onset
    true_force = _push(t_file)
    # The 700 Hz tone (5 N) would alias to 200 Hz at 500 Hz; the anti-alias filter removes it.
    residual = frame["force_N"].to_numpy() - true_force
    assert np.sqrt(np.mean(residual**2)) < 0.02 * 5.0
    naive = (_push(t_file) + 5.0 * np.sin(2 * np.pi * 700.0 * t_file)) - true_force
    assert np.sqrt(np.mean(naive**2)) > 3.0  # what plain sampling would have kept
    np.testing.assert_allclose(frame["displacement_mm"], 1e3 * COMPLIANCE_M_PER_N * true_force,
                               atol=2e-3 * 1e3 * COMPLIANCE_M_PER_N * LEVEL_N)
    assert frame["force_max_N"].eq(LEVEL_N).all() and frame["subject"].eq("S1").all()
    assert out.loaded.trials[0].displacement_m.max() == pytest.approx(COMPLIANCE_M_PER_N * LEVEL_N, rel=2e-3)


def test_onset_is_the_five_percent_crossing_to_a_fraction_of_a_sample(tmp_path):
    from trunklab.datagen.measurements.lab.signals import step_onset

    t = np.arange(2400) / 2000.0
    onset, baseline, step = step_onset(t, _push(t) + 3.0)
    crossing = ONSET_S + RISE_S * brentq(lambda x: _quintic(x) - 0.05, 0, 1)
    assert onset == pytest.approx(crossing, abs=0.05 / 2000.0)
    assert baseline == pytest.approx(3.0) and step == pytest.approx(LEVEL_N)


def test_the_channels_own_samples_are_kept_exactly_when_the_rates_agree():
    values = np.random.default_rng(0).normal(size=100)
    grid = 0.01 + np.arange(50) / 1000.0
    np.testing.assert_array_equal(resample(values, 1000.0, 0.0, grid), values[10:60])


def test_a_short_gap_is_filled_and_said_a_long_one_is_an_error(tmp_path):
    path, _ = _human_c3d(tmp_path, laser_gap=slice(1000, 1010))  # 5 ms at 2 kHz
    out = convert_lab_file(path, _human_map(max_gap_s=0.01, pre_onset_s=0.1))
    assert any("5 ms gap" in w and "filled" in w for w in out.warnings)
    path, _ = _human_c3d(tmp_path, laser_gap=slice(1000, 1200))  # 100 ms
    with pytest.raises(InputError, match="100 ms gap"):
        convert_lab_file(path, _human_map(max_gap_s=0.01, pre_onset_s=0.1))


def test_suspicious_channels_are_reported(tmp_path):
    t = np.arange(2400) / 2000.0
    noise = np.random.default_rng(5).normal(0.0, 0.3, t.size)
    force = np.minimum(_push(t) + noise, 60.0)  # the amplifier saturates at 60 N
    distance = LASER_STANDOFF_M - COMPLIANCE_M_PER_N * _push(t)  # laser behind the subject
    path = lw.write_c3d(tmp_path / "s.c3d", {"Load": (force / NEWTON_PER_VOLT, "V"), "Laser": (distance, "m")},
                        analog_rate=2000.0, point_rate=200.0)
    warnings = " | ".join(convert_lab_file(path, _human_map()).warnings)
    assert "force channel 'Load' sits at its extreme" in warnings and "against the push" in warnings
    assert "displacement channel 'Laser' sits" not in warnings  # noiseless: not called clipped


# ---------------------------------------------------------------- elephant rings
def _backbone(n_t, rate):
    """A bending trunk hanging from the origin along -z: 10 section centres, metres."""
    t = np.arange(n_t) / rate
    s = np.linspace(0.0, 1.8, 10)
    bend = 0.6 * np.sin(2 * np.pi * 0.7 * t)[:, None] * (s / 1.8) ** 2
    x = 0.3 * bend
    z = -s[None, :] * np.cos(0.3 * bend)
    return np.stack([x, 0.05 * bend, z], axis=-1)  # (n_t, 10, 3)


def _elephant_map(files, **markers):
    return mapping_from_dict({
        "model": "elephant", "markers": markers,
        "sections": {str(s): [f"S{s:02d}_{k}" for k in range(8)] for s in range(1, 11)},
        "trials": [{"name": name, "movement_class": "B", "file": file} for name, file in files],
    })


def _lab_markers(ring):
    """Lab axes y up, z towards the viewer, millimetres, origin in the lab's corner."""
    lab = np.stack([ring[..., 0], ring[..., 2], -ring[..., 1]], axis=-1) * 1e3 + np.array([1000.0, 2000.0, 500.0])
    return {f"S{s + 1:02d}_{k}": lab[:, s, k] for s in range(10) for k in range(ring.shape[2])}


def test_rings_in_lab_axes_and_millimetres_become_section_centres(tmp_path):
    truth = _backbone(60, 200.0)
    markers = _lab_markers(lw.marker_rings(truth))
    lw.write_trc(tmp_path / "r.trc", markers, 200.0, unit="mm", dropped=(17,))
    out = convert_lab_file(tmp_path / "r.trc", _elephant_map([("R1", "r.trc")], axes=["x", "-z", "y"],
                                                             origin=[1000.0, 2000.0, 500.0]))
    said = " | ".join(out.warnings)
    assert "1 frame(s) missing from the frame numbers" in said and "S01_0: 5 ms gap at 0.085 s, filled" in said
    frame = out.frame
    assert len(frame) == 30 * 10 and frame["movement_class"].eq("B").all()
    got = np.stack([frame[a].to_numpy().reshape(30, 10) for a in ("x_m", "y_m", "z_m")], axis=-1)
    # 200 Hz markers to the rod model's 100 Hz: every other frame, the motion below 1 Hz kept.
    np.testing.assert_allclose(got, truth[::2], atol=2e-5)
    assert np.max(out.fits[0].residual_m) < 1e-6


def test_ring_gaps_short_filled_long_tolerated_with_five_left_else_an_error(tmp_path):
    truth = _backbone(40, 100.0)
    rng = np.random.default_rng(3)
    markers = _lab_markers(lw.marker_rings(truth, noise_m=5e-4, rng=rng))
    markers["S03_1"][10:13] = np.nan        # 30 ms: filled
    markers["S05_2"][5:30] = np.nan         # 250 ms: left open, the ring keeps 7 markers
    lw.write_c3d(tmp_path / "g.c3d", markers=markers, point_rate=100.0, point_unit="mm")
    lab_map = _elephant_map([("G", "g.c3d")], axes=["x", "-z", "y"], origin=[1000.0, 2000.0, 500.0],
                            max_gap_s=0.05)
    out = convert_lab_file(tmp_path / "g.c3d", lab_map)
    said = " | ".join(out.warnings)
    assert "S03_1: 30 ms gap" in said and "filled" in said and "S05_2: 250 ms gap" in said
    got = np.stack([out.frame[a].to_numpy().reshape(40, 10) for a in ("x_m", "y_m", "z_m")], axis=-1)
    error = np.linalg.norm(got - truth, axis=-1)
    assert np.sqrt(np.mean(error**2)) < 1e-3  # 0.5 mm marker noise, 8 markers a ring
    for k in (0, 1, 3):
        markers[f"S05_{k}"][5:30] = np.nan  # now four of eight are lost together
    lw.write_c3d(tmp_path / "g.c3d", markers=markers, point_rate=100.0, point_unit="mm")
    with pytest.raises(InputError, match="section 5 keeps 4 of 8 markers at 0.050 s"):
        convert_lab_file(tmp_path / "g.c3d", lab_map)


def test_ready_made_centres_and_a_base_origin(tmp_path):
    truth = _backbone(30, 100.0) + np.array([0.4, -0.2, 1.5])
    centres = {f"C{s + 1}": truth[:, s] * 1e3 for s in range(10)}
    import scipy.io

    scipy.io.savemat(tmp_path / "c.mat", {"t": np.arange(30) / 100.0, **centres})
    lab_map = mapping_from_dict({"model": "elephant", "file": {"time": "t", "marker_unit": "mm"},
                                 "markers": {"origin": "base"},
                                 "centres": {str(s): f"C{s}" for s in range(1, 11)},
                                 "trials": [{"name": "M1", "movement_class": "BE"}]})
    frame = convert_lab_file(tmp_path / "c.mat", lab_map).frame
    got = np.stack([frame[a].to_numpy().reshape(30, 10) for a in ("x_m", "y_m", "z_m")], axis=-1)
    np.testing.assert_allclose(got, truth - truth[:, 0].mean(axis=0), atol=1e-12)
    assert pd.unique(frame["movement_class"]).tolist() == ["BE"]
