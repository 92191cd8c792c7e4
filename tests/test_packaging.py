"""One import namespace: the wheel installs ``trunklab/`` and its dist-info and nothing else;
``import trunklab`` is cheap and its public names resolve; provenance finds the commit of
an editable install from the installed metadata."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import trunklab

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory) -> list[str]:
    out = tmp_path_factory.mktemp("wheel")
    # No build isolation: the installed setuptools builds it, so the test needs no network.
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(out), str(ROOT)], check=True, capture_output=True, timeout=300)
    (wheel,) = out.glob("trunklab-*.whl")
    return zipfile.ZipFile(wheel).namelist()


def test_the_wheel_holds_only_the_trunklab_namespace(wheel_names):
    tops = {name.split("/")[0] for name in wheel_names}
    version = importlib.metadata.version("trunklab")
    assert tops == {"trunklab", f"trunklab-{version}.dist-info"}
    for shipped in ("trunklab/__init__.py", "trunklab/effects/testing.py", "trunklab/datagen/cli.py",
                    "trunklab/sweeps/runner.py", "trunklab/surrogates/train.py",
                    "trunklab/sweeps/quickstart.toml", "trunklab/sweeps/human_population.toml",
                    "trunklab/datasets/experimental/human_trunk_table2.csv"):
        assert shipped in wheel_names, shipped
    for folder in ("datagen", "sweeps", "surrogates", "datasets"):
        source = {p.relative_to(ROOT / folder).as_posix() for p in (ROOT / folder).rglob("*.py")
                  if "__pycache__" not in p.parts}
        packed = {n[len(f"trunklab/{folder}/"):] for n in wheel_names if n.startswith(f"trunklab/{folder}/")}
        assert source <= packed, sorted(source - packed)[:5]


def test_the_console_script_points_into_the_namespace(wheel_names, tmp_path):
    entry = next(n for n in wheel_names if n.endswith("entry_points.txt"))
    assert entry.endswith(".dist-info/entry_points.txt")
    scripts = importlib.metadata.distribution("trunklab").entry_points.select(group="console_scripts")
    assert [e.value for e in scripts if e.name == "trunklab"] == ["trunklab.datagen.cli:main"]


def test_version_comes_from_the_installed_metadata():
    assert trunklab.__version__ == importlib.metadata.version("trunklab")


def test_import_is_cheap_and_every_public_name_resolves():
    code = "import sys, trunklab; print([m for m in ('torch', 'cvxpy', 'rerun', 'dask') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == ["[]"]
    assert [n for n in trunklab.__all__ if not hasattr(trunklab, n)] == []


def test_provenance_finds_the_commit_of_the_editable_source_tree():
    from trunklab.datagen.io.provenance import git_commit, source_tree

    tree = source_tree()
    if tree is None:
        pytest.skip("trunklab is not an editable install here")
    assert tree.resolve() == ROOT
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("the source tree is not a git checkout")
    assert git_commit() == head.stdout.strip()


def test_every_family_names_what_is_registered_for_it():
    """The model families are the one lookup: their surrogates are the registered ones, their
    sweep adapters and effect bases resolve, and the CLI offers exactly the families."""
    from trunklab.datagen.cli import build_parser
    from trunklab.datagen.families import FAMILIES
    from trunklab.surrogates.models.base import _BUILDERS, surrogate_names
    from trunklab.sweeps.adapters import Adapter

    surrogate_names()  # loads the registry
    for name, family in FAMILIES.items():
        assert sorted(family.surrogates) == sorted(n for n, (m, _) in _BUILDERS.items() if m == name)
        assert isinstance(family.resolve("sweep_adapter")(), Adapter)
        assert family.resolve("effect_base").model == name
        assert callable(family.resolve("diagnose")) and callable(family.resolve("synthesise"))
    parser = build_parser()
    synth = parser._subparsers._group_actions[0].choices["synth"]
    model = next(a for a in synth._actions if a.dest == "model")
    assert tuple(model.choices) == tuple(FAMILIES)
