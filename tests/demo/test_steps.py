"""Pieces of the demo steps, checked against independent references."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.demo.sweep_step import demo_copy


def test_demo_trunk_motion_settles_to_the_static_t8_deflection():
    """The node motion the demo shows tends, for a slow well-damped step, to F / K_static.

    K_static comes from a sparse LU solve of the full stiffness (no modes), so the check is
    independent of the eigen-solution and the time stepping. A truncated modal basis can only
    fall short of it (each missing mode's φ²/ω² is positive). The node field and the T8 signal
    must agree, and the clamped pelvis must not move.
    """
    from trunklab.datagen.demo.trunk_step import human_step_response
    from trunklab.datagen.human import TrunkParameters

    trunk, response = human_step_response(TrunkParameters(damping_ratio=0.6), force_max_N=100.0,
                                          duration_s=8.0, rise_time_s=0.5, fs_hz=500.0)
    node = trunk.structure.topology.t8_node
    settled = response.node_displacement_m[-1, node, 1]  # y is anterior
    exact = 100.0 / trunk.static_t8_stiffness_N_per_m
    assert settled <= exact * (1 + 1e-6)
    assert settled == pytest.approx(exact, rel=0.05)
    np.testing.assert_allclose(response.node_displacement_m[:, node, 1], response.t8_displacement_m,
                               rtol=1e-9, atol=1e-12)
    fixed = trunk.structure.topology.fixed_nodes
    assert np.all(response.node_displacement_m[:, fixed, :] == 0.0)


def test_demo_copy_sets_only_n_samples(tmp_path):
    source = tmp_path / "quickstart.toml"
    source.write_text('[sweep]\nmodel = "human"\nn_samples = 256\nseed = 3\n\n[parameters.x]\nn_samples_note = 1\n')
    text = demo_copy(source, 32, tmp_path).read_text()
    assert "n_samples = 32" in text and "seed = 3" in text and "n_samples_note = 1" in text
    (tmp_path / "bad.toml").write_text("[sweep]\nmodel = 'human'\n")
    with pytest.raises(ValueError, match="n_samples"):
        demo_copy(tmp_path / "bad.toml", 32, tmp_path)


def test_diagnosis_recording_is_merged_into_the_demo_stream(tmp_path):
    from trunklab.datagen.demo.diagnosis_step import _merge_recording
    from trunklab.datagen.demo.steps import DemoContext
    from trunklab.datagen.viz.diagnosis import log_diagnosis
    from trunklab.datagen.viz.readback import read_rrd, scalar_values
    from trunklab.datagen.viz.recording import close_recording, open_recording

    t = np.linspace(0.0, 1.0, 8)
    source = log_diagnosis(tmp_path / "diag.rrd", model="human", t_s=t, measured=t, before=2 * t,
                           segment_labels=["90 N"], residual_before=[0.5], error_before=0.5)
    stream, _ = open_recording("trunklab_demo", tmp_path / "demo.rrd")
    ctx = DemoContext(out_dir=tmp_path, quick=True, seed=0, stream=stream)
    assert _merge_recording(ctx, source) is True
    assert _merge_recording(ctx, tmp_path / "absent.rrd") is False
    close_recording(stream)
    merged = read_rrd(tmp_path / "demo.rrd")
    np.testing.assert_allclose(scalar_values(merged["/diagnosis/human/signals/channel_0/before"]), 2 * t)


def test_trunk_views_recording_is_consistent_with_the_signals(tmp_path):
    """The 3D frames read back from the .rrd agree with the T8 signal logged beside them."""
    from trunklab.datagen.demo.steps import DemoContext
    from trunklab.datagen.demo.trunk_step import HUMAN_SUBJECT, trunk_views_step
    from trunklab.datagen.human import SUBJECTS
    from trunklab.datagen.human.structure import trunk_structure
    from trunklab.datagen.viz.readback import read_rrd, scalar_values
    from trunklab.datagen.viz.recording import close_recording, open_recording

    stream, _ = open_recording("trunklab_test", tmp_path / "views.rrd")
    ctx = DemoContext(out_dir=tmp_path, quick=True, seed=0, stream=stream, progress=False)
    summary = trunk_views_step(ctx)
    close_recording(stream)
    entities = read_rrd(tmp_path / "views.rrd")

    topology = trunk_structure(SUBJECTS[HUMAN_SUBJECT]).topology
    frames = np.array(entities["/human/trunk/nodes"].rows["Points3D:positions"], dtype=float)
    frame_t = np.array([t.total_seconds() for t in entities["/human/trunk/nodes"].rows["t"]])
    scale = entities["/human/trunk/info"].static["displacement_scale"][0]
    shown_mm = 1000.0 * (frames[:, topology.t8_node, 1] - topology.node_positions_m[topology.t8_node, 1]) / scale
    signal = entities["/human/signals/t8_displacement_mm"]
    signal_t = np.array([t.total_seconds() for t in signal.rows["t"]])
    np.testing.assert_allclose(shown_mm, np.interp(frame_t, signal_t, scalar_values(signal)), atol=1e-3)
    assert len(frame_t) == 201  # 2 s at the 100 Hz recording rate
    assert summary["human"]["n_elements"] == 335  # the paper's element count

    # Rod colours share one force scale, topped by the largest active tension of the reach.
    tension_max = entities["/elephant/trunk/info"].static["force_color_max_N"][0]
    assert tension_max == pytest.approx(summary["elephant"]["max_active_tension_N"])
    n_rods = sum(len(entities[f"/elephant/trunk/rods/{f}"].rows["LineStrips3D:strips"][0])
                 for f in ("longitudinal", "radial", "connective"))
    assert n_rods == summary["elephant"]["n_rods"]
    tip = scalar_values(entities["/elephant/signals/tip_z_m"])
    assert tip[0] == pytest.approx(-1.85, abs=0.1)  # a 1.85 m trunk hanging from its base


def test_per_sample_columns_compare_samples_under_one_condition(tmp_path):
    """A tiny database in the documented format: two conditions per sample, one failed row."""
    from trunklab.datagen.demo.sweep_step import per_sample_columns
    from trunklab.datagen.io.schema import TableLayout, rows_to_table
    from trunklab.datagen.io.shards import shard_path, write_shard

    layout = TableLayout(model="human", inputs={"height_cm": 0, "force_max_N": 0},
                         outputs=("K_N_per_m",), series={"t8_displacement_mm": 3})
    schema = layout.arrow_schema({"swept": ["height_cm"]})
    rows = []
    for sample_id in (5, 3, 9):
        for condition_id, force in enumerate((90.0, 120.0)):
            rows.append({"sample_id": sample_id, "condition_id": condition_id, "status": "ok", "reason": None,
                         "height_cm": 160.0 + sample_id, "force_max_N": force,
                         "K_N_per_m": 1000.0 * sample_id + force, "t8_displacement_mm": [0.0, 1.0, 2.0]})
    rows[-2] = {"sample_id": 9, "condition_id": 0, "status": "failed", "reason": "diverged",
                "height_cm": 169.0, "force_max_N": 90.0}
    write_shard(rows_to_table(rows, schema), shard_path(tmp_path, 0))
    ids, inputs, outputs, swept = per_sample_columns(tmp_path)
    # all at condition 0 (90 N); sample 9 failed there, so it is left out, not mixed in at 120 N
    np.testing.assert_array_equal(ids, [3, 5])
    assert swept == ["height_cm"]
    np.testing.assert_allclose(inputs["height_cm"], [163.0, 165.0])
    np.testing.assert_allclose(outputs["K_N_per_m"], [3090.0, 5090.0])
