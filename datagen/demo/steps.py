"""Demo steps: each runs once, is timed, and cannot take the others down with it.

Contract: a step is a function ``step(ctx) -> dict`` (a JSON-able summary for the report).
``run_step(ctx, name, title, fn, needs=())`` runs it unless a step it ``needs`` failed,
records a :class:`StepResult` in ``ctx.results`` and returns it. An exception inside a step is
recorded as the step's failure (type, message and the last frames of the traceback, for the
report) instead of propagating: the demo goes on with what does not depend on it and exits
non-zero at the end.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class StepResult:
    name: str
    title: str
    status: str  # "ok" | "failed" | "skipped"
    seconds: float  # wall clock
    summary: dict = field(default_factory=dict)
    error: str | None = None
    detail: str | None = None  # traceback tail of a failure
    cpu_seconds: float = 0.0  # this process and its finished children (the sweep's workers)

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass
class DemoContext:
    """What the steps share: where to write, how big to run, the recording, and artefacts.

    ``artifacts`` is how a step hands its outputs (a database path, a checkpoint) to a later
    one; ``figures`` collects (caption, path) pairs for the report.
    """

    out_dir: Path
    quick: bool
    seed: int
    stream: object  # rerun.RecordingStream
    progress: bool = True
    artifacts: dict = field(default_factory=dict)
    figures: list[tuple[str, Path]] = field(default_factory=list)
    results: list[StepResult] = field(default_factory=list)

    def result(self, name: str) -> StepResult | None:
        return next((r for r in self.results if r.name == name), None)


def run_step(ctx: DemoContext, name: str, title: str, fn: Callable[[DemoContext], dict],
             needs: tuple[str, ...] = ()) -> StepResult:
    """Run one step (see the module docstring)."""
    number = len(ctx.results) + 1
    missing = [n for n in needs if not (ctx.result(n) and ctx.result(n).ok)]
    if missing:
        result = StepResult(name, title, "skipped", 0.0,
                            error=f"needs the step(s) {', '.join(missing)}, which did not run")
        print(f"[{number}] {title}: skipped ({result.error})", flush=True)
        ctx.results.append(result)
        return result
    print(f"[{number}] {title}", flush=True)
    start, cpu_start = time.perf_counter(), _cpu_seconds()
    try:
        summary = fn(ctx) or {}
        result = StepResult(name, title, "ok", time.perf_counter() - start, summary)
    except Exception as exc:  # a failed step is reported, never a crash of the whole demo
        frames = traceback.format_exception(exc)
        result = StepResult(name, title, "failed", time.perf_counter() - start,
                            error=f"{type(exc).__name__}: {exc}".splitlines()[0][:400],
                            detail="".join(frames[-3:])[-2000:])
        print(f"    FAILED: {result.error}", flush=True)
    result.cpu_seconds = _cpu_seconds() - cpu_start
    if result.ok:
        print(f"    done in {result.seconds:.1f} s ({result.cpu_seconds:.1f} s CPU)", flush=True)
    ctx.results.append(result)
    return result


def _cpu_seconds() -> float:
    """CPU time of this process and its reaped children: on a shared machine the wall clock
    measures the neighbours too, CPU time measures the step."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system
