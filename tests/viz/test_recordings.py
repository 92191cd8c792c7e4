"""Recordings read back from .rrd files carry the entity paths and values that were logged."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.colors import scalar_colors
from trunklab.datagen.viz.elephant import log_elephant_trunk, log_tip_signals
from trunklab.datagen.viz.human import log_human_trunk, log_t8_signals
from trunklab.datagen.viz.readback import read_rrd, scalar_values
from trunklab.datagen.viz.recording import close_recording, open_recording
from trunklab.datagen.viz.surrogate import epoch_logger, log_surrogate_vs_physics
from trunklab.datagen.viz.sweep import log_parameter_scatter, log_sample_properties


def _record(tmp_path, log):
    path = tmp_path / "rec.rrd"
    stream, note = open_recording("trunklab_test", path)
    assert note is None
    log(stream)
    close_recording(stream)
    return read_rrd(path)


def test_human_trunk_frames_are_base_plus_scaled_displacement(tmp_path):
    nodes = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3], [0.1, 0.0, 0.6]])
    elements = np.array([[0, 1], [1, 2]])
    times = np.linspace(0.0, 0.5, 6)
    motion = np.zeros((6, 3, 3))
    motion[:, 2, 0] = 0.004 * np.sin(2 * np.pi * times)  # T8-like anterior motion in metres
    scale = 25.0
    entities = _record(tmp_path, lambda s: (
        log_human_trunk(s, nodes, elements, ["spine", "muscle"], times_s=times,
                        node_displacements_m=motion, displacement_scale=scale),
        log_t8_signals(s, times, 1000 * motion[:, 2, 0], np.full(6, 90.0)),
    ))
    frames = np.array(entities["/human/trunk/nodes"].rows["Points3D:positions"], dtype=float)
    np.testing.assert_allclose(frames, nodes + scale * motion, atol=1e-6)  # float32 storage
    muscle = entities["/human/trunk/elements/muscle"]
    strips = np.array(muscle.rows["LineStrips3D:strips"], dtype=float)  # (T, 1, 2, 3)
    np.testing.assert_allclose(strips[:, 0, 1, 0], 0.1 + scale * motion[:, 2, 0], atol=1e-6)
    # two groups, two distinct colours
    spine = entities["/human/trunk/elements/spine"]
    assert spine.static["LineStrips3D:colors"] != muscle.static["LineStrips3D:colors"]
    np.testing.assert_allclose(scalar_values(entities["/human/signals/t8_displacement_mm"]),
                               1000 * motion[:, 2, 0], atol=1e-9)
    assert entities["/human/trunk/info"].static["displacement_scale"] == [scale]


def test_elephant_rod_colour_follows_active_force(tmp_path):
    n_time, n_nodes = 4, 5
    times = np.linspace(0.0, 0.3, n_time)
    positions = np.zeros((n_time, n_nodes, 3))
    positions[:, :, 0] = np.linspace(0.0, 1.85, n_nodes)
    rods = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    force = np.outer(times / times[-1], [10.0, 20.0, 40.0, 0.0])  # rises with time
    entities = _record(tmp_path, lambda s: (
        log_elephant_trunk(s, times, positions, rods, ["longitudinal"] * 3 + ["connective"], force),
        log_tip_signals(s, times, positions[:, -1, :]),
    ))
    colors = np.array(entities["/elephant/trunk/rods/longitudinal"].rows["LineStrips3D:colors"])
    expected = scalar_colors(force[:, :3], 0.0, 40.0).astype(np.uint32)
    packed = (expected[..., 0] << 24) | (expected[..., 1] << 16) | (expected[..., 2] << 8) | 0xFF
    np.testing.assert_array_equal(colors, packed)
    assert entities["/elephant/trunk/info"].static["force_color_max_N"] == [40.0]
    np.testing.assert_allclose(scalar_values(entities["/elephant/signals/tip_x_m"]), 1.85)


def test_sample_properties_line_up_with_sample_id(tmp_path):
    ids = np.array([7, 2, 5])
    stiffness = np.array([7000.0, 2000.0, 5000.0])  # value = 1000 * id, so misalignment shows
    entities = _record(tmp_path, lambda s: (
        log_parameter_scatter(s, "human", ids, [1.0, 2.0, 3.0], [0.1, 0.2, 0.3], "E_Pa", "c",
                              color_by=stiffness),
        log_sample_properties(s, "human", ids, {"stiffness_N_per_m": stiffness}),
    ))
    series = entities["/sweep/human/properties/stiffness_N_per_m"]
    np.testing.assert_array_equal(series.rows["sample_id"], [2, 5, 7])
    np.testing.assert_allclose(scalar_values(series), [2000.0, 5000.0, 7000.0])
    table = entities["/sweep/human/samples"].static
    np.testing.assert_allclose(np.array(table["stiffness_N_per_m"]), 1000.0 * np.array(table["sample_id"]))
    assert entities["/sweep/human/scatter"].static["Points2D:labels"][0] == "sample_id=7"


def test_epoch_logger_records_loss_curves_and_leaves_clock_clean(tmp_path):
    losses = [(0, 1.0, 1.5), (1, 0.5, 0.9), (2, 0.25, 0.6)]

    def log(stream):
        on_epoch = epoch_logger(stream, "human-forward")
        for epoch, train, val in losses:
            on_epoch(epoch, train, val)
        on_epoch({"epoch": 3, "train_loss": 0.125, "val_loss": 0.5})
        log_surrogate_vs_physics(stream, "human-forward", np.arange(5.0), np.arange(5.0), ["k_N_per_m"])

    entities = _record(tmp_path, log)
    train = entities["/surrogate/human-forward/loss/train"]
    np.testing.assert_array_equal(train.rows["epoch"], [0, 1, 2, 3])
    np.testing.assert_allclose(scalar_values(train), [1.0, 0.5, 0.25, 0.125])
    np.testing.assert_allclose(scalar_values(entities["/surrogate/human-forward/loss/val"]), [1.5, 0.9, 0.6, 0.5])
    fit = entities["/surrogate/human-forward/vs_physics/k_N_per_m"].static
    assert fit["r2"] == [1.0] and fit["rmse"] == [0.0]


def test_shape_mismatches_are_input_errors(tmp_path):
    stream, _ = open_recording("trunklab_test", tmp_path / "bad.rrd")
    with pytest.raises(InputError, match="elements"):
        log_human_trunk(stream, np.zeros((3, 3)), [[0, 5]], ["spine"])
    with pytest.raises(InputError, match="rod_force_N"):
        log_elephant_trunk(stream, [0.0], np.zeros((1, 2, 3)), [[0, 1]], ["m"], np.zeros((2, 1)))
    with pytest.raises(InputError, match="sample_id"):
        log_sample_properties(stream, "human", [1, 1], {"k": [1.0, 2.0]})
    close_recording(stream)
