"""The figures the docs quote are the figures the code gives.

Each test reads a number, a name list or a key list out of README.md or docs/*.md (a regex
on one specific line or table row) and compares it with the code, so a doc edited without
the code, or code changed without its doc, fails here. Only cheap figures are checked: model
counts and modes, effect names and ranges, schema version, sweep sizes and ranges, and the
keys of report.json. Slow figures (benchmarks, scorecards) are not.
"""

from __future__ import annotations

import ast
import collections
import re
from pathlib import Path

import pytest

import trunklab

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def read(name: str) -> str:
    return (ROOT / name).read_text(encoding="utf-8")


def search(pattern: str, text: str, what: str) -> re.Match:
    match = re.search(pattern, text, flags=re.S)
    assert match, f"{what}: the docs no longer contain a line matching {pattern!r}"
    return match


def section(text: str, heading: str) -> str:
    """The text under a markdown heading, up to the next heading of the same or higher level."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("#") and line.lstrip("#").strip().startswith(heading):
            level = len(line) - len(line.lstrip("#"))
            out = []
            for later in lines[i + 1:]:
                if later.startswith("#") and len(later) - len(later.lstrip("#")) <= level:
                    break
                out.append(later)
            return "\n".join(out)
    raise AssertionError(f"no heading {heading!r}")


def table_rows(text: str) -> list[list[str]]:
    """The body rows of the markdown tables in ``text`` (header and rule rows dropped)."""
    rows, previous_was_rule = [], False
    lines = [line.strip() for line in text.splitlines()]
    for k, line in enumerate(lines):
        if not line.startswith("|"):
            continue
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip("|"))]
        if all(re.fullmatch(r":?-+:?", c) for c in cells):
            continue
        if k + 1 < len(lines) and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[k + 1]):
            continue  # a header row
        rows.append(cells)
    return rows


def ticked(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


# --------------------------------------------------------------------------- the models


@pytest.fixture(scope="module")
def human_trunk():
    from trunklab.datagen.human import TrunkParameters
    from trunklab.datagen.human.anthropometry import subject_anthropometry

    # Counts do not depend on the calibration: nominal parameters skip it.
    return trunklab.HumanTrunk(subject_anthropometry("P1"), TrunkParameters(), n_modes=20)


@pytest.fixture(scope="module")
def elephant_info():
    from trunklab.datagen.elephant.info import model_info

    return model_info()  # what `trunklab model info elephant --json` prints


def test_human_counts(human_trunk):
    human = read("docs/human.md")
    m = search(r"That makes (\d+) nodes, (\d+) beam elements and (\d+) free DOFs \((\d+) pelvic nodes fixed\)",
               human, "human.md counts")
    n_nodes, n_elements, n_dof, n_fixed = map(int, m.groups())
    assert (human_trunk.n_nodes, human_trunk.n_elements, human_trunk.n_dof) == (n_nodes, n_elements, n_dof)
    assert 6 * (human_trunk.n_nodes - n_fixed) == human_trunk.n_dof

    # The element-group table: every group's count and the two totals.
    groups = collections.Counter(list(human_trunk.element_group))
    totals = {}
    for cells in table_rows(section(human, "The model")):
        head = re.match(r"(skeleton and passive tissue|muscles) \((\d+)", cells[0])
        if head:
            totals[head.group(1)] = int(head.group(2))
            for name, count in re.findall(r"(\w+) \((\d+)\)", cells[1]):
                assert groups[name] == int(count), f"human.md group {name}"
    assert totals["muscles"] == human_trunk.n_muscle_elements
    assert totals["skeleton and passive tissue"] + totals["muscles"] == human_trunk.n_elements
    muscle_per_side = int(search(r"muscles \(\d+, (\d+) per side\)", human, "per side").group(1))
    assert 2 * muscle_per_side == human_trunk.n_muscle_elements

    readme = read("README.md")
    m = search(r"(\d+) muscles; (\d+) beam elements", readme, "README human counts")
    assert (int(m.group(1)), int(m.group(2))) == (human_trunk.n_muscle_elements, human_trunk.n_elements)
    mass = float(search(r"de Leva mass \(about (\d+) kg\)", human, "human mass").group(1))
    assert abs(human_trunk.total_mass_kg - mass) < 0.5


def test_elephant_counts_and_modes(elephant_info):
    import json

    elephant = read("docs/elephant.md")
    line = search(r"`n_nodes` (\d+), `n_dof` (\d+), `n_rods` `(\{[^`]*\})`,\s*`total_mass_kg` ([\d.]+), "
                  r"`length_m` ([\d.]+)", elephant, "elephant.md model info line")
    assert int(line.group(1)) == elephant_info["n_nodes"]
    assert int(line.group(2)) == elephant_info["n_dof"]
    assert json.loads(line.group(3)) == elephant_info["n_rods"]
    assert float(line.group(4)) == pytest.approx(elephant_info["total_mass_kg"])
    assert float(line.group(5)) == pytest.approx(elephant_info["length_m"])

    modes = search(r"`hanging_modes_hz`: ([\d., and]+) Hz", elephant, "elephant modes").group(1)
    quoted = [float(v) for v in re.findall(r"\d+\.\d+", modes)]
    assert len(quoted) == len(elephant_info["hanging_modes_hz"])
    for doc, code in zip(quoted, elephant_info["hanging_modes_hz"]):
        assert abs(doc - code) <= 0.0006, f"elephant.md mode {doc} Hz, code {code:.4f} Hz"
    first = float(search(r"for the first, ([\d.]+) Hz, mode", elephant, "first mode").group(1))
    assert first == pytest.approx(elephant_info["hanging_modes_hz"][0], abs=0.006)
    dt = float(search(r"`stable_dt_s` ([\d.]+)", elephant, "stable step").group(1))
    assert dt == pytest.approx(elephant_info["stable_dt_s"])

    m = search(r"\| nodes / DOF \| (\d+) / (\d+) \(the base section's (\d+) DOF are fixed, (\d+) free\)",
               elephant, "nodes / DOF row")
    assert (int(m.group(1)), int(m.group(2))) == (elephant_info["n_nodes"], elephant_info["n_dof"])
    assert int(m.group(4)) == elephant_info["n_free_dof"] == elephant_info["n_dof"] - int(m.group(3))
    total = int(search(r"Rods \((\d+), axial only", elephant, "rod total").group(1))
    assert total == elephant_info["n_rods_total"]

    # The rod table: one row per kind, counts by family and by kind.
    kinds = elephant_info["n_rods_by_kind"]
    rows = {cells[1].split(" ")[0]: int(cells[2]) for cells in table_rows(elephant)
            if len(cells) >= 3 and cells[0] in ("longitudinal muscle", "radial muscle", "connective")}
    assert rows["dorsal"] == kinds["dorsal"] + kinds["ventral"] + kinds["lateral"]
    assert rows["O"] == kinds["radial"]
    assert rows["ring"] == kinds["ring"]
    assert rows["face"] == kinds["diagonal"]
    assert rows["core"] == kinds["core"]

    m = search(r"It is\s+([\d.]+) ms for the baseline trunk and ([\d.]+) ms undamped", elephant, "time steps")
    from trunklab.datagen.elephant.dynamics import default_time_step

    undamped = default_time_step(trunklab.ElephantTrunk().without_damping())
    assert float(m.group(1)) * 1e-3 == pytest.approx(elephant_info["stable_dt_s"])
    assert float(m.group(2)) * 1e-3 == pytest.approx(undamped)

    readme = read("README.md")
    masses = int(search(r"rod model with (\d+) point masses", readme, "README elephant").group(1))
    assert masses == elephant_info["n_nodes"]


# --------------------------------------------------------------------------- effects


def _effect_class(model: str, name: str):
    return type(trunklab.make_effect(name, 0.0, model=model))


def test_effect_lists_match_the_registry():
    human = {row[0].strip("`"): row for row in table_rows(section(read("docs/human.md"), "Effects ("))
             if row[0].startswith("`")}
    assert sorted(human) == sorted(trunklab.effect_names("human"))
    for name, row in human.items():
        assert float(row[3]) == pytest.approx(_effect_class("human", name).typical), f"typical of {name}"

    elephant = {row[0].strip("`"): row for row in table_rows(section(read("docs/elephant.md"), "Effects ("))
                if row[0].startswith("`")}
    assert sorted(elephant) == sorted(trunklab.effect_names("elephant"))
    for name, row in elephant.items():
        lo, hi = map(float, search(r"in \[([\d.]+), ([\d.]+)\]", row[1], f"range of {name}").groups())
        assert (lo, hi) == tuple(map(float, _effect_class("elephant", name).allowed)), f"range of {name}"

    sweeps = read("docs/sweeps.md")
    m = search(r"Human effects: (.*?)\. Elephant\s+effects: (.*?)\.\n", sweeps, "sweeps.md effect lists")
    assert sorted(ticked(m.group(1))) == sorted(trunklab.effect_names("human"))
    assert sorted(ticked(m.group(2))) == sorted(trunklab.effect_names("elephant"))


# --------------------------------------------------------------------------- formats


def test_schema_version():
    from trunklab.datagen.io.schema import SCHEMA_VERSION

    data_format = read("docs/data_format.md")
    assert search(r"^# Database format \(schema version (\d+)\)", data_format, "title").group(1) == SCHEMA_VERSION
    assert search(r"\| `trunklab\.schema_version` \| `\"(\d+)\"`", data_format, "table").group(1) == SCHEMA_VERSION
    surrogates = read("docs/surrogates.md")
    assert search(r"\(database\s+schema (\d+)\)", surrogates, "surrogates.md").group(1) == SCHEMA_VERSION


def test_shipped_sweep_sizes():
    from trunklab.datagen.commands.sweep import describe_definition

    rows = [r for r in table_rows(section(read("docs/sweeps.md"), "Shipped definitions")) if r[0].startswith("`sweeps/")]
    assert len(rows) == len(list((ROOT / "sweeps").glob("*.toml")))
    for path, model, _what, n_rows in rows:
        info = describe_definition(str(ROOT / path.strip("`")), first=0)
        assert info["model"] == model and info["n_rows"] == int(n_rows), path


def _interval(text: str):
    m = search(r"([\[(])\s*(-?[\d.e+]+),\s*(-?[\d.e+]+)\s*([\])])", text, f"interval in {text!r}")
    return m.group(1), float(m.group(2)), float(m.group(3)), m.group(4)


@pytest.mark.parametrize("model, heading", [("human", "Human model"), ("elephant", "Elephant model")])
def test_sweep_parameter_ranges(model, heading):
    from trunklab.sweeps.adapters import get_adapter

    specs = get_adapter(model).parameter_specs()
    rows = [r for r in table_rows(section(section(read("docs/sweeps.md"), heading), "Inputs (parameters)"))
            if r[0].startswith("`")]
    checked = 0
    for name, _unit, physical, _default in rows:
        name = name.strip("`")
        if name == "effect_NAME" or specs[name].choices:
            continue
        assert _interval(physical) == _interval(specs[name].range_text()), f"range of {name}"
        checked += 1
    assert checked >= 6


# --------------------------------------------------------------------------- report.json


def _parse(module: str) -> ast.Module:
    return ast.parse((ROOT / module).read_text(encoding="utf-8"))


def _functions(tree: ast.AST) -> dict[str, ast.FunctionDef]:
    return {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


def _returned_keys(function: ast.FunctionDef, functions: dict) -> set[str]:
    keys = set()
    for node in ast.walk(function):
        if isinstance(node, ast.Return) and isinstance(node.value, ast.Dict):
            keys |= _dict_keys(node.value, functions)
    return keys


def _dict_keys(node: ast.Dict, functions: dict) -> set[str]:
    """The string keys of a dict display; ``**helper(...)`` adds the keys helper returns.
    Other ``**`` entries (``**self.extra``) are the families' own keys, read separately."""
    keys = set()
    for key, value in zip(node.keys, node.values):
        if key is None:
            if isinstance(value, ast.Call):
                func = value.func
                name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
                if name in functions:
                    keys |= _returned_keys(functions[name], functions)
        elif isinstance(key, ast.Constant) and isinstance(key.value, str):
            keys.add(key.value)
    return {k for k in keys if not k.startswith("_")}


