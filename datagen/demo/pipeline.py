"""``run_demo(out_dir, quick, ...)``: the main job end to end, on embedded defaults.

Contract: the steps run in order — the human validation against the experimental table
(which calibrates the subject the later steps use), the quickstart sweep of each model into
Parquet, a small surrogate per model, the elephant validation against the stereotypical laws,
the 3D trunk views, and a hidden-effect diagnosis (human; the full run also diagnoses
elephant backbones) — each writing under ``out_dir``
and into one recording, ``out_dir/demo.rrd``. ``out_dir/report.md`` and ``demo.json`` are
written at the end whatever happened. The return value is the exit code: 0 when every step
ran, 1 when one failed or was skipped, 2 when ``--spawn`` found no viewer or ``--connect``
reached none (the files are written anyway). An ``out_dir`` that cannot be written raises ``InputError`` before any work.
No server, GPU or network is used.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from trunklab.datagen.demo.steps import DemoContext, run_step
from trunklab.datagen.errors import InputError

MARKER = ".trunklab-demo"
OWN_FOLDERS = ("db", "surrogates", "diagnosis", "definitions", "validation")


def _prepare(out_dir: Path) -> Path:
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write_probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"--out {out_dir}: cannot write there ({exc.strerror or exc})") from None
    if (out_dir / MARKER).exists():
        # An earlier demo's outputs: a sweep refuses a folder holding another sweep, so the
        # demo clears what it wrote itself (and nothing else) to start each run clean.
        for name in OWN_FOLDERS:
            shutil.rmtree(out_dir / name, ignore_errors=True)
    elif any((out_dir / name).exists() for name in OWN_FOLDERS):
        raise InputError(f"--out {out_dir}: holds files the demo would overwrite; choose another --out")
    (out_dir / MARKER).write_text("written by trunklab demo\n")
    return out_dir


def plan(quick: bool):
    """The steps as (name, title, function, needs)."""
    from trunklab.datagen.demo.diagnosis_step import diagnosis_step
    from trunklab.datagen.demo.surrogate_step import surrogate_step
    from trunklab.datagen.demo.sweep_step import sweep_step
    from trunklab.datagen.demo.trunk_step import trunk_views_step
    from trunklab.datagen.demo.validate_step import validate_elephant_step, validate_human_step

    steps = [
        # First: it calibrates subject P1, and the sweep (whose forked workers inherit the
        # cache), the synthetic measurements and the 3D view all reuse that calibration.
        ("validate_human", "validation: human calibration against Table 2", validate_human_step, ()),
        ("sweep_human", "quickstart sweep: human FE model", sweep_step("human"), ()),
        ("sweep_elephant", "quickstart sweep: elephant rod model", sweep_step("elephant"), ()),
        ("surrogate_human", "surrogate: human-forward", surrogate_step("human-forward", "human"), ("sweep_human",)),
        ("surrogate_elephant", "surrogate: elephant-forward", surrogate_step("elephant-forward", "elephant"),
         ("sweep_elephant",)),
        ("validate_elephant", "validation: elephant stereotypical laws", validate_elephant_step, ()),
        # After the human validation, so the FE view shows the calibrated subject.
        ("trunk_views", "3D trunk views (FE nodes and elements, rods by active force)", trunk_views_step, ()),
        ("diagnosis_human", "hidden-effect diagnosis: human", diagnosis_step("human"), ()),
    ]
    if not quick:
        # A minute of rod-model runs even on four short reaches: the full demo only.
        steps.append(("diagnosis_elephant", "hidden-effect diagnosis: elephant", diagnosis_step("elephant"), ()))
    return steps


def run_demo(out_dir: Path, quick: bool = False, spawn: bool = False, connect: str | None = None,
             seed: int = 0, progress: bool = True) -> int:
    """Run the demo (see the module docstring) and return its exit code."""
    out_dir = _prepare(Path(out_dir))
    if connect:
        import os

        # An unreachable viewer is reported below in one line; the SDK's retry log is noise.
        os.environ.setdefault("RUST_LOG", "off")
    from trunklab.datagen.demo.report import write_report
    from trunklab.datagen.viz.blueprint import demo_blueprint
    from trunklab.datagen.viz.recording import close_recording, open_recording

    start = time.perf_counter()
    stream, note = open_recording("trunklab_demo", out_dir / "demo.rrd", spawn=spawn, connect=connect,
                                  blueprint=demo_blueprint())
    notes = [note] if note else []
    if note:
        print(f"trunklab demo: {note}", flush=True)
    ctx = DemoContext(out_dir=out_dir, quick=quick, seed=seed, stream=stream, progress=progress)
    for name, title, fn, needs in plan(quick):
        run_step(ctx, name, title, fn, needs)
    closing = close_recording(stream)
    if closing:
        notes.append(f"--connect {connect}: {closing}")
    total = time.perf_counter() - start
    report = write_report(ctx, total, notes)
    failed = [r for r in ctx.results if not r.ok]
    print(f"report: {report}\nrecording: {out_dir / 'demo.rrd'}\n"
          f"{len(ctx.results) - len(failed)}/{len(ctx.results)} steps ran in {total:.1f} s", flush=True)
    if failed:
        print("did not run: " + "; ".join(f"{r.title} ({r.status}: {r.error})" for r in failed), flush=True)
        return 1
    if note or closing:
        print(f"trunklab demo: error: {notes[-1]}", flush=True)
        return 2
    return 0
