"""A corpus of bad inputs for the measurement-side commands, run through the CLI.

Each case is what a careless or hostile user might pass to ``diagnose``, ``calibrate``,
``synth``, ``elephant reproduce``, ``model info`` or ``view``: implausible measurements
(milliseconds for seconds, a flipped force, 10 Hz sampling, 40 ms trials, 3 samples, a
coordinate of 1e300, a Parquet timestamp, sections numbered from the tip, random backbones,
duplicated or wrongly scaled table rows), absurd options (infinite noise, negative seeds) and
output paths that cannot be written (a file where a folder is wanted, a folder where a file is
wanted, read-only ones, existing files without ``--force``). Every case must exit 2 with
exactly one line on stderr, no traceback, and leave every file of the workspace, earlier
outputs included, byte for byte as it was.

The cases run in this process through :func:`trunklab.datagen.cli.main` (a subprocess costs
a second or two of imports each), and all are refused by checks that come before any fit.
The measurements are built here from closed forms (an SDOF step response, a bending rod's
shape), not by the kit's models.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import stat
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from trunklab.datagen.cli import main

SUBJECT = {"subject": "P1", "age_y": 28.0, "mass_kg": 68.0, "height_cm": 173.0}


def sdof_series(rate_hz=500.0, duration_s=2.0, forces=(60, 80, 100, 120, 140)) -> pd.DataFrame:
    """Step pushes on a 3 Hz, 20 %-damped, 5 N/mm oscillator: T8-like records."""
    k, f_n, zeta = 5000.0, 3.0, 0.2
    w_n = 2 * np.pi * f_n
    w_d = w_n * np.sqrt(1 - zeta**2)
    t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
    onset = 0.05 * duration_s
    tau = np.clip(t - onset, 0.0, None)
    shape = np.where(t > onset, 1 - np.exp(-zeta * w_n * tau) * (np.cos(w_d * tau)
                                                                + zeta / np.sqrt(1 - zeta**2) * np.sin(w_d * tau)), 0.0)
    frames = [pd.DataFrame({**SUBJECT, "trial": f"F{f}", "force_max_N": float(f), "t_s": t,
                            "force_N": f * (t > onset), "displacement_mm": 1e3 * f / k * shape}) for f in forces]
    return pd.concat(frames, ignore_index=True)


def bending_backbone(n_trials=4, rate_hz=100.0, duration_s=1.2) -> pd.DataFrame:
    """Ten section centres 0.2 m apart hanging from a still base, the tip swinging 0.3 m."""
    t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
    rows = []
    for k in range(n_trials):
        for s in range(1, 11):
            frac = (s - 1) / 9.0
            swing = 0.3 * frac**2 * np.sin(np.pi * t / duration_s) * (1 + 0.1 * k)
            rows.append(pd.DataFrame({"trial": f"T{k + 1}", "movement_class": "B", "t_s": t, "section": s,
                                      "x_m": swing, "y_m": 0.0, "z_m": -0.2 * (s - 1) + 0.0 * t}))
    return pd.concat(rows, ignore_index=True).sort_values(["trial", "t_s", "section"], kind="stable")


TABLE2 = pd.DataFrame({
    "subject": ["P1", "P1", "P2", "P2"], "force_max_N": [100.0, 120.0, 100.0, 120.0],
    "overshoot_d0_mm": [20.62, 26.5, 20.62, 26.5], "K_N_per_m": [4849.0, 4528.0, 4849.0, 4528.0],
    "M_kg": [9.5, 8.6, 9.5, 8.6], "wn_Hz": [3.77, 3.8, 3.77, 3.8], "wd_Hz": [3.6, 3.65, 3.6, 3.65],
    "damping_ratio": [0.3, 0.28, 0.3, 0.28],
})


def _every(frame: pd.DataFrame, n: int) -> pd.DataFrame:
    return frame[frame.groupby("trial").cumcount() % n == 0]


def _write_inputs(root: Path) -> None:
    series = sdof_series()
    series.to_csv(root / "good.csv", index=False)
    bad = {
        "ms": series.assign(t_s=series["t_s"] * 1e3),
        "negative_force": series.assign(force_N=-series["force_N"], displacement_mm=-series["displacement_mm"]),
        "rate_10hz": _every(series, 50),
        "short_40ms": sdof_series(duration_s=0.04),
        "three_samples": series[series.groupby("trial").cumcount().isin([0, 450, 900])],
        "huge_coordinate": series.assign(displacement_mm=np.where(series.index == 700, 1e300,
                                                                  series["displacement_mm"])),
        "nan_force": series.assign(force_N=np.where(series.index == 5, np.nan, series["force_N"])),
        "table_duplicated": pd.concat([TABLE2, TABLE2.iloc[[1]]], ignore_index=True),
        "table_rad_s": TABLE2.assign(wn_Hz=TABLE2["wn_Hz"] * 2 * np.pi, wd_Hz=TABLE2["wd_Hz"] * 2 * np.pi),
        "table_grams": TABLE2.assign(M_kg=TABLE2["M_kg"] * 1e3),
        "table_d0_cm": TABLE2.assign(overshoot_d0_mm=TABLE2["overshoot_d0_mm"] / 10),
    }
    backbone = bending_backbone()
    rng = np.random.default_rng(20)
    bad |= {
        "tip_first": backbone.assign(section=11 - backbone["section"]),
        "random_backbone": backbone.assign(**{c: rng.normal(0.0, 0.5, len(backbone)) for c in ("x_m", "y_m", "z_m")}),
        "jump_metres": backbone.assign(x_m=backbone["x_m"] + 3.0 * ((backbone["section"] == 6) & (backbone["t_s"] > 0.5))),
        "backbone_1e300": backbone.assign(y_m=np.where(np.arange(len(backbone)) == 333, 1e300, backbone["y_m"])),
        "backbone_ms": backbone.assign(t_s=backbone["t_s"] * 1e3),
    }
    for name, frame in bad.items():
        frame.to_csv(root / f"{name}.csv", index=False)
    series.assign(t_s=pd.to_datetime(series["t_s"], unit="s")).to_parquet(root / "timestamp.parquet")
    sdof_series(rate_hz=1000.0, duration_s=12.2).to_parquet(root / "too_large.parquet")  # 61 005 samples
    header = ",".join(series.columns) + "\n"
    (root / "latin1.csv").write_bytes((header + "P\xe9\xff,28,68,173,F60,60,0,1,0.1\n").encode("latin-1"))
    (root / "garbage.rrd").write_bytes(os.urandom(256))


def _write_earlier_outputs(root: Path) -> None:
    """What earlier, successful runs left: no failed command may change a byte of it."""
    (root / "diag").mkdir()
    (root / "diag" / "report.json").write_text('{"model": "human", "earlier": true}\n')
    (root / "diag" / "report.md").write_text("# an earlier diagnosis\n")
    (root / "diag" / "signals.png").write_bytes(b"\x89PNG earlier")
    (root / "cal.json").write_text('{"earlier": "calibration"}\n')
    (root / "rep.json").write_text('{"earlier": "reproduction"}\n')
    (root / "meas.csv").write_text("earlier,measurements\n1,2\n")
    (root / "meas.truth.json").write_text('{"earlier": "truth"}\n')
    (root / "folder.csv").mkdir()
    (root / "ro").mkdir()
    (root / "ro" / "report.json").write_text('{"read": "only"}\n')
    (root / "locked.json").write_text('{"read": "only"}\n')
    os.chmod(root / "locked.json", stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH)
    os.chmod(root / "ro", stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    root = tmp_path_factory.mktemp("corpus")
    _write_inputs(root)
    _write_earlier_outputs(root)
    here = os.getcwd()
    os.chdir(root)
    yield root
    os.chdir(here)
    os.chmod(root / "ro", stat.S_IRWXU)


def _snapshot(root: Path) -> dict[str, str]:
    """Every file and folder under ``root``: its bytes' hash, or "dir"."""
    return {str(p.relative_to(root)): "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*"))}


