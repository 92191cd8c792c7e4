"""Bad input: one-line InputError (exit code 2 on the command line), never a traceback."""

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.cli import main
from trunklab.datagen.elephant import ElephantTrunk, TrunkGeometry, generate_reaching_trials, trials_from_frame
from trunklab.datagen.elephant.estimation import estimate_forces
from trunklab.datagen.errors import InputError


@pytest.mark.parametrize("kwargs", [{"length_m": 0.0}, {"base_radius_m": 0.0}, {"tip_radius_m": -0.01}])
def test_degenerate_geometry(kwargs):
    with pytest.raises(InputError):
        TrunkGeometry(**kwargs).validate()
    with pytest.raises(InputError):
        ElephantTrunk(TrunkGeometry(**kwargs))


@pytest.mark.parametrize("modulus", [0.0, -1e6, (1e6, 0.0, 1e6)])
def test_non_positive_modulus(modulus):
    with pytest.raises(InputError, match="youngs_modulus"):
        ElephantTrunk(youngs_modulus_Pa=modulus)


@pytest.fixture(scope="module")
def frame():
    df, _ = generate_reaching_trials(1, seed=5, duration_range_s=(1.0, 1.0))
    return df


def test_valid_frame_round_trips(frame):
    (t, centres, label), = trials_from_frame(frame).values()
    assert centres.shape == (t.size, 10, 3) and label in ("B", "BE", "none")


def test_nan_fewer_sections_and_time_order(frame):
    nan = frame.copy()
    nan.loc[3, "x_m"] = np.nan
    with pytest.raises(InputError, match="NaN"):
        trials_from_frame(nan)
    with pytest.raises(InputError, match="sections"):
        trials_from_frame(frame[frame.section < 10])
    back = frame.copy()
    back.loc[back.section == 4, "t_s"] = back.loc[back.section == 4, "t_s"].to_numpy()[::-1]
    with pytest.raises(InputError, match="increase"):
        trials_from_frame(back)
    with pytest.raises(InputError, match="lack"):
        trials_from_frame(frame.drop(columns="z_m"))


def test_estimator_rejects_bad_trajectories():
    trunk = ElephantTrunk()
    pos = np.repeat(trunk.rest_positions_m[None], 20, 0)
    with pytest.raises(InputError):
        estimate_forces(trunk, np.arange(20) / 100, np.where(np.arange(20)[:, None, None] == 3, np.nan, pos))
    with pytest.raises(InputError, match="increase"):
        estimate_forces(trunk, np.r_[np.arange(10), np.arange(10)] / 100, pos)


@pytest.mark.parametrize("argv", [["elephant", "reproduce", "--trials", "1", "--json", "x.json"],
                                  ["elephant", "reproduce", "--hidden", "warp=1", "--json", "x.json"],
                                  ["elephant", "reproduce", "--noise-m", "nan", "--json", "x.json"],
                                  ["elephant", "reproduce", "--json", "/no/such/dir/x.json"]])
def test_cli_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]
