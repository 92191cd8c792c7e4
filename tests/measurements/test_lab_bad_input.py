"""Bad lab files and bad maps: one line on stderr, exit code 2, never a traceback, no output file.

Garbage and truncated C3D, TRC and MAT files; a map that names a channel or marker the file
does not have; units that cannot be right (a force in kilograms, a laser left in volts, a
displacement in metres declared as millimetres, which the human loader's compliance check
catches); and malformed maps.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lab_writers as lw  # noqa: E402

from trunklab.datagen.cli import main  # noqa: E402

HUMAN_MAP = """model = "human"
[subject]
name = "S1"
age_y = 30
mass_kg = 70
height_cm = 175
[force]
channel = "{force}"
unit = "{force_unit}"
[displacement]
channel = "Laser"
unit = "{disp_unit}"
[[trials]]
name = "F100"
force_max_N = 100
"""


def _map(tmp_path, text, name="m.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _human_map(tmp_path, force="Load", force_unit="N", disp_unit="mm"):
    return _map(tmp_path, HUMAN_MAP.format(force=force, force_unit=force_unit, disp_unit=disp_unit))


def _good_c3d(tmp_path, laser_unit="mm", laser_scale=1.0):
    t = np.arange(2000) / 2000.0
    force = 100.0 * (t > 0.2)
    laser_mm = 0.25 * force * (1 - np.exp(-np.maximum(t - 0.2, 0) / 0.05))
    return lw.write_c3d(tmp_path / "p.c3d", {"Load": (force, "N"), "Laser": (laser_mm * laser_scale, laser_unit)},
                        analog_rate=2000.0, point_rate=200.0)


def _one_line_exit_2(capsys, argv, expect):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert expect in err, err


def test_the_good_file_converts(tmp_path, capsys):
    out = tmp_path / "o.csv"
    assert main(["measurements", "convert", str(_good_c3d(tmp_path)), "--map", str(_human_map(tmp_path)),
                 "--out", str(out)]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("suffix,content,expect", [
    (".c3d", b"\x00\x17" + bytes(range(256)) * 3, "not a readable C3D file"),
    (".mat", b"MATLAB 5.0 MAT-file" + bytes(200), "not a readable MAT file"),
    (".trc", b"PathFileType\t4\nDataRate\nnonsense\n\n\n", "TRC header lacks"),
    (".csv", b"\x00\xff\xfe garbage", "not a readable CSV file"),
    (".xyz", b"whatever", "expected one of .c3d, .trc, .mat"),
    (".c3d", b"", "the file is empty"),
], ids=["c3d", "mat", "trc", "csv", "extension", "empty"])
def test_garbage_files(tmp_path, capsys, suffix, content, expect):
    path = tmp_path / f"g{suffix}"
    path.write_bytes(content)
    _one_line_exit_2(capsys, ["measurements", "check", str(path), "--map", str(_human_map(tmp_path))], expect)


def test_truncated_c3d_and_trc(tmp_path, capsys):
    good = _good_c3d(tmp_path).read_bytes()
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(good[: len(good) * 2 // 3])
    _one_line_exit_2(capsys, ["measurements", "check", str(cut), "--map", str(_human_map(tmp_path))],
                     "truncated C3D file")
    markers = {f"M{k}": np.random.default_rng(k).normal(0, 100, (50, 3)) for k in range(3)}
    text = lw.write_trc(tmp_path / "r.trc", markers, 100.0).read_text().splitlines()
    (tmp_path / "r.trc").write_text("\n".join(text[:-20]) + "\n")
    elephant = _map(tmp_path, 'model = "elephant"\n[centres]\n' +
                    "".join(f'{s} = "M0"\n' for s in range(1, 11)), "e.toml")
    _one_line_exit_2(capsys, ["measurements", "check", str(tmp_path / "r.trc"), "--map", str(elephant)],
                     "truncated TRC file (30 of 50 frames")


def test_a_map_naming_a_channel_or_marker_the_file_lacks(tmp_path, capsys):
    _one_line_exit_2(capsys, ["measurements", "convert", str(_good_c3d(tmp_path)), "--map",
                              str(_human_map(tmp_path, force="Force")), "--out", str(tmp_path / "o.csv")],
                     "no channel 'Force' (the file has 'Load', 'Laser')")
    assert not (tmp_path / "o.csv").exists()
    markers = {f"M{k}": np.random.default_rng(k).normal(0, 100, (20, 3)) for k in range(3)}
    path = lw.write_c3d(tmp_path / "m.c3d", markers=markers, point_rate=100.0)
    elephant = _map(tmp_path, 'model = "elephant"\n[centres]\n' +
                    "".join(f'{s} = "M{min(s, 3)}"\n' for s in range(1, 11)), "e.toml")
    _one_line_exit_2(capsys, ["measurements", "check", str(path), "--map", str(elephant)], "no marker 'M3'")


@pytest.mark.parametrize("force_unit,disp_unit,laser_unit,laser_scale,expect", [
    ("kg", "mm", "mm", 1.0, "unit 'kg' cannot measure a force"),
    ("N", "", "V", 1.0, "is in V: give the calibrated unit and scale"),
    ("N", "mm", "mm", 1e-3, "looks like metres"),          # metres written where the map says mm
    ("N", "furlongs", "mm", 1.0, "unit 'furlongs' cannot measure a length"),
])
def test_units_that_cannot_be_right(tmp_path, capsys, force_unit, disp_unit, laser_unit, laser_scale, expect):
    text = HUMAN_MAP.format(force="Load", force_unit=force_unit, disp_unit=disp_unit)
    if not disp_unit:
        text = text.replace('unit = ""\n', "")
    _one_line_exit_2(capsys, ["measurements", "check", str(_good_c3d(tmp_path, laser_unit, laser_scale)),
                              "--map", str(_map(tmp_path, text))], expect)


@pytest.mark.parametrize("text,expect", [
    ("model = \"human\"\n[subjct]\nname = 1\n", "unknown key(s) subjct"),
    ("model = [", "not a TOML map"),
    ("model = \"horse\"\n", "model must be \"human\" or \"elephant\""),
    ('model = "elephant"\n[sections]\n1 = ["a", "b"]\n', "at least 5 marker names"),
])
def test_malformed_maps(tmp_path, capsys, text, expect):
    _one_line_exit_2(capsys, ["measurements", "check", str(_good_c3d(tmp_path)), "--map",
                              str(_map(tmp_path, text))], expect)


def test_diagnose_with_a_bad_map_is_one_line_from_the_command(tmp_path):
    """The installed command's own process: no traceback, no report."""
    result = subprocess.run([sys.executable, "-m", "trunklab.datagen.cli", "diagnose", "human",
                             "--measurements", str(_good_c3d(tmp_path)), "--map",
                             str(_human_map(tmp_path, force_unit="kg")), "--out", str(tmp_path / "d")],
                            capture_output=True, text=True)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "trunklab diagnose: error: force channel 'Load': unit 'kg' cannot measure a force (accepted: kgf, kn, lbf, mn, n)"]
    assert not (tmp_path / "d" / "report.json").exists()