def _method_keys(tree: ast.Module, class_name: str | None, method: str) -> set[str]:
    scope = tree
    if class_name is not None:
        scope = next(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef) and n.name == class_name)
    functions = _functions(tree)
    found = [n for n in ast.walk(scope) if isinstance(n, ast.FunctionDef) and n.name == method]
    assert found, f"no {method} in {class_name or 'module'}"
    return set().union(*(_returned_keys(f, functions) for f in found))


def _is_baseline(node: ast.AST) -> bool:
    return (isinstance(node, ast.Name) and node.id == "baseline") or (
        isinstance(node, ast.Attribute) and node.attr == "baseline")


def written_keys(family_module: str) -> dict[str, set[str]]:
    """The keys a diagnosis writes to report.json, read from the source: the shared
    objects (``core.assemble_report``, ``outcome.CandidateOutcome`` / ``WithEffect``
    ``to_json``), the entries ``run.diagnose`` adds, and the family's own keys
    (``report_keys``, ``candidate_fields``, ``WithEffect(extra=...)``, its baseline dict)."""
    core, outcome, run = _parse("datagen/diagnosis/core.py"), _parse("datagen/diagnosis/outcome.py"), \
        _parse("datagen/diagnosis/run.py")
    family = _parse(family_module)
    functions = _functions(family)
    top = _method_keys(core, None, "assemble_report") | _method_keys(family, None, "report_keys")
    # Entries added to the report after the core: run.diagnose's, and the human loop's steps
    # (stepwise.py, called from loop.run_loop).
    added = [(run, "result"), (family, "report")] + ([(_parse("datagen/diagnosis/stepwise.py"), "report")]
                                                     if family_module.endswith("/loop.py") else [])
    for tree, name in added:
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    if isinstance(target, ast.Subscript) and isinstance(target.value, ast.Name) \
                            and target.value.id == name and isinstance(target.slice, ast.Constant) \
                            and target.slice.value not in ("missing_effect", "with_effect") \
                            and not target.slice.value.startswith("_"):  # private, stripped
                        top.add(target.slice.value)
    ranking = _method_keys(outcome, "CandidateOutcome", "to_json") | _method_keys(family, None, "candidate_fields")
    with_effect = _method_keys(outcome, "WithEffect", "to_json")
    baseline = set()
    for node in ast.walk(family):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "WithEffect":
            for kw in node.keywords:
                if kw.arg == "extra" and isinstance(kw.value, ast.Dict):
                    with_effect |= _dict_keys(kw.value, functions)
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict) and any(map(_is_baseline, node.targets)):
            baseline |= _dict_keys(node.value, functions)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "update" \
                and _is_baseline(node.func.value) and node.args and isinstance(node.args[0], ast.Dict):
            baseline |= _dict_keys(node.args[0], functions)
    return {"top level": top, "`baseline`": baseline, "`ranking[]`": ranking, "`with_effect`": with_effect}


