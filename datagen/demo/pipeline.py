"""``run_demo(out_dir, quick, ...)``: the main job end to end, on embedded defaults.

Contract: the steps run in order — the human validation against the experimental table
(which calibrates the subject the later steps use), the quickstart sweep of each model into
Parquet, a small surrogate per model, the elephant validation against the stereotypical laws,
the 3D trunk views, and a hidden-effect diagnosis (human; the full run also diagnoses
elephant backbones) — each writing under ``out_dir``
and into one recording, ``out_dir/demo.rrd``. ``report.md`` and ``demo.json`` are
written at the end whatever happened (into ``out_dir``, or for a failed run beside it). The return value is the exit code: 0 when every step
ran, 1 when one failed or was skipped, 2 when ``--spawn`` found no viewer or ``--connect``
reached none (the files are written anyway). An ``out_dir`` that cannot be written raises ``InputError`` before any work.
The run is staged (:mod:`trunklab.datagen.demo.staging`): ``out_dir`` changes only when every
step ran; a failed run keeps ``out_dir`` as it was and leaves its own report in ``<out_dir>.failed``.
No server, GPU or network is used.
"""

from __future__ import annotations

import time
from pathlib import Path

from trunklab.datagen.demo.staging import MARKER, OWN_FOLDERS, check_out, demo_outputs, keep_failed_run, repoint
from trunklab.datagen.demo.steps import DemoContext, run_step

__all__ = ["MARKER", "OWN_FOLDERS", "plan", "run_demo"]


class _RunFailed(Exception):
    """A step did not run: the stage is not committed (datagen/demo/staging.py)."""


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
    from trunklab.datagen.atomic_output import staged_dir

    out_dir = check_out(Path(out_dir))
    if connect:
        import os

        # An unreachable viewer is reported below in one line; the SDK's retry log is noise.
        os.environ.setdefault("RUST_LOG", "off")
    # Everything is written into a stage and moved into out_dir only when every step ran, so
    # a failed, interrupted or killed demo leaves the previous one as it was.
    try:
        with staged_dir(out_dir, owned=demo_outputs(out_dir)) as stage:
            code, ctx, notes, total = _run_steps(stage, quick, spawn, connect, seed, progress)
            (stage / MARKER).write_text("written by trunklab demo\n")
            failed = [r for r in ctx.results if not r.ok]
            if failed:
                kept = keep_failed_run(stage, out_dir)
                where = (f"report: {kept / 'report.md'}" if kept else
                         f"(the failed run's files could not be kept beside {out_dir})")
                print(f"{where}\n{len(ctx.results) - len(failed)}/{len(ctx.results)} steps ran in "
                      f"{total:.1f} s; {out_dir} is left as it was\n"
                      "did not run: " + "; ".join(f"{r.title} ({r.status}: {r.error})" for r in failed),
                      flush=True)
                raise _RunFailed
            repoint(stage, stage, out_dir)
    except _RunFailed:
        return 1
    print(f"report: {out_dir / 'report.md'}\nrecording: {out_dir / 'demo.rrd'}\n"
          f"{len(ctx.results)}/{len(ctx.results)} steps ran in {total:.1f} s", flush=True)
    if code:
        print(f"trunklab demo: error: {notes[-1]}", flush=True)
    return code


def _run_steps(stage: Path, quick: bool, spawn: bool, connect: str | None, seed: int, progress: bool):
    """(exit code unless a step failed, context, notes, seconds): every step, into ``stage``."""
    from trunklab.datagen.demo.report import write_report
    from trunklab.datagen.viz.blueprint import demo_blueprint
    from trunklab.datagen.viz.recording import close_recording, open_recording

    start = time.perf_counter()
    stream, note = open_recording("trunklab_demo", stage / "demo.rrd", spawn=spawn, connect=connect,
                                  blueprint=demo_blueprint())
    notes = [note] if note else []
    if note:
        print(f"trunklab demo: {note}", flush=True)
    ctx = DemoContext(out_dir=stage, quick=quick, seed=seed, stream=stream, progress=progress)
    for name, title, fn, needs in plan(quick):
        run_step(ctx, name, title, fn, needs)
    closing = close_recording(stream)
    if closing:
        notes.append(f"--connect {connect}: {closing}")
    total = time.perf_counter() - start
    write_report(ctx, total, notes)
    return (2 if note or closing else 0), ctx, notes, total
