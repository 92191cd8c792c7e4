"""``trunklab bench`` collects ratios from package benches and never invents missing ones."""

from __future__ import annotations

import sys
import types

from trunklab.datagen.cli import main
from trunklab.datagen.commands.bench import normalise_ratio, run_benches


def _fake_bench(monkeypatch, name, result=None, error=None):
    module = types.ModuleType(name)

    def run(quick):
        if error:
            raise error
        return result

    module.run = run
    monkeypatch.setitem(sys.modules, name, module)


def test_ratios_are_found_nested_and_missing_ones_stay_missing(monkeypatch):
    _fake_bench(monkeypatch, "fakehuman.bench", {"ratios": {"modal_vs_full_newmark": {
        "speedup": 12.5, "max_rel_error": 3e-9, "modal_s": 0.01, "full_s": 0.125}}})
    _fake_bench(monkeypatch, "fakebroken.bench", error=RuntimeError("boom"))
    document = run_benches(True, ("fakehuman.bench", "fakebroken.bench", "nonexistentpkg.bench"))
    modal = document["ratios"]["modal_vs_full_newmark"]
    assert modal["speedup"] == 12.5 and modal["accuracy"] == {"max_rel_error": 3e-9}
    assert modal["source"] == "fakehuman.bench"
    assert document["ratios"]["surrogate_vs_physics"] == {"speedup": None, "accuracy": None, "status": "missing"}
    assert document["packages"]["fakebroken.bench"]["status"] == "failed"
    assert document["packages"]["nonexistentpkg.bench"]["status"] == "missing"
    assert document["machine"]["python"] and "numpy" in document["machine"]["versions"]


def test_normalise_ratio_accepts_plain_numbers_and_explicit_accuracy():
    assert normalise_ratio(3.0) == {"speedup": 3.0, "accuracy": None}
    entry = normalise_ratio({"ratio": 40.0, "accuracy": {"tip_rmse_m": 1e-4}})
    assert entry["speedup"] == 40.0 and entry["accuracy"] == {"tip_rmse_m": 1e-4}


def test_cli_rejects_unknown_modules_and_unwritable_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--only", "nope.bench", "--json", str(out)]) == 2
    assert "--only" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["bench", "--json", str(blocker / "out.json")]) == 2


def test_aliased_figures_are_mapped_with_their_accuracy(monkeypatch):
    _fake_bench(monkeypatch, "trunklab.bench.elephant", {"forward": {
        "speedup_batch_large_vs_solve_ivp": 80.0, "tip_max_gap_vs_solve_ivp_m": 2e-4,
        "speedup_batch1_vs_solve_ivp": 9.0}})
    document = run_benches(True, ("trunklab.bench.elephant",))
    rod = document["ratios"]["batched_rod_vs_solve_ivp"]
    assert rod["speedup"] == 80.0 and rod["accuracy"] == {"tip_max_gap_vs_solve_ivp_m": 2e-4}
    assert rod["speedup_batch1_vs_solve_ivp"] == 9.0
    assert document["ratios"]["dpp_vs_rebuilt_cvxpy"]["status"] == "missing"
