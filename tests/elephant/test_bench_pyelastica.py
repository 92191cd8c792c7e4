"""``ratios.rod_vs_pyelastica`` in ``trunklab bench``: found with its accuracy check, and a peer that
is not installed is reported as skipped, not as a missing figure (the timing itself is the
bench's, not the suite's)."""

from __future__ import annotations

import builtins
import sys
import types

from trunklab.datagen.commands.bench import run_benches


def _fake(monkeypatch, entry):
    module = types.ModuleType("fakeelephant.bench")
    module.run = lambda quick: {"forward": {}, "rod_vs_pyelastica": entry}
    monkeypatch.setitem(sys.modules, "fakeelephant.bench", module)
    monkeypatch.setitem(__import__("trunklab.datagen.commands.bench", fromlist=["x"]).RATIO_SOURCES,
                        "rod_vs_pyelastica", "fakeelephant.bench")


def test_the_ratio_and_its_accuracy_check_are_collected(monkeypatch):
    _fake(monkeypatch, {"speedup": 60.0, "speedup_single_trajectory": 11.0,
                        "accuracy": {"static": {"tip_max_gap_m": 0.1}, "reach": {"tip_max_gap_m": 0.15}}})
    document = run_benches(True, ("fakeelephant.bench",))
    entry = document["ratios"]["rod_vs_pyelastica"]
    assert entry["speedup"] == 60.0 and entry["accuracy"]["static"]["tip_max_gap_m"] == 0.1
    assert "rod_vs_pyelastica" not in document["unmeasured"]


def test_without_pyelastica_the_entry_is_skipped_and_not_unmeasured(monkeypatch):
    from trunklab.bench.elephant_pyelastica import rod_vs_pyelastica

    real_import = builtins.__import__

    def no_elastica(name, *args, **kwargs):
        if name == "elastica" or name.startswith("elastica."):
            raise ImportError("no elastica here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_elastica)
    entry = rod_vs_pyelastica(True)
    monkeypatch.setattr(builtins, "__import__", real_import)
    assert entry["speedup"] is None and entry["status"] == "skipped" and "peers" in entry["reason"]
    _fake(monkeypatch, entry)
    document = run_benches(True, ("fakeelephant.bench",))
    assert document["ratios"]["rod_vs_pyelastica"]["status"] == "skipped"
    assert "rod_vs_pyelastica" not in document["unmeasured"]
