"""Every tab of a small recording rendered by Rerun's web viewer in headless Chromium.

Reading a recording back proves the data are there, not that a person sees them. Here each
tab is rendered in a real browser (software WebGL) and its screenshot is checked region by
region: the series' own colours must show in the panel meant for them and not in the others
(force and displacement in separate panels), and no two tabs may look alike (the welcome
screen or an empty viewer would). CI installs Debian's ``chromium`` (``.ci/run``); without
it this test fails with the install command, it is never skipped.
"""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.viz.colors import palette_color, scalar_colors
from trunklab.datagen.viz.series import ROLE_STYLES

WIDTH, HEIGHT = 960, 540
FORCE_RED, DISPLACEMENT_BLUE = (214, 39, 40), (31, 119, 180)
TRAIN_BLUE, VAL_ORANGE = (31, 119, 180), (255, 127, 14)


def _small_recording(path):
    from trunklab.datagen.viz.diagnosis import log_diagnosis
    from trunklab.datagen.viz.elephant import log_elephant_trunk, log_tip_signals
    from trunklab.datagen.viz.human import log_human_trunk, log_t8_signals
    from trunklab.datagen.viz.recording import close_recording, open_recording
    from trunklab.datagen.viz.surrogate import epoch_logger, log_surrogate_vs_physics
    from trunklab.datagen.viz.sweep import log_sample_properties

    stream, _ = open_recording("trunklab_browser_test", path)
    t = np.linspace(0.0, 1.0, 101)
    # A ladder of 12 nodes, rails in one group, rungs in another.
    nodes = np.array([[x, 0.0, z] for z in np.linspace(0, 0.5, 6) for x in (-0.1, 0.1)])
    rails = [[i, i + 2] for i in range(10)]
    rungs = [[i, i + 1] for i in range(0, 12, 2)]
    sway = np.zeros((len(t), len(nodes), 3))
    sway[:, :, 0] = 0.02 * np.sin(2 * np.pi * t)[:, None] * nodes[None, :, 2]
    log_human_trunk(stream, nodes, rails + rungs, ["spine"] * len(rails) + ["ribs"] * len(rungs),
                    times_s=t, node_displacements_m=sway)
    force = 90.0 * (t > 0.1)
    log_t8_signals(stream, t, 20.0 * (1 - np.exp(-(t - 0.1).clip(0) / 0.05)), force)
    rod_nodes = np.stack([np.column_stack([0.05 * np.sin(np.pi * s * t), np.zeros_like(t), -s * np.ones_like(t)])
                          for s in np.linspace(0, 1, 8)], axis=1)
    rods = [[i, i + 1] for i in range(7)]
    log_elephant_trunk(stream, t, rod_nodes, rods, ["longitudinal"] * 7, np.outer(t, np.linspace(0, 50, 7)))
    log_tip_signals(stream, t, rod_nodes[:, -1, :])
    rng = np.random.default_rng(0)
    for model in ("human", "elephant"):
        a, b = rng.uniform(0.8, 1.2, 12), rng.uniform(10, 20, 12)
        log_sample_properties(stream, model, np.arange(12), {"stiffness_scale": a, "mass_kg": b,
                                                             "d0_mm": 20 / a + rng.normal(0, 0.3, 12)},
                              swept=["stiffness_scale", "mass_kg"])
    on_epoch = epoch_logger(stream, "human-forward")
    for epoch in range(20):
        on_epoch(epoch, 1.0 / (1 + epoch), 1.2 / (1 + 0.8 * epoch))
    truth = rng.uniform(1, 2, (15, 2))
    log_surrogate_vs_physics(stream, "human-forward", truth, truth + rng.normal(0, 0.05, truth.shape),
                             ["d0_mm", "wn_Hz"])
    measured = np.column_stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)]) * 10
    log_diagnosis(stream, model="human", t_s=t, measured=measured, before=1.3 * measured, after=1.02 * measured,
                  segment_labels=["60 N", "100 N"], residual_before=[0.3, 0.25], residual_after=[0.02, 0.03],
                  error_before=0.28, error_after=0.025, effect="stiffness_softening",
                  ranking=[("stiffness_softening", 40.0)], channel_names=["60 N", "100 N"], units="mm",
                  error_steps=[("baseline", 0.3), ("+ stiffness_softening", 0.05), ("+ tissue_viscosity", 0.02)])
    close_recording(stream)
    return path


