"""Sinks degrade clearly without a viewer; the colour map is monotone and bounded."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.colors import group_colors, scalar_colors
from trunklab.datagen.viz.diagnosis import log_diagnosis
from trunklab.datagen.viz.readback import read_rrd, scalar_values
from trunklab.datagen.viz.recording import close_recording, open_recording


def test_spawn_without_display_still_writes_the_file(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    path = tmp_path / "spawned.rrd"
    stream, note = open_recording("trunklab_test", path, spawn=True)
    stream.log("x", __import__("rerun").Scalars(1.0))
    close_recording(stream)
    assert note is not None and "no viewer can start" in note and str(path) in note
    assert "/x" in read_rrd(path)


def test_unwritable_output_is_input_error(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(InputError, match="cannot write"):
        open_recording("trunklab_test", blocker / "sub" / "x.rrd")


def test_viridis_ramp_is_monotone_in_lightness_and_clipped():
    colors = scalar_colors(np.linspace(-1.0, 2.0, 31), 0.0, 1.0).astype(float)
    # Rec. 709 luma of viridis rises from dark purple to yellow
    luma = colors @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(luma) >= -1e-9)
    np.testing.assert_array_equal(colors[0], colors[10])  # below lo clips to the start
    np.testing.assert_array_equal(colors[-1], [253, 231, 37])
    assert scalar_colors(np.ones(4)).shape == (4, 3)  # a flat range does not divide by zero


def test_colour_map_matches_matplotlib_viridis():
    """The embedded ramp against the reference table it claims to follow."""
    import matplotlib

    u = np.linspace(0.0, 1.0, 1001)
    reference = np.rint(matplotlib.colormaps["viridis"](u)[:, :3] * 255)
    assert np.max(np.abs(scalar_colors(u, 0.0, 1.0).astype(float) - reference)) <= 5


def test_group_colors_are_stable_per_label():
    colors, legend = group_colors(["spine", "rib", "spine", "disc"])
    np.testing.assert_array_equal(colors[0], colors[2])
    assert list(legend) == ["spine", "rib", "disc"]
    assert len({tuple(c) for c in legend.values()}) == 3


def test_log_diagnosis_to_a_path(tmp_path):
    t = np.linspace(0.0, 1.0, 20)
    measured = np.column_stack([np.sin(t), np.cos(t)])
    path = log_diagnosis(
        tmp_path / "diag.rrd", model="human", t_s=t, measured=measured, before=1.2 * measured,
        after=1.01 * measured, segment_labels=["90 N", "100 N"], residual_before=[0.2, 0.3],
        residual_after=[0.01, 0.02], error_before=0.25, error_after=0.015,
        effect="stiffness_softening", ranking=[("stiffness_softening", 9.0), ("coulomb_friction", 1.0)],
        channel_names=["trial 1", "trial 2"], units="mm",
    )
    entities = read_rrd(path)
    np.testing.assert_allclose(scalar_values(entities["/diagnosis/human/signals/trial_2/before"]),
                               1.2 * np.cos(t), rtol=1e-12)
    bars = entities["/diagnosis/human/residual_by_segment/after"].static
    np.testing.assert_allclose(bars["BarChart:values"][0]["buffer"], [0.01, 0.02])
    assert bars["segment_labels"] == ["90 N", "100 N"]
    assert "stiffness_softening" in entities["/diagnosis/human/summary"].static["TextDocument:text"][0]
    with pytest.raises(InputError, match="residual_before"):
        log_diagnosis(tmp_path / "bad.rrd", model="human", t_s=t, measured=t, before=t,
                      segment_labels=["a"], residual_before=[0.1, 0.2], error_before=0.1)
