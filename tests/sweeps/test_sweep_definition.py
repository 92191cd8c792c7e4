"""Definition loading: every malformed file fails with one message naming file and key."""

import textwrap

import pytest
from sweep_toy_adapter import ToyAdapter

from trunklab.datagen.errors import InputError
from trunklab.sweeps.definition import load_definition

GOOD = """
[sweep]
model = "human"
n_samples = 8
[parameters.stiffness_N_per_m]
dist = "uniform"
lo = 2000.0
hi = 6000.0
[parameters.damping_ratio]
dist = "normal"
mean = 0.2
std = 0.02
[parameters.mass_kg]
dist = "fixed"
value = 15.0
[task]
force_levels_N = [90, 100]
"""


def write(tmp_path, text, name="def.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_good_definition_resolves_defaults(tmp_path):
    d = load_definition(write(tmp_path, GOOD), adapter=ToyAdapter())
    assert (d.n_samples, d.seed, d.sampler, d.shard_size, d.name) == (8, 0, "sobol", 16, "def")
    assert d.swept == ["stiffness_N_per_m", "damping_ratio"]
    assert d.task["force_levels_N"] == (90.0, 100.0)


@pytest.mark.parametrize(
    "edit, where, words",
    [
        (("n_samples = 8", "n_samples = 8\ncolour = 1"), "sweep.colour", "unknown key"),
        (('dist = "normal"', 'dist = "gamma"'), "parameters.damping_ratio.dist", "unknown distribution"),
        (("lo = 2000.0", "lo = 7000.0"), "parameters.stiffness_N_per_m.lo", "lo must be < hi"),
        (("n_samples = 8", "n_samples = 0"), "sweep.n_samples", ">= 1"),
        (("lo = 2000.0", "lo = -10.0"), "parameters.stiffness_N_per_m", "physical range"),
        (("mean = 0.2", "mean = 0.95"), "parameters.damping_ratio", "physical range"),
        (("value = 15.0", "value = 15.0\nscale = 2"), "parameters.mass_kg.scale", "unknown key"),
        (("[parameters.mass_kg]", "[parameters.youngs_modulus]"), "parameters.youngs_modulus",
         "unknown parameter"),
        (('model = "human"', 'model = "horse"'), "sweep.model", "not one of"),
        (("n_samples = 8", 'n_samples = "8"'), "sweep.n_samples", "integer"),
        (("[task]", "[tasks]"), "tasks", "unknown key"),
    ],
)
def test_bad_definition_names_file_and_key(tmp_path, edit, where, words):
    path = write(tmp_path, GOOD.replace(*edit, 1))
    with pytest.raises(InputError) as info:
        load_definition(path, adapter=ToyAdapter())
    message = str(info.value)
    assert message.startswith("def.toml: ") and where in message and words in message
    assert "\n" not in message


def test_broken_toml_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not valid TOML"):
        load_definition(write(tmp_path, GOOD + "\n[sweep\n"), adapter=ToyAdapter())


def test_expressions_are_data_not_code(tmp_path):
    # A string where a number belongs is rejected, never evaluated.
    text = GOOD.replace("hi = 6000.0", 'hi = "__import__(\'os\').getcwd()"')
    with pytest.raises(InputError, match="expected a number"):
        load_definition(write(tmp_path, text), adapter=ToyAdapter())


def test_correlations_are_checked(tmp_path):
    text = GOOD + '[[correlations]]\nbetween = ["stiffness_N_per_m", "mass_kg"]\nrho = 0.5\n'
    with pytest.raises(InputError, match="correlations\\[0\\].between.*not a swept"):
        load_definition(write(tmp_path, text), adapter=ToyAdapter())
    text = GOOD + '[[correlations]]\nbetween = ["stiffness_N_per_m", "damping_ratio"]\nrho = 1.5\n'
    with pytest.raises(InputError, match="rho"):
        load_definition(write(tmp_path, text), adapter=ToyAdapter())


def test_saltelli_needs_independent_inputs_and_power_of_two(tmp_path):
    text = GOOD.replace("n_samples = 8", 'n_samples = 6\nsampler = "saltelli"')
    with pytest.raises(InputError, match="power of 2"):
        load_definition(write(tmp_path, text), adapter=ToyAdapter())
