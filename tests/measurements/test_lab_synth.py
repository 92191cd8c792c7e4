"""``trunklab synth human --map MAP.toml --out FILE.c3d|.mat|.csv``: synthetic data in a lab's format.

Written through the map and read back through the map ``synth`` leaves beside the file, the
data must be our schema's file again: to 32-bit float precision for C3D (a volt channel at
50 N/V, a laser in metres), exactly for MAT and CSV.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.cli import main
from trunklab.datagen.measurements.lab import convert_lab_file

MAP = """model = "human"
[subject]
name = "lab subject"
age_y = 40
mass_kg = 80
height_cm = 180
[force]
channel = "LoadCell"
unit = "N"
scale = 50.0
[displacement]
channel = "Laser"
unit = "m"
[file]
time = "t"
"""


@pytest.mark.parametrize("suffix,rtol", [(".c3d", 1e-6), (".mat", 0.0), (".csv", 0.0)])
def test_synth_writes_what_the_map_reads_back(tmp_path, capsys, suffix, rtol):
    (tmp_path / "lab.toml").write_text(MAP, encoding="utf-8")
    lab_file = tmp_path / f"session{suffix}"
    code = main(["synth", "human", "--hidden", "none", "--seed", "4", "--force-levels", "60,100,140",
                 "--duration-s", "0.6", "--sample-rate-hz", "250", "--map", str(tmp_path / "lab.toml"),
                 "--out", str(lab_file)])
    assert code == 0, capsys.readouterr().err
    ours = pd.read_csv(tmp_path / "session.schema.csv")
    assert (tmp_path / "session.schema.truth.json").is_file()
    back = convert_lab_file(lab_file, tmp_path / "session.map.toml").frame
    assert back["trial"].tolist() == ours["trial"].tolist()
    assert back["subject"].tolist() == ours["subject"].tolist()
    np.testing.assert_allclose(back["t_s"], ours["t_s"], atol=1e-9)
    for column in ("force_N", "displacement_mm"):
        scale = np.abs(ours[column]).max()
        np.testing.assert_allclose(back[column], ours[column], rtol=rtol, atol=rtol * scale + 1e-12)
    for column in ("age_y", "mass_kg", "height_cm", "force_max_N"):
        np.testing.assert_array_equal(back[column], ours[column])


def test_synth_map_for_the_elephant_is_refused(tmp_path, capsys):
    (tmp_path / "e.toml").write_text('model = "elephant"\n[centres]\n' +
                                     "".join(f'{s} = "C{s}"\n' for s in range(1, 11)), encoding="utf-8")
    code = main(["synth", "elephant", "--hidden", "none", "--seed", "1", "--map", str(tmp_path / "e.toml"),
                 "--out", str(tmp_path / "e.c3d")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "only human maps" in err
