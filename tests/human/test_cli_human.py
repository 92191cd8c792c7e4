"""The human CLI contract: JSON counts, and one line with exit code 2 on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from trunklab.datagen.errors import InputError
from trunklab.datagen.human.info import model_info
from trunklab.datagen.human.table import SHIPPED_TABLE2


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "trunklab.datagen.cli", *args], capture_output=True, text=True, timeout=300)


def test_model_info_human_json():
    result = run_cli("model", "info", "human", "--age-y", "30", "--mass-kg", "70", "--height-cm", "175", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info["n_elements"] == 335 and info["n_muscle_elements"] == 174
    assert info["n_dof"] == 6 * (info["n_nodes"] - 10)
    assert len(info["modes_hz"]) == 10 and info["total_mass_kg"] > 0


@pytest.mark.parametrize("args, field", [
    (("--height-cm", "30"), "height_cm"),
    (("--mass-kg", "200", "--height-cm", "150"), "bmi"),
])
def test_impossible_anthropometrics_are_one_line_exit_2(args, field):
    result = run_cli("model", "info", "human", *args, "--json")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0]


@pytest.mark.parametrize("kwargs, field", [
    ({"height_cm": 30.0}, "height_cm"), ({"mass_kg": -5.0}, "mass_kg"),
    ({"mass_kg": 200.0, "height_cm": 150.0}, "bmi"), ({"mass_kg": 30.0, "height_cm": 190.0}, "bmi"),
])
def test_model_info_names_the_impossible_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        model_info(age_y=30.0, **kwargs)


@pytest.mark.parametrize("rename", [{"wn_Hz": "wn"}])
def test_misnamed_table_column_is_one_line_exit_2(tmp_path, rename):
    path = tmp_path / "t.csv"
    pd.read_csv(SHIPPED_TABLE2).rename(columns=rename).to_csv(path, index=False)
    result = run_cli("calibrate", "human", "--table", str(path), "--json", str(tmp_path / "o.json"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and next(iter(rename)) in lines[0] and "Traceback" not in result.stderr