def _share_near(pixels: np.ndarray, color, tolerance: int = 40) -> float:
    """Share of pixels within ``tolerance`` of ``color`` in every channel."""
    return float(np.mean(np.all(np.abs(pixels.astype(int) - np.array(color)) <= tolerance, axis=-1)))


def _region(image, x0, x1, y0, y1):
    """A region of the views (fractions of the area below the viewer's top bars)."""
    from trunklab.datagen.viz.snapshot import TOP_BAR_PX

    views = np.asarray(image)[TOP_BAR_PX:]
    h, w = views.shape[:2]
    return views[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)]


PRESENT = 2e-4  # a one-pixel line across a panel is about 1e-3 of it


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    from trunklab.datagen.viz.browser import BrowserUnavailable, find_chromium
    from trunklab.datagen.viz.snapshot import snapshot_tabs

    try:
        find_chromium()
        import websocket  # noqa: F401
    except (BrowserUnavailable, ImportError) as exc:
        pytest.fail(f"the browser render test needs Chromium and websocket-client: {exc}")
    folder = tmp_path_factory.mktemp("browser")
    rrd = _small_recording(folder / "small.rrd")
    from PIL import Image

    return {shot.name: Image.open(shot.path).convert("RGB")
            for shot in snapshot_tabs(rrd, folder / "png", width=WIDTH, height=HEIGHT, load_timeout_s=420,
                                      tab_timeout_s=240)}


def test_every_tab_renders_its_panels_with_their_data(shots):
    assert list(shots) == ["human trunk", "elephant trunk", "sweeps", "surrogates", "diagnosis: human"]
    for name, image in shots.items():
        assert image.size == (WIDTH, HEIGHT), name
        grey = np.asarray(image.convert("L"), dtype=float)
        assert grey.std() > 10, f"{name}: the screenshot is blank"
    images = list(shots.values())
    for i in range(len(images)):
        for j in range(i + 1, len(images)):
            differing = np.mean(np.any(np.asarray(images[i]) != np.asarray(images[j]), axis=-1))
            assert differing > 0.05, f"tabs {i} and {j} look alike ({differing:.3f} of pixels differ)"

    human = shots["human trunk"]
    # One unit per panel: the force's red only in the top right, the displacement's blue below it.
    assert _share_near(_region(human, 0.55, 1, 0.05, 0.48), FORCE_RED) > PRESENT
    assert _share_near(_region(human, 0.55, 1, 0.55, 0.98), FORCE_RED) < PRESENT / 4
    assert _share_near(_region(human, 0.55, 1, 0.55, 0.98), DISPLACEMENT_BLUE) > PRESENT
    assert _share_near(_region(human, 0, 0.45, 0, 1), palette_color(0)) > PRESENT  # the FE elements in 3D

    elephant = shots["elephant trunk"]
    rod_colors = scalar_colors(np.linspace(0, 1, 9), 0, 1)
    assert max(_share_near(_region(elephant, 0, 0.45, 0, 1), c, 25) for c in rod_colors) > PRESENT
    assert _share_near(_region(elephant, 0.55, 1, 0, 1), FORCE_RED) > PRESENT  # tip x

    sweeps = shots["sweeps"]
    for x0, x1 in ((0, 0.48), (0.52, 1)):  # one panel per model, each with its scatter points
        assert _share_near(_region(sweeps, x0, x1, 0, 1), palette_color(0)) > PRESENT

    surrogates = shots["surrogates"]
    loss, vs_physics = _region(surrogates, 0, 1, 0.05, 0.3), _region(surrogates, 0, 1, 0.4, 1)
    assert _share_near(loss, TRAIN_BLUE) > PRESENT and _share_near(loss, VAL_ORANGE) > PRESENT
    assert _share_near(vs_physics, TRAIN_BLUE) > PRESENT

    diagnosis = shots["diagnosis: human"]
    baseline, effect = ROLE_STYLES["baseline"]["color"], ROLE_STYLES["with_effect"]["color"]
    signals = _region(diagnosis, 0, 1, 0.05, 0.55)
    error_plot, residual_plot = _region(diagnosis, 0, 0.32, 0.65, 1), _region(diagnosis, 0.34, 0.65, 0.65, 1)
    for region in (signals, error_plot, residual_plot):  # the models' colours alike in every view
        assert _share_near(region, baseline) > PRESENT and _share_near(region, effect) > PRESENT
