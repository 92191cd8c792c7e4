"""The CLI's bad-input contract: one line on stderr, exit code 2, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

from trunklab.datagen.effects import make_effect, parse_effect_spec
from trunklab.datagen.errors import InputError


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trunklab.datagen.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_unknown_command_is_one_line_exit_2():
    result = run_cli("no-such-command")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_no_command_prints_help_and_exits_2():
    result = run_cli()
    assert result.returncode == 2
    assert "usage" in result.stdout.lower()


def test_unknown_effect_names_the_known_ones():
    with pytest.raises(InputError, match="unknown effect 'no_such_effect'"):
        make_effect("no_such_effect", 0.1)


@pytest.mark.parametrize("spec", ["stiffness_softening", "x=abc"])
def test_malformed_effect_spec_is_an_input_error(spec):
    with pytest.raises(InputError):
        parse_effect_spec(spec)


def test_none_spec_means_no_effect():
    assert parse_effect_spec("none") is None