def run_cli(argv: list[str]) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own refusals
            code = exc.code
    return code, err.getvalue()


H = ["diagnose", "human", "--no-progress", "--out", "diag", "--measurements"]
E = ["diagnose", "elephant", "--no-progress", "--out", "diag", "--measurements"]
CAL = ["calibrate", "human", "--json", "cal.json", "--table"]
SYN = ["synth", "human", "--hidden", "none", "--seed", "1", "--out"]
REP = ["elephant", "reproduce", "--trials", "4", "--quiet"]

# (id, argv, a fragment the one line must contain)
CASES = [
    # human time series: plausible in schema, not as a trunk
    ("time_in_ms", H + ["ms.csv"], "milliseconds"),
    ("negative_force", H + ["negative_force.csv"], "sign flipped"),
    ("sampled_10hz", H + ["rate_10hz.csv"], "10 Hz"),
    ("trials_40ms", H + ["short_40ms.csv"], "one period"),
    ("three_samples", H + ["three_samples.csv"], "human time series"),
    ("coordinate_1e300", H + ["huge_coordinate.csv"], "displacement_mm"),
    ("nan_force", H + ["nan_force.csv"], "NaN"),
    ("parquet_timestamp", H + ["timestamp.parquet"], "stored as datetime"),
    ("not_utf8", H + ["latin1.csv"], "UTF-8"),
    ("too_large", H + ["too_large.parquet"], "at most 60000"),
    ("no_such_file", H + ["absent.csv"], "no such file"),
    ("table_duplicated_rows", H + ["table_duplicated.csv"], "repeats P1 at 120 N"),
    # output paths, refused before the measurements are read
    ("out_is_a_file", ["diagnose", "human", "--out", "meas.csv", "--measurements", "good.csv"], "is a file"),
    ("out_read_only", ["diagnose", "human", "--out", "ro", "--measurements", "good.csv"], "read-only"),
    ("out_under_a_file", ["diagnose", "human", "--out", "meas.csv/d", "--measurements", "good.csv"], "is a file"),
    ("unknown_add", H + ["good.csv", "--add", "no_such_effect"], "no_such_effect"),
    # elephant backbones
    ("tip_first", E + ["tip_first.csv"], "numbered from the tip"),
    ("random_backbone", E + ["random_backbone.csv"], "m apart"),
    ("jump_by_metres", E + ["jump_metres.csv"], "section"),
    ("backbone_1e300", E + ["backbone_1e300.csv"], "apart"),
    ("backbone_ms", E + ["backbone_ms.csv"], "milliseconds"),
    ("backbone_is_human", E + ["good.csv"], "missing column"),
    # calibration tables
    ("cal_duplicated_rows", CAL + ["table_duplicated.csv"], "repeats"),
    ("cal_rad_s", CAL + ["table_rad_s.csv"], "rad/s"),
    ("cal_grams", CAL + ["table_grams.csv"], "grams"),
    ("cal_d0_cm", CAL + ["table_d0_cm.csv"], "other units"),
    ("cal_json_is_dir", ["calibrate", "human", "--json", "diag", "--table", "table_rad_s.csv"], "is a folder"),
    ("cal_json_read_only", ["calibrate", "human", "--json", "locked.json", "--table", "table_rad_s.csv"], "read-only"),
    ("cal_json_under_file", ["calibrate", "human", "--json", "cal.json/x.json", "--table", "table_rad_s.csv"], "is a file"),
    ("cal_rise_nan", CAL + ["table_rad_s.csv", "--rise-time-s", "nan"], "rise-time-s"),
    ("cal_elephant_json_is_dir", ["calibrate", "elephant", "--json", "diag", "--measurements", "tip_first.csv"],
     "is a folder"),
    ("cal_elephant_tip_first", ["calibrate", "elephant", "--json", "new.json", "--measurements", "tip_first.csv"],
     "numbered from the tip"),
    # synth options
    ("noise_laser_inf", SYN + ["new.csv", "--noise", "laser_mm=inf"], "laser_mm"),
    ("noise_inf", SYN + ["new.csv", "--noise", "inf"], "--noise"),
    ("noise_1e308", SYN + ["new.csv", "--noise", "1e308"], "--noise"),
    ("noise_nan", SYN + ["new.csv", "--noise", "load_cell_N=nan"], "load_cell_N"),
    ("noise_negative", SYN + ["new.csv", "--noise", "-2"], "--noise"),
    ("synth_seed_negative", ["synth", "human", "--hidden", "none", "--seed", "-1", "--out", "new.csv"], "--seed"),
    ("synth_no_overwrite", SYN + ["meas.csv"], "--force"),
    ("synth_out_is_dir", SYN + ["diag"], "expected a .csv"),
    ("synth_out_dir_named_csv", SYN + ["folder.csv"], "is a folder"),
    ("synth_under_read_only", SYN + ["ro/new.csv"], "read-only"),
    ("synth_bad_suffix", SYN + ["new.txt"], ".csv or .parquet"),
    ("synth_many_trials", ["synth", "elephant", "--hidden", "none", "--seed", "1", "--trials", "100000",
                           "--out", "new.csv"], "--trials"),
    # elephant reproduce
    ("rep_json_is_dir", REP + ["--json", "diag"], "is a folder"),
    ("rep_json_read_only", REP + ["--json", "locked.json"], "read-only"),
    ("rep_seed_negative", REP + ["--json", "new.json", "--seed", "-3"], "--seed"),
    ("rep_noise_inf", REP + ["--json", "new.json", "--noise-m", "inf"], "--noise-m"),
    ("rep_trials_zero", ["elephant", "reproduce", "--trials", "0", "--json", "new.json"], "--trials"),
    # model info and view
    ("model_mass_inf", ["model", "info", "human", "--mass-kg", "inf"], "mass_kg"),
    ("model_age_nan", ["model", "info", "human", "--age-y", "nan"], "age_y"),
    ("model_unknown", ["model", "info", "horse"], "invalid choice"),
    ("view_missing", ["view", "--summary", "absent"], "no such file"),
    ("view_not_rrd", ["view", "--summary", "good.csv"], ".rrd"),
    ("view_empty_folder", ["view", "--summary", "ro"], "no .rrd"),
]


@pytest.mark.parametrize("argv, fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_changes_nothing(workspace, argv, fragment):
    before = _snapshot(workspace)
    code, stderr = run_cli(argv)
    lines = stderr.strip().splitlines()
    assert code == 2, stderr
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    assert fragment in lines[0], lines[0]
    assert _snapshot(workspace) == before


def test_a_corrupt_recording_is_one_line(workspace):
    """A file named .rrd that is not one: refused or summarised, never a traceback."""
    before = _snapshot(workspace)
    code, stderr = run_cli(["view", "--summary", "garbage.rrd"])
    assert "Traceback" not in stderr
    assert code == 0 or (code == 2 and len(stderr.strip().splitlines()) == 1), stderr
    assert _snapshot(workspace) == before


def test_the_corpus_covers_every_command():
    commands = {argv[0] for _, argv, _ in CASES}
    assert {"diagnose", "calibrate", "synth", "elephant", "model", "view"} <= commands
    assert len(CASES) >= 50
