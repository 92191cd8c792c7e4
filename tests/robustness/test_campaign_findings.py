"""What the robustness campaign (``campaign.py``) found, kept fixed: each case is one line on
stderr with exit code 2, no traceback, and nothing written.

- ``diagnose elephant --baseline`` of a file that is not UTF-8 text (was a UnicodeDecodeError);
- ``measurements convert --out`` into a read-only folder (was written, even so);
- ``synth human --trials`` (was ignored: a human record's trials are its force levels);
- ``elephant reproduce --seed 2**70`` (was accepted where synth and sweep bound the seed);
- ``view --summary`` of a truncated recording (was the SDK's warning plus the error line);
- ``view --connect`` of an address the SDK cannot parse (was a RuntimeError traceback).
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

from cli_checks import one_line_error, snapshot

from trunklab.datagen.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "measurements"))
from test_lab_bad_input import HUMAN_MAP, _good_c3d  # noqa: E402


@pytest.fixture
def recording(tmp_path) -> Path:
    import rerun as rr

    from trunklab.datagen.viz.recording import close_recording, open_recording

    path = tmp_path / "rec.rrd"
    stream, _ = open_recording("trunklab_test", path)
    for i in range(200):
        stream.set_time("t", duration=i * 0.01)
        stream.log("/signal", rr.Scalars(np.sin(0.1 * i)))
    close_recording(stream)
    return path


def _refused(argv, capsys, root: Path, words: str) -> None:
    before = snapshot(root)
    line = one_line_error(main([str(a) for a in argv]), capsys.readouterr().err)
    assert words in line, line
    assert snapshot(root) == before


def test_a_baseline_that_is_not_text_is_one_line(tmp_path, capsys):
    (tmp_path / "cal.json").write_bytes(os.urandom(64) + b"\xc7\xff")
    (tmp_path / "m.csv").write_text("trial\n")
    _refused(["diagnose", "elephant", "--no-progress", "--out", tmp_path / "d", "--measurements",
              tmp_path / "m.csv", "--baseline", tmp_path / "cal.json"], capsys, tmp_path, "UTF-8")


def test_convert_refuses_a_read_only_folder_before_converting(tmp_path, capsys):
    c3d = _good_c3d(tmp_path)
    lab_map = tmp_path / "m.toml"
    lab_map.write_text(HUMAN_MAP.format(force="Load", force_unit="N", disp_unit="mm"))
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(stat.S_IRUSR | stat.S_IXUSR)  # no write bit: refused even for root
    try:
        _refused(["measurements", "convert", c3d, "--map", lab_map, "--out", locked / "c.csv"],
                 capsys, tmp_path, "read-only")
    finally:
        locked.chmod(stat.S_IRWXU)
    assert list(locked.iterdir()) == []


def test_synth_human_refuses_the_elephants_trials_option(tmp_path, capsys):
    _refused(["synth", "human", "--hidden", "none", "--seed", "1", "--trials", "0", "--out", tmp_path / "s.csv"],
             capsys, tmp_path, "--trials")


def test_reproduce_bounds_its_seed(tmp_path, capsys):
    _refused(["elephant", "reproduce", "--quiet", "--seed", str(2**70), "--json", tmp_path / "r.json"],
             capsys, tmp_path, "--seed")


def test_a_truncated_recording_is_one_line(recording, tmp_path, capsys):
    cut = tmp_path / "cut.rrd"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    import warnings

    with warnings.catch_warnings():  # as outside pytest: a warning is printed on stderr
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, category, filename, lineno, file=None, line=None: \
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))
        _refused(["view", "--summary", cut], capsys, tmp_path, "cut.rrd")


def test_an_address_the_viewer_sdk_cannot_parse_is_one_line(recording, tmp_path, capsys):
    _refused(["view", recording, "--connect", "::garbage::"], capsys, tmp_path, "--connect")
