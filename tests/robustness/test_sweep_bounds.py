"""Bounded definitions and checked output paths: each bad definition, through ``sweep show``
and ``sweep run``, is exit code 2 with one line on stderr, no traceback, nothing written and
nothing allocated per sample; a bad ``--out`` is refused before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from cli_checks import one_line_error

from trunklab.datagen.cli import main

BASE = """
[sweep]
model = "human"
n_samples = 4
shard_size = 2
[base]
subject = "P1"
calibrated = false
[parameters.damping_ratio]
dist = "uniform"
lo = 0.15
hi = 0.3
[parameters.stiffness_scale]
dist = "lognormal"
median = 1.8
sigma = 0.2
[task]
force_levels_N = [90.0, 120.0]
duration_s = 1.0
"""

BAD = {
    "thirty_million_samples": (("n_samples = 4", "n_samples = 30000000"), "n_samples"),
    "int64_max_samples": (("n_samples = 4", "n_samples = 9223372036854775807"), "n_samples"),
    "a_billion_as_float": (("n_samples = 4", "n_samples = 1e9"), "expected an integer"),
    "negative_samples": (("n_samples = 4", "n_samples = -1"), "n_samples"),
    "negative_seed": (("n_samples = 4", "n_samples = 4\nseed = -1"), "seed"),
    "seed_beyond_int64": (("n_samples = 4", "n_samples = 4\nseed = 9223372036854775808"), "seed"),
    "too_many_shards": (("n_samples = 4\nshard_size = 2", "n_samples = 400000\nshard_size = 1"),
                        "shards exceed"),
    "too_many_rows": (("force_levels_N = [90.0, 120.0]",
                       "force_levels_N = [" + ", ".join(["100.0"] * 20) + "]"),
                      None),  # paired with a large n_samples below
    "lognormal_sigma_1000": (("sigma = 0.2", "sigma = 1000.0"), "sigma"),
    "normal_std_overflows": (('[parameters.damping_ratio]\ndist = "uniform"\nlo = 0.15\nhi = 0.3',
                              '[parameters.height_cm]\ndist = "normal"\nmean = 170.0\nstd = 1e308'),
                             "std"),
    "uniform_width_overflows": (("lo = 0.15\nhi = 0.3", "lo = -1.7e308\nhi = 1.7e308"),
                                "float64"),
    "n_modes_100000": (("calibrated = false", "calibrated = false\nn_modes = 100000"), "n_modes"),
    "n_modes_zero": (("calibrated = false", "calibrated = false\nn_modes = 0"), "n_modes"),
}


def write(tmp_path: Path, edit, name="def.toml") -> Path:
    text = BASE
    for old, new in ([edit] if isinstance(edit[0], str) else edit):
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_definition_is_one_line_through_show_and_run(tmp_path, capsys, case):
    edit, words = BAD[case]
    if case == "too_many_rows":  # 600,000 samples × 20 force levels = 12 million rows
        edit = [edit, ("n_samples = 4\nshard_size = 2", "n_samples = 600000\nshard_size = 1000")]
        words = "rows"
    path = write(tmp_path, edit)
    out = tmp_path / "db"
    for argv in (["sweep", "show", str(path)], ["sweep", "run", str(path), "--out", str(out)]):
        line = one_line_error(main(argv), capsys.readouterr().err)
        assert words in line, line
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml"]


def test_show_of_a_million_samples_allocates_nothing_per_sample(tmp_path, capsys):
    import tracemalloc

    from trunklab.datagen.commands.sweep import describe_definition

    small = write(tmp_path, ("n_samples = 4", "n_samples = 4"), "small.toml")
    large = write(tmp_path, [("n_samples = 4\nshard_size = 2", "n_samples = 1000000\nshard_size = 1000")],
                  "large.toml")
    describe_definition(str(small))  # imports and caches first, outside the measurement
    peaks = []
    for path in (small, large):
        tracemalloc.start()
        info = describe_definition(str(path), first=3)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert info["n_samples"] == 1_000_000 and info["n_rows"] == 2_000_000 and info["n_shards"] == 1000
    # one float64 column of a million samples alone would be 8 MB
    assert peaks[1] < peaks[0] + 2_000_000, peaks
    # the first samples shown are those the sweep will run: the same Sobol' prefix
    assert info["first_samples"] == describe_definition(str(write(
        tmp_path, [("n_samples = 4\nshard_size = 2", "n_samples = 1024\nshard_size = 1000")],
        "mid.toml")), first=3)["first_samples"]


def test_run_refuses_a_bad_out_before_any_work(tmp_path, capsys):
    path = write(tmp_path, ("n_samples = 4", "n_samples = 4"))
    (tmp_path / "a_file").write_text("mine")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)  # no write bit: refused even for root, who may write anyway
    cases = [(tmp_path / "a_file", "expected a folder"), (tmp_path / "a_file" / "db", "is a file"),
             (locked / "db", "read-only"), (locked, "read-only")]
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")}
    for out, words in cases:
        line = one_line_error(main(["sweep", "run", str(path), "--out", str(out)]),
                              capsys.readouterr().err)
        assert words in line, line
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*")} == before
    assert (tmp_path / "a_file").read_text() == "mine" and list(locked.iterdir()) == []


def test_a_bad_definition_leaves_an_existing_database_byte_identical(tmp_path, capsys):
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "sweeps"))
    from sweep_toy_adapter import ToyAdapter

    from trunklab.sweeps.runner import run_sweep

    good = tmp_path / "good.toml"
    good.write_text('[sweep]\nmodel = "human"\nn_samples = 8\nshard_size = 4\n'
                    '[parameters.damping_ratio]\ndist = "uniform"\nlo = 0.1\nhi = 0.4\n')
    db = run_sweep(good, tmp_path / "db", progress=False, adapter=ToyAdapter())
    before = {p: p.read_bytes() for p in sorted(db.rglob("*")) if p.is_file()}
    for case in ("thirty_million_samples", "lognormal_sigma_1000", "n_modes_100000"):
        bad = write(tmp_path, BAD[case][0], "bad.toml")
        one_line_error(main(["sweep", "run", str(bad), "--out", str(db), "--resume"]),
                       capsys.readouterr().err)
    assert {p: p.read_bytes() for p in sorted(db.rglob("*")) if p.is_file()} == before


def _with_sampler(tmp_path, sampler, n, name):
    return write(tmp_path, [("n_samples = 4\nshard_size = 2",
                             f'n_samples = {n}\nshard_size = 1000\nsampler = "{sampler}"')], name)


# saltelli: a power of two; with 2 swept parameters, 4 * 2**17 = 524 288 points
@pytest.mark.parametrize("sampler, n", [("saltelli", 2**17), ("lhs", 1_000_000)])
def test_show_of_lhs_and_saltelli_at_the_limit_is_small_in_memory(tmp_path, sampler, n):
    import time
    import tracemalloc

    from trunklab.datagen.commands.sweep import describe_definition

    small = _with_sampler(tmp_path, sampler, 4, "small.toml")
    large = _with_sampler(tmp_path, sampler, n, "large.toml")
    describe_definition(str(small))
    peaks, seconds = [], []
    for path in (small, large):
        tracemalloc.start()
        start = time.perf_counter()
        info = describe_definition(str(path), first=5)
        seconds.append(time.perf_counter() - start)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    # the whole design would be n_points x 2 float64 (8 to 16 MB), its strata permutations more
    assert peaks[1] < peaks[0] + 1_000_000, peaks
    assert seconds[1] < seconds[0] + 1.0, seconds
    if sampler == "lhs":
        assert info["first_samples"] == [] and "lhs design of 1000000 points" in info["first_samples_note"]
    else:
        assert len(info["first_samples"]) == 5 and info["first_samples_note"] is None


@pytest.mark.parametrize("sampler", ["saltelli", "lhs", "sobol", "random"])
def test_the_samples_show_lists_are_the_first_rows_the_sweep_runs(tmp_path, sampler):
    from trunklab.datagen.commands.sweep import describe_definition
    from trunklab.sweeps.adapters import get_adapter
    from trunklab.sweeps.definition import load_definition
    from trunklab.sweeps.plan import sample_columns

    path = _with_sampler(tmp_path, sampler, 64, "mid.toml")
    shown = describe_definition(str(path), first=9)["first_samples"]
    definition = load_definition(path)
    whole = sample_columns(definition, get_adapter(definition.model))  # what sweep run draws
    assert len(whole["sample_id"]) == (64 * 4 if sampler == "saltelli" else 64)
    for i, sample in enumerate(shown):
        for name in ("damping_ratio", "stiffness_scale"):
            assert sample[name] == float(whole[name][i]), (i, name)
    assert len(shown) == 9
