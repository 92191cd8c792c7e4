"""The ``trunklab sweep`` contract: bad input is one line and exit code 2, and nothing is
written; ``show`` resolves without running; ``run`` + ``sensitivity`` end to end."""

import json

import pytest

from trunklab.datagen.cli import main

BASE = {
    "human": """
[sweep]
model = "human"
n_samples = 4
[base]
subject = "P1"
calibrated = false
[parameters.damping_ratio]
dist = "uniform"
lo = 0.15
hi = 0.3
[task]
force_levels_N = [100.0]
duration_s = 1.0
""",
    "elephant": """
[sweep]
model = "elephant"
n_samples = 4
[parameters.bend_force_tip_N]
dist = "uniform"
lo = -300.0
hi = 300.0
[task]
duration_s = 0.3
[[task.stiffness_cases]]
name = "uniform"
youngs_modulus_Pa = 1.0e6
""",
}

BAD = [
    ("human", ("[sweep]", "[sweep"), "not valid TOML"),
    ("human", ('dist = "uniform"', 'dist = "weibull"'), "unknown distribution"),
    ("human", ("lo = 0.15", "lo = 0.35"), "lo must be < hi"),
    ("human", ("n_samples = 4", "n_samples = 0"), "n_samples"),
    ("human", ("[task]", '[parameters.stiffness_scale]\ndist = "uniform"\nlo = -1.0\nhi = 2.0\n[task]'),
     "stiffness_scale"),
    ("human", ("hi = 0.3", "hi = 1.0"), "damping_ratio"),
    ("human", ("[task]", '[parameters.height_cm]\ndist = "fixed"\nvalue = 300.0\n[task]'), "height_cm"),
    ("human", ('calibrated = false', 'calibrated = false\nheight_cm = 300.0'), "height_cm"),
    ("human", ("n_samples = 4", "n_samples = 4\nworkers = 2"), "unknown key"),
    ("elephant", ("youngs_modulus_Pa = 1.0e6", "youngs_modulus_Pa = -1.0e6"), "youngs_modulus_Pa"),
    ("elephant", ("[task]", '[parameters.youngs_modulus_base_Pa]\ndist = "fixed"\nvalue = 0.0\n[task]'),
     "youngs_modulus_base_Pa"),
]


def definition(tmp_path, model, edit=None, name="def.toml"):
    text = BASE[model] if edit is None else BASE[model].replace(*edit, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("model, edit, words", BAD)
def test_bad_definitions_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, model, edit, words):
    path = definition(tmp_path, model, edit)
    out = tmp_path / "db"
    for argv in (["sweep", "run", str(path), "--out", str(out)], ["sweep", "show", str(path)]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and words in err and "Traceback" not in err
    assert not out.exists()


def test_bad_flags_exit_2(tmp_path, capsys):
    path = definition(tmp_path, "human")
    assert main(["sweep", "run", str(path), "--out", str(tmp_path / "a"), "--workers", "0"]) == 2
    assert main(["sweep", "run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "b")]) == 2
    assert main(["sweep", "run", str(path), "--out", str(tmp_path / "c"), "--scheduler", "nowhere"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and all(e.startswith("trunklab sweep: error:") for e in errors)
    assert not any((tmp_path / d).exists() for d in "abc")


def test_show_resolves_without_running(tmp_path, capsys):
    path = definition(tmp_path, "elephant")
    assert main(["sweep", "show", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["n_samples"], info["n_conditions"], info["n_rows"]) == (4, 1, 4)
    assert info["parameters"]["bend_force_tip_N"]["swept"] is True
    assert len(info["first_samples"]) == 4 and len(info["first_samples"][0]["force_radial_N"]) == 9
    assert "tip_x_m" in info["columns"]["series"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml"]


def test_run_refuses_an_out_holding_another_sweep(tmp_path, capsys):
    first = definition(tmp_path, "elephant")
    out = tmp_path / "db"
    assert main(["sweep", "run", str(first), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert "content_sha256" in capsys.readouterr().out
    snapshot = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    other = definition(tmp_path, "elephant", ("lo = -300.0", "lo = -200.0"), name="other.toml")
    assert main(["sweep", "run", str(other), "--out", str(out)]) == 2
    assert "different sweep" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == snapshot
    assert main(["sweep", "run", str(first), "--out", str(out), "--resume", "--quiet"]) == 0
