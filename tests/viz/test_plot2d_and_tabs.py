"""Plots with axes in a 2D view, and the tabs a recording's entities call for."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.viz.blueprint import tabs_for_entities
from trunklab.datagen.viz.plot2d import PLOT_HEIGHT, PLOT_WIDTH, XYSeries, log_xy_plot, nice_ticks
from trunklab.datagen.viz.readback import read_rrd
from trunklab.datagen.viz.recording import close_recording, open_recording


@pytest.mark.parametrize("lo, hi", [(0.83, 1.21), (-20.0, 95.0), (1e-4, 3e-4), (3.0, 3.0)])
def test_nice_ticks_cover_the_data_in_round_steps(lo, hi):
    ticks = nice_ticks(lo, hi, 4)
    assert ticks[0] <= lo and ticks[-1] >= hi and 3 <= len(ticks) <= 8
    step = np.diff(ticks)
    np.testing.assert_allclose(step, step[0])
    mantissa = step[0] / 10 ** np.floor(np.log10(step[0]))
    assert min(abs(mantissa - m) for m in (1, 2, 2.5, 5)) < 1e-9


def test_points_land_in_the_box_with_y_up_and_keep_their_values(tmp_path):
    stream, _ = open_recording("plot_test", tmp_path / "p.rrd")
    x, y = np.array([1.0, 2.0, 3.0]), np.array([10.0, 30.0, 20.0])
    log_xy_plot(stream, "plots/a", [XYSeries("d0_mm", x, y, [0, 0, 255])], "k_N_per_m", "d0_mm")
    close_recording(stream)
    entities = read_rrd(tmp_path / "p.rrd")
    points = np.array(entities["/plots/a/series/d0_mm/points"].static["Points2D:positions"])
    points = points.reshape(-1, 2)
    assert np.all((points[:, 0] >= -1e-6) & (points[:, 0] <= PLOT_WIDTH + 1e-6))  # float32 on file
    height = -points[:, 1]  # the 2D view's y points down: drawn negated
    assert np.all((height >= -1e-6) & (height <= PLOT_HEIGHT + 1e-6))
    assert np.argmax(height) == 1 and points[0, 0] < points[1, 0] < points[2, 0]
    assert list(entities["/plots/a/series/d0_mm"].static["y"]) == [10.0, 30.0, 20.0]
    with pytest.raises(InputError, match="finite"):
        log_xy_plot(stream, "plots/b", [XYSeries("nan", [np.nan], [np.nan], [0, 0, 0])], "x", "y")


def test_tabs_follow_the_entities_present():
    names = lambda paths: [tab.name for tab in tabs_for_entities(paths)]  # noqa: E731
    assert names(["/diagnosis/elephant/signals/tip/measured"]) == ["diagnosis: elephant"]
    assert names(["/human/trunk/nodes", "/sweep/human/outputs/d0_mm/vs_k", "/surrogate/hf/loss/train"]) == [
        "human trunk", "sweeps", "surrogates"]
    surrogates = [t for t in tabs_for_entities(["/surrogate/hf/loss/train"])]
    assert surrogates[0].timeline == "epoch"
    assert names(["/diagnosis/human_table/P1/d0/table"]) == []  # no signals: no diagnosis tab
