"""Plausibility checks (datagen/measurements/plausibility.py): valid trunk data pass, each
implausible variant is refused by the check meant for it, and a fit at a bound is reported."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.measurements.elephant_backbone import elephant_backbone_from_frame
from trunklab.datagen.measurements.human_series import human_series_from_frame
from trunklab.datagen.measurements.plausibility import (
    check_backbone_geometry,
    check_push_sign,
    check_resolves_trunk,
    check_time_units,
)
from tests.robustness.test_measurement_corpus import bending_backbone, sdof_series


def test_valid_records_pass_every_check():
    series = human_series_from_frame(sdof_series())
    for trial in series.trials:
        check_resolves_trunk(trial.t_s, "h", trial.trial)
    backbone = elephant_backbone_from_frame(bending_backbone())
    assert len(backbone.trials) == 4
    # 500 Hz for 0.5 s is enough: the smallest record that shows a 2 Hz period.
    check_resolves_trunk(np.arange(250) / 500.0, "h", "edge")  # what synth --duration-s 0.5 writes
    with pytest.raises(InputError, match="one period"):
        check_resolves_trunk(np.arange(249) / 500.0, "h", "edge")


@pytest.mark.parametrize("t, message", [
    (np.arange(2001) * 1.0, "milliseconds"),  # 2 s at 1 kHz, written in ms
    (np.arange(21) / 10.0, "10 Hz"),
    (np.arange(41) / 1000.0, "one period"),
    (np.arange(3) / 2000.0, "one period"),
])
def test_sampling_that_cannot_show_a_trunk(t, message):
    with pytest.raises(InputError, match=message):
        check_resolves_trunk(t, "h", "x")


def test_a_long_slow_record_in_seconds_is_not_called_milliseconds():
    check_time_units(np.arange(100) * 1.0, "h", "x")  # 99 s at 1 Hz: slow, but seconds
    with pytest.raises(InputError, match="Hz"):
        check_resolves_trunk(np.arange(100) * 1.0, "h", "x")


def test_push_sign():
    push = np.r_[np.zeros(10), np.full(50, 80.0)]
    check_push_sign(push - 0.3, "h", "x")  # load-cell offset below zero before the push
    with pytest.raises(InputError, match="sign flipped"):
        check_push_sign(-push, "h", "x")


def _positions(frame):
    return elephant_backbone_from_frame(frame).trials[0]


def test_backbone_geometry_checks():
    trial = _positions(bending_backbone(n_trials=1))
    t, p = trial.t_s, trial.positions_m
    check_backbone_geometry(t, p, "e", "T1")
    with pytest.raises(InputError, match="numbered from the tip"):
        check_backbone_geometry(t, p[:, ::-1], "e", "T1")
    jumped = p.copy()
    jumped[60:, 4, 0] += 2.0
    with pytest.raises(InputError, match="apart"):
        check_backbone_geometry(t, jumped, "e", "T1")
    glitch = p.copy()
    glitch[60, :, 0] += 1.0  # the whole backbone for one frame: spacing intact, a jump in time
    with pytest.raises(InputError, match="jumps by 1 m"):
        check_backbone_geometry(t, glitch, "e", "T1")
    still = np.repeat(p[:1], len(t), axis=0)  # nothing moves: no tip-first verdict from noise
    check_backbone_geometry(t, still[:, ::-1], "e", "T1")


def test_a_fit_at_its_bounds_is_a_warning():
    from trunklab.datagen.diagnosis.run import bound_warnings

    class Data:
        base_names = ("stiffness_scale", "mass_scale", "damping_ratio")
        base_lower = np.array([0.05, 0.05, 0.01])
        base_upper = np.array([20.0, 20.0, 0.9])

    baseline = {"parameters": {"stiffness_scale": 1.1, "mass_scale": 20.0, "damping_ratio": 0.9}}
    warnings = bound_warnings(Data, baseline)
    assert len(warnings) == 2
    assert "mass_scale = 20 sits at the upper bound" in warnings[0]
    assert "damping_ratio" in warnings[1]
    assert bound_warnings(Data, {"parameters": {"stiffness_scale": 1.1, "mass_scale": 1.0,
                                                "damping_ratio": 0.2}}) == []
    assert bound_warnings(object(), baseline) == []


def test_duplicated_table_rows_and_wrong_units_are_refused():
    from trunklab.datagen.measurements.human_table import human_table_from_frame
    from tests.robustness.test_measurement_corpus import TABLE2

    human_table_from_frame(TABLE2)
    second = TABLE2.copy()
    second.loc[1, "wn_Hz"] = 3.9
    with pytest.raises(InputError, match="second set of values"):
        human_table_from_frame(pd.concat([TABLE2, second.iloc[[1]]], ignore_index=True))
    with pytest.raises(InputError, match="kilonewtons"):
        human_table_from_frame(TABLE2.assign(force_max_N=TABLE2["force_max_N"] / 1e3,
                                             K_N_per_m=TABLE2["K_N_per_m"] / 1e3 * 1e3))
