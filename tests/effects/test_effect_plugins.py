"""User plug-in effects: looked up by name, class or "module:Class", loaded from files,
modules and entry points, and imported by every sweep worker, a Dask worker process included."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from trunklab.datagen.effects import base, plugins
from trunklab.datagen.errors import InputError
from trunklab.effects import HumanEffect, effect_names, load_plugins, make_effect

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "plugins"
HUMAN_PLUGIN = EXAMPLES / "human_exponential_stiffening.py"
ELEPHANT_PLUGIN = EXAMPLES / "elephant_ventral_softening.py"


def test_make_effect_takes_a_name_a_class_or_a_module_path():
    by_name = make_effect("quadratic_damping", 100.0)
    from trunklab.datagen.effects.human import QuadraticDamping

    assert make_effect(QuadraticDamping, 100.0) == by_name
    assert make_effect("trunklab.datagen.effects.human:QuadraticDamping", 100.0) == by_name
    with pytest.raises(InputError, match="not a named trunklab effect"):
        make_effect("trunklab.datagen.effects.human:HumanEffectContext")
    with pytest.raises(InputError, match="no 'Nope'"):
        make_effect("trunklab.datagen.effects.human:Nope")
    with pytest.raises(InputError, match="not a human one"):
        make_effect("stiffness_gradient", 0.1, model="human")


def test_a_plugin_file_registers_its_effect_once_and_it_becomes_a_candidate():
    names = load_plugins([str(HUMAN_PLUGIN)])
    assert load_plugins([str(HUMAN_PLUGIN)]) == names  # the same module, not a second copy
    assert "exponential_stiffening" in effect_names("human")
    assert "exponential_stiffening" in base.diagnosis_candidates("human")
    effect = make_effect("exponential_stiffening", 0.3, model="human")
    assert isinstance(effect, HumanEffect)
    with pytest.raises(InputError, match="outside its physical range"):
        make_effect("exponential_stiffening", -1.0)


def test_bad_plugins_are_one_line_input_errors(tmp_path):
    broken = tmp_path / "broken_effect.py"
    broken.write_text("raise ValueError('no such tissue')\n")
    with pytest.raises(InputError, match="importing it failed: ValueError: no such tissue"):
        load_plugins([str(broken)])
    with pytest.raises(InputError, match="no such Python file"):
        load_plugins([str(tmp_path / "missing.py")])
    with pytest.raises(InputError, match="no module named 'no_such_effects_module'"):
        load_plugins(["no_such_effects_module"])
    clash = tmp_path / "clash.py"
    clash.write_text(textwrap.dedent("""
        from dataclasses import dataclass
        from typing import ClassVar
        from trunklab.effects import HumanEffect

        @dataclass(frozen=True)
        class Impostor(HumanEffect):
            name: ClassVar[str] = "quadratic_damping"
    """))
    with pytest.raises(InputError, match="is taken by trunklab.datagen.effects.human:QuadraticDamping"):
        load_plugins([str(clash)])


def test_entry_points_of_installed_distributions_are_discovered(tmp_path, monkeypatch):
    """A distribution on the path that declares a ``trunklab.effects`` entry point (its
    dist-info as pip writes it) makes its effect known without any import by the user."""
    (tmp_path / "lab_effects.py").write_text(textwrap.dedent("""
        from dataclasses import dataclass
        from typing import ClassVar
        from trunklab.effects import HumanEffect

        @dataclass(frozen=True)
        class PadCreep(HumanEffect):
            name: ClassVar[str] = "pad_creep_from_entry_point"
            typical: ClassVar[float] = 1.0

            def force(self, strength, u, v, context):
                return strength * v
    """))
    info = tmp_path / "lab_effects-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lab-effects\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[trunklab.effects]\npad = lab_effects\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "_ENTRY_POINTS_LOADED", False)
    assert "pad_creep_from_entry_point" in effect_names("human")
    monkeypatch.delitem(base._REGISTRY, "pad_creep_from_entry_point")


def test_a_definition_plugin_reaches_dask_worker_processes(tmp_path):
    """``[plugins]`` names a file beside the definition; the sweep's effect column is one of
    its effects, computed by two Dask worker processes that never imported it before, and
    the data are the same as in this process."""
    from distributed import LocalCluster

    from trunklab.datagen.io.dataset import content_sha256, read_table
    from trunklab.sweeps import run_sweep

    # A copy under its own name: the same name from a second file is refused (tested above).
    (tmp_path / "plugin.py").write_text(HUMAN_PLUGIN.read_text().replace('"exponential_stiffening"', '"swept_stiffening"'))
    definition = tmp_path / "plugged.toml"
    definition.write_text(textwrap.dedent("""
        [sweep]
        name = "plugged"
        model = "human"
        n_samples = 4
        shard_size = 2

        [plugins]
        modules = ["plugin.py"]

        [base]
        subject = "P1"
        calibrated = false

        [parameters.effect_swept_stiffening]
        dist = "uniform"
        lo = 0.0
        hi = 0.5

        [task]
        force_levels_N = [100.0]
        duration_s = 2.0
        sample_rate_Hz = 1000.0
    """))
    serial = run_sweep(definition, tmp_path / "serial", progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=40) as cluster:
        dask = run_sweep(definition, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    table = read_table(dask).to_pandas()
    assert (table["status"] == "ok").all()
    assert table["effect_swept_stiffening"].between(0.0, 0.5).all()
    assert table["effect_swept_stiffening"].nunique() == 4
    assert content_sha256(serial) == content_sha256(dask)


def test_cli_effects_option_loads_before_the_hidden_effect_is_read(tmp_path):
    out = tmp_path / "m.csv"
    result = subprocess.run(
        [sys.executable, "-m", "trunklab.datagen.cli", "synth", "human", "--effects", str(HUMAN_PLUGIN),
         "--hidden", "exponential_stiffening=0.2", "--seed", "0", "--out", str(out)],
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert out.exists()
    missing = subprocess.run(
        [sys.executable, "-m", "trunklab.datagen.cli", "synth", "human",
         "--hidden", "exponential_stiffening=0.2", "--seed", "0", "--out", str(tmp_path / "n.csv")],
        capture_output=True, text=True, timeout=300)
    assert missing.returncode == 2
    assert len(missing.stderr.strip().splitlines()) == 1
    assert "unknown effect 'exponential_stiffening'" in missing.stderr
