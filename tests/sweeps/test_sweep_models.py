"""The real adapters against physics the adapters must not break: superposition of the
linear human model, the static limit of a step, BMI, the elephant's mirror symmetry and
stiffness scaling, batched rows equal to rows run alone, and a softened trunk's step capped
at the baseline trunk's."""

import textwrap

import numpy as np
import pytest

from trunklab.datagen.io import read_table
from trunklab.sweeps.adapters import get_adapter
from trunklab.sweeps.definition import load_definition
from trunklab.sweeps.plan import shard_tasks
from trunklab.sweeps.runner import run_sweep

HUMAN = """
[sweep]
model = "human"
n_samples = 2
seed = 5
[base]
subject = "P1"
calibrated = false
[parameters.height_cm]
dist = "uniform"
lo = 160.0
hi = 190.0
[parameters.bmi_kg_per_m2]
dist = "uniform"
lo = 19.0
hi = 28.0
[parameters.damping_ratio]
dist = "uniform"
lo = 0.2
hi = 0.3
[task]
force_levels_N = [60.0, 120.0]
duration_s = 6.0
"""

ELEPHANT = """
[sweep]
model = "elephant"
n_samples = 2
seed = 1
[parameters.bend_force_base_N]
dist = "choice"
values = [{bend}]
[parameters.bend_force_tip_N]
dist = "choice"
values = [{bend}]
[parameters.shortening_force_N]
dist = "fixed"
value = 300.0
[parameters.reach_duration_s]
dist = "fixed"
value = 0.3
[task]
duration_s = 0.6
record_hz = 50.0
[[task.stiffness_cases]]
name = "soft"
youngs_modulus_Pa = 1.0e6
[[task.stiffness_cases]]
name = "stiff"
youngs_modulus_Pa = 2.0e6
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def human_rows(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("human")
    db = run_sweep(write(tmp, "h.toml", HUMAN), tmp / "db", workers=2, progress=False)
    return read_table(db).to_pandas()


def test_human_rows_obey_superposition_and_the_static_limit(human_rows):
    df = human_rows
    assert len(df) == 4 and (df.status == "ok").all()
    np.testing.assert_allclose(df.mass_kg, df.bmi_kg_per_m2 * (df.height_cm / 100) ** 2)
    for _, pair in df.groupby("sample_id"):
        low, high = pair.sort_values("force_max_N").itertuples()
        # a linear model: doubling the force doubles the response, the frequency is unchanged
        np.testing.assert_allclose(high.t8_displacement_mm, 2 * low.t8_displacement_mm, rtol=1e-5,
                                   atol=1e-6)
        assert high.wn_Hz == pytest.approx(low.wn_Hz, rel=1e-6)
        # after 6 s (about 20 decay times) the damped step has settled at F / k_static
        settled = np.mean(high.t8_displacement_mm[-200:])
        assert settled == pytest.approx(1e3 * high.force_max_N / high.static_stiffness_N_per_m,
                                        rel=0.01)
        assert len(high.t8_displacement_mm) == 12000  # 6 s at 2 kHz
        assert high.damping_ratio_identified == pytest.approx(high.damping_ratio, abs=0.05)


@pytest.fixture(scope="module")
def elephant_rows(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("elephant")
    db = run_sweep(write(tmp, "e.toml", ELEPHANT.format(bend="-400.0, 400.0")), tmp / "db",
                   progress=False)
    return read_table(db).to_pandas().sort_values(["condition_id", "bend_force_base_N"])


def test_elephant_mirror_symmetry_and_stiffness_scaling(elephant_rows):
    df = elephant_rows
    assert (df.status == "ok").all() and len(df) == 4
    soft = df[df.stiffness_case == "soft"]
    stiff = df[df.stiffness_case == "stiff"]
    for case in (soft, stiff):
        minus, plus = case.itertuples()
        # swapping dorsal and ventral forces mirrors the trunk in x
        assert minus.tip_final_x_m == pytest.approx(-plus.tip_final_x_m, abs=1e-9)
        np.testing.assert_allclose(minus.curvature_deg_per_m, plus.curvature_deg_per_m, rtol=1e-4)
        assert abs(plus.tip_final_x_m) > 0.01
    # small bending: curvature ~ M / (E I), so doubling E about halves it
    ratio = np.asarray(stiff.iloc[1].curvature_deg_per_m) / np.asarray(soft.iloc[1].curvature_deg_per_m)
    assert np.all((ratio > 0.4) & (ratio < 0.6))
    np.testing.assert_allclose(stiff.iloc[0].youngs_modulus_segment_Pa, 2.0e6)


def test_elephant_batched_rows_equal_rows_run_alone(tmp_path):
    definition = load_definition(write(tmp_path, "e.toml", ELEPHANT.format(bend="-400.0, 400.0")))
    adapter = get_adapter("elephant")
    task = shard_tasks(definition, adapter)[0]
    together = adapter.run_shard(definition, task.samples, task.conditions[:1])
    alone = [adapter.run_shard(definition, [s], task.conditions[:1])[0] for s in task.samples]
    for a, b in zip(together, alone):
        np.testing.assert_allclose(a["tip_x_m"], b["tip_x_m"], rtol=1e-9, atol=1e-12)


GRADED = """
[sweep]
model = "elephant"
n_samples = 3
seed = 4
[parameters.bend_force_base_N]
dist = "uniform"
lo = -500.0
hi = 500.0
[parameters.radial_force_N]
dist = "uniform"
lo = 0.0
hi = 800.0
[parameters.youngs_modulus_base_Pa]
dist = "uniform"
lo = 0.6e6
hi = 1.4e6
[parameters.stiffness_gradient]
dist = "uniform"
lo = 0.0
hi = 0.8
[parameters.reach_duration_s]
dist = "fixed"
value = 0.3
[task]
duration_s = 0.5
"""


def test_rows_of_different_trunks_batched_equal_rows_run_alone(tmp_path, monkeypatch):
    # A sampled gradient gives every sample its own trunk; trunks of one step share a call
    # (here two at the 1 ms cap; the stiffest, at its own 0.91 ms, runs alone).
    import trunklab.datagen.elephant.dynamics as dynamics

    definition = load_definition(write(tmp_path, "g.toml", GRADED))
    adapter = get_adapter("elephant")
    task = shard_tasks(definition, adapter)[0]
    calls, simulate = [], dynamics.simulate_batch

    def counted(trunk, forces, *args, **kwargs):
        calls.append(len(kwargs["rod_tensions_N"]))  # the adapter maps the forces once
        return simulate(trunk, forces, *args, **kwargs)

    monkeypatch.setattr(dynamics, "simulate_batch", counted)
    together = adapter.run_shard(definition, task.samples, task.conditions)
    assert sorted(calls) == [1, 2]
    alone = [adapter.run_shard(definition, [s], task.conditions)[0] for s in task.samples]
    assert len({r["stiffness_gradient_applied"] for r in together}) == 3
    for a, b in zip(together, alone):
        assert a["status"] == b["status"] == "ok"
        for name in ("tip_x_m", "tip_z_m", "curvature_signed_deg_per_m", "volume_m3"):
            np.testing.assert_array_equal(a[name], b[name])


def test_all_node_field_agrees_with_the_tip_series(tmp_path):
    text = ELEPHANT.format(bend="400.0") + "[outputs]\nall_nodes = true\n"
    db = run_sweep(write(tmp_path, "e.toml", text.replace('n_samples = 2', 'n_samples = 1')),
                   tmp_path / "db", progress=False)
    row = read_table(db).to_pandas().iloc[0]
    nodes = np.asarray(row.node_positions_m).reshape(len(row.tip_x_m), 50, 3)
    # the tip is the centre node (first of five) of the last section
    np.testing.assert_allclose(nodes[:, 45, 0], row.tip_x_m, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(nodes[:, 45, 2], row.tip_z_m, rtol=1e-6, atol=1e-7)


def test_unidentifiable_response_is_a_failed_row_that_keeps_its_series(tmp_path):
    # At damping ratio 0.97 the step barely overshoots: identification needs two extrema.
    text = HUMAN.replace("n_samples = 2", "n_samples = 1").replace("lo = 0.2\nhi = 0.3", "lo = 0.96\nhi = 0.98")
    db = run_sweep(write(tmp_path, "h.toml", text.replace("[60.0, 120.0]", "[100.0]")),
                   tmp_path / "db", progress=False)
    row = read_table(db).to_pandas().iloc[0]
    assert row.status == "failed" and row.reason.startswith("identification")
    assert np.isnan(row.d0_mm) and np.isfinite(row.t8_displacement_mm).all()


SOFT_TIP = """
[sweep]
model = "elephant"
n_samples = 1
[parameters.radial_force_N]
dist = "fixed"
value = 1500.0
[parameters.shortening_force_N]
dist = "fixed"
value = 12.0
[parameters.bend_force_base_N]
dist = "fixed"
value = -630.0
[parameters.bend_force_tip_N]
dist = "fixed"
value = -140.0
[parameters.reach_duration_s]
dist = "fixed"
value = 1.4
[[task.stiffness_cases]]
name = "soft_tip"
youngs_modulus_Pa = [3.0e6, 1.0e6, 0.3e6]
[[task.stiffness_cases]]
name = "uniform"
youngs_modulus_Pa = 1.0e6
"""


@pytest.fixture
def fresh_trunk_cache():
    """The adapter keeps prepared trunks (and their steps) per process: start and end clean."""
    from trunklab.sweeps.adapters import elephant

    elephant._prepared.cache_clear()
    yield elephant
    elephant._prepared.cache_clear()


def test_a_softened_trunk_runs_at_the_baseline_step(tmp_path, fresh_trunk_cache):
    # A soft distal third lowers the rest bound's highest frequency, so the trunk's own step
    # is 2 ms; this strongly squeezed reach then blew up (segments 0.06..2.2 x rest). At the
    # baseline trunk's 1 ms step it runs, and a 0.5 ms step gives the same tip.
    from trunklab.datagen.elephant.dynamics import default_time_step, simulate_batch
    from trunklab.sweeps.adapters.elephant_programme import force_programme

    elephant = fresh_trunk_cache
    db = run_sweep(write(tmp_path, "c.toml", SOFT_TIP), tmp_path / "db", progress=False)
    df = read_table(db).to_pandas().set_index("stiffness_case")
    assert (df.status == "ok").all()
    for case in ("soft_tip", "uniform"):
        lengths = np.asarray(df.loc[case, "segment_length_m"])
        assert np.all((lengths > 0.9 * 1.85 / 9) & (lengths < 1.1 * 1.85 / 9))
    prepared = elephant._prepared((3.0e6, 1.0e6, 0.3e6), 0.0, ())
    from trunklab.datagen.elephant.trunk import ElephantTrunk

    assert default_time_step(prepared.trunk) > prepared.time_step(100.0) == default_time_step(ElephantTrunk())
    row = df.loc["soft_tip"]
    programme = force_programme(row.delta_force_longitudinal_N, row.mean_force_longitudinal_N,
                                row.force_radial_N, row.reach_duration_s, 2.0)
    fine = simulate_batch(prepared.trunk, programme[None], 2.0, dt_s=5.0e-4).centres_m[0, :, -1]
    np.testing.assert_allclose(row.tip_x_m, fine[:, 0], atol=1e-3)
    np.testing.assert_allclose(row.tip_z_m, fine[:, 2], atol=1e-3)


def test_a_collapsing_truss_is_an_unstable_row_and_the_sweep_goes_on(tmp_path, fresh_trunk_cache,
                                                                       monkeypatch):
    # Without the cap (the trunk's own 2 ms step) the soft tip's sections fold: the row is
    # unstable with the reason, and the other stiffness case still runs.
    from trunklab.datagen.elephant import dynamics

    monkeypatch.setattr(dynamics, "capped_time_step", dynamics.default_time_step)
    db = run_sweep(write(tmp_path, "c.toml", SOFT_TIP), tmp_path / "db", progress=False)
    df = read_table(db).to_pandas().set_index("stiffness_case")
    assert df.loc["soft_tip", "status"] == "unstable"
    assert "collapsed" in df.loc["soft_tip", "reason"]
    assert df.loc["uniform", "status"] == "ok"