def documented_keys() -> dict[str, dict[str, set[str]]]:
    rows = table_rows(section(read("docs/diagnosis.md"), "`report.json`"))
    documented = {"human": {}, "elephant": {}}
    for obj, both, human_only, elephant_only in rows:
        documented["human"][obj] = set(ticked(both)) | set(ticked(human_only))
        documented["elephant"][obj] = set(ticked(both)) | set(ticked(elephant_only))
    return documented


@pytest.mark.parametrize("model, module", [("human", "datagen/diagnosis/loop.py"),
                                           ("elephant", "datagen/diagnosis/elephant_loop.py")])
def test_report_json_keys(model, module):
    documented = documented_keys()[model]
    written = written_keys(module)
    assert set(documented) == set(written)
    for obj, keys in written.items():
        assert keys, f"no {obj} keys found in {module}"
        assert documented[obj] == keys, (
            f"{model} report.json {obj}: documented only {sorted(documented[obj] - keys)}, "
            f"written only {sorted(keys - documented[obj])}")


# --------------------------------------------------------------------------- commands and imports


def test_module_paths_in_the_docs_exist():
    import importlib.util

    texts = [read("README.md")] + [p.read_text(encoding="utf-8") for p in sorted(DOCS.glob("*.md"))]
    modules = {m for text in texts for m in re.findall(r"python -m (trunklab[\w.]*)", text)}
    assert modules
    for module in modules:
        assert importlib.util.find_spec(module) is not None, f"python -m {module}: no such module"


def test_make_effect_is_where_human_md_says():
    human = read("docs/human.md")
    assert "from trunklab import make_effect" in human
    from trunklab import make_effect  # noqa: F401
    from trunklab.effects import make_effect as again  # noqa: F401
