"""Demo step: plant a hidden effect in synthetic measurements, diagnose them blind.

Contract: ``diagnosis_step(model)`` returns a step that writes synthetic measurements of
``model`` with the effect of ``HIDDEN[model]`` (realistic noise, the demo's seed; for the
human model the protocol of ``HUMAN_PROTOCOL``) to
``DIR/diagnosis/<model>/measurements.csv`` (the truth goes to a separate ``.truth.json``),
runs the diagnosis on the measurement file alone into the same folder, and reports the
relative RMS error before and after the found effect, with whether the planted effect was
named. The diagnosis' own recording is merged into the demo recording, so ``demo.rrd`` shows
measured against model before and after, and the residuals by segment.

A wrong or missing answer is reported as such (``found_planted_effect: false``); it is not a
failure of the step, because the step's job is to run the diagnosis and show the result.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from trunklab.datagen.demo.report import MARKDOWN_KEY
from trunklab.datagen.demo.steps import DemoContext

# Strengths well inside each effect's documented range, strong enough to be material.
HIDDEN = {"human": "stiffness_softening=0.4", "elephant": "stiffness_gradient=0.5"}
# The human protocol of the synthetic measurements. The shipped one copies seed 000 (five
# force levels, 2 kHz for 2 s); the demo samples slower (the trunk's modes of interest lie
# below 20 Hz, so 250-500 Hz resolves them) and, with --quick, keeps three levels, which
# still leaves one level held out between two fitted ones.
HUMAN_PROTOCOL = {"quick": {"force_levels_N": (60.0, 100.0, 140.0), "sample_rate_hz": 250.0},
                  "full": {"force_levels_N": (60.0, 80.0, 100.0, 120.0, 140.0), "sample_rate_hz": 500.0}}


# Four reaches of 1-1.4 s (the fourth held out), as in the elephant diagnosis tests: each
# reach's forces are fitted by forward simulation, so reaches are what a diagnosis costs.
ELEPHANT_TRIALS = {"n_trials": 4, "duration_range_s": (1.0, 1.4)}


def _human_options(quick: bool) -> dict:
    from trunklab.datagen.measurements.synth_human import HumanProtocol

    return {"protocol": HumanProtocol(**HUMAN_PROTOCOL["quick" if quick else "full"])}


SYNTH_OPTIONS = {"human": _human_options, "elephant": lambda quick: dict(ELEPHANT_TRIALS)}


def _synth_options(model: str, quick: bool) -> dict:
    return SYNTH_OPTIONS[model](quick)


def _error_png(path: Path, model: str, errors: dict, effect: str | None) -> Path:
    """Grouped bars: relative RMS error on fitted and held-out trials, before and after."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.4, 3.0), dpi=110)
    groups = ("fitted", "held out")
    x = np.arange(len(groups))
    for k, (label, color) in enumerate((("baseline", "#d62728"), (f"+ {effect}", "#2ca02c"))):
        values = [errors.get((label == "baseline", g)) for g in groups]
        if any(v is None for v in values):
            continue
        ax.bar(x + (k - 0.5) * 0.38, values, 0.38, label=label, color=color)
    ax.set_xticks(x, groups)
    ax.set_yscale("log")  # the fall is often tenfold or more: both bars stay readable
    ax.set_ylabel("relative RMS error")
    ax.set_title(f"{model}: error before and after")
    ax.legend(fontsize="small", loc="upper right", framealpha=0.9)
    ax.margins(y=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _merge_recording(ctx: DemoContext, path: Path) -> bool:
    """Copy a finished recording's chunks into the demo stream (same entity paths)."""
    if not path.is_file():
        return False
    import rerun as rr
    from rerun.chunk import RrdReader

    chunks = [c for c in RrdReader(str(path)).stream().to_chunks()
              if not c.entity_path.startswith("/__properties")]
    rr.send_chunks(chunks, recording=ctx.stream)
    return True


def diagnosis_step(model: str):
    def step(ctx: DemoContext) -> dict:
        from trunklab.datagen.diagnosis.run import diagnose
        from trunklab.datagen.measurements.synthesize import synthesize, truth_path

        folder = ctx.out_dir / "diagnosis" / model
        measurements = synthesize(model, HIDDEN[model], None, ctx.seed, folder / "measurements.csv",
                                  **_synth_options(model, ctx.quick))
        truth = json.loads(truth_path(measurements).read_text())
        report = diagnose(model, measurements, folder, progress=ctx.progress)
        with_effect = report.get("with_effect") or {}
        before = report["baseline"]["error"]
        after = with_effect.get("error")
        planted = HIDDEN[model].split("=")[0]
        errors = {(True, "fitted"): before, (True, "held out"): report["baseline"].get("heldout_error"),
                  (False, "fitted"): after, (False, "held out"): with_effect.get("heldout_error")}
        figure = _error_png(ctx.out_dir / f"diagnosis_{model}.png", model, errors, report.get("missing_effect"))
        ctx.figures.append((f"{model} diagnosis: relative RMS error, baseline and with the found effect", figure))
        for name, caption in (("signals.png", "measured against model"),
                              ("residual_map.png", "where the baseline misses")):
            if (folder / name).is_file():
                ctx.figures.append((f"{model} diagnosis: {caption}", folder / name))
        merged = _merge_recording(ctx, folder / "diagnosis.rrd")
        true_strength = truth.get("strength")
        fmt = lambda x: "-" if x is None else f"{x:.4g}"  # noqa: E731
        table = [
            f"Planted: `{HIDDEN[model]}`; found: `{report.get('missing_effect')}`"
            + (f" at strength {fmt(with_effect.get('strength'))} (95% CI {fmt((with_effect.get('ci95') or [None])[0])}"
               f" to {fmt((with_effect.get('ci95') or [None, None])[1])}; true {fmt(true_strength)})" if with_effect else ""),
            "", "| relative RMS error | baseline | with the found effect |", "|---|---|---|",
            f"| fitted trials | {fmt(before)} | {fmt(after)} |",
            f"| held-out trials | {fmt(report['baseline'].get('heldout_error'))} | {fmt(with_effect.get('heldout_error'))} |",
        ]
        return {
            MARKDOWN_KEY: table,
            "hidden": HIDDEN[model],
            "truth_file": str(truth_path(measurements)),
            "truth": truth.get("hidden", truth.get("effect")),
            "missing_effect": report.get("missing_effect"),
            "found_planted_effect": report.get("missing_effect") == planted,
            "strength": with_effect.get("strength"),
            "ci95": with_effect.get("ci95"),
            "error_before": before,
            "error_after": after,
            "heldout_error_before": report["baseline"].get("heldout_error"),
            "heldout_error_after": with_effect.get("heldout_error"),
            "ranking": [(r["effect"], r.get("score")) for r in report.get("ranking", [])],
            "report": str(folder / "report.md"),
            "recording_merged": merged,
        }

    return step
