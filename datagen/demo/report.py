"""The demo's report: ``DIR/report.md`` (with its plots) and ``DIR/demo.json``.

Contract: ``write_report(ctx, total_seconds, notes)`` writes a markdown report that lists every
step with its status and time, the figures each step saved (linked relative to DIR, so the
folder can be moved), the key numbers of each step (and any comparison table a step gives
under ``MARKDOWN_KEY``), and, for a failed or skipped step, why.
``demo.json`` holds the same step records for scripts. Both are written whatever happened.
"""

from __future__ import annotations

import json
import math
import os
import platform
from pathlib import Path

from trunklab.datagen.demo.steps import DemoContext

# A step's summary may carry ready-made markdown lines (a comparison table) under this key;
# they go into report.md only, not into demo.json.
MARKDOWN_KEY = "_markdown"


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fmt(value, root: Path | None = None) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        return ", ".join(f"{k}: {_fmt(v, root)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v, root) for v in value) + "]"
    if root is not None and isinstance(value, str) and value.startswith(str(root)):
        return _relative(Path(value), root)  # paths inside DIR stay valid when DIR moves
    return str(value)


def _relative(path: Path, root: Path) -> str:
    try:
        return os.path.relpath(path, root)
    except ValueError:  # another drive on Windows
        return str(path)


def render_markdown(ctx: DemoContext, total_seconds: float, notes: list[str]) -> str:
    ok = all(r.ok for r in ctx.results)
    lines = [
        "# trunklab demo",
        "",
        f"- mode: {'quick' if ctx.quick else 'full'}; seed {ctx.seed}",
        f"- total time: {total_seconds:.1f} s wall, {sum(r.cpu_seconds for r in ctx.results):.1f} s CPU, "
        f"on {os.cpu_count()} logical CPUs "
        f"({platform.processor() or platform.machine()}, Python {platform.python_version()})",
        f"- outcome: {'every step ran' if ok else 'SOME STEPS DID NOT RUN (see below)'}",
        "- recording: `demo.rrd` (open it with `trunklab view demo.rrd`)",
        "",
        "| # | step | status | wall (s) | CPU (s) |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {i} | {r.title} | {r.status} | {r.seconds:.1f} | {r.cpu_seconds:.1f} |"
              for i, r in enumerate(ctx.results, 1)]
    for note in notes:
        lines += ["", f"> {note}"]
    for result in ctx.results:
        lines += ["", f"## {result.title}", ""]
        if not result.ok:
            lines.append(f"**{result.status}**: {result.error}")
            if result.detail:
                lines += ["", "```", result.detail.rstrip(), "```"]
            continue
        markdown = result.summary.get(MARKDOWN_KEY)
        if markdown:
            lines += [*markdown, ""]
        for key, value in result.summary.items():
            if key == MARKDOWN_KEY:
                continue
            if isinstance(value, dict) and len(value) > 12:
                value = f"({len(value)} entries, see demo.json)"
            if value is not None:
                lines.append(f"- {key}: {_fmt(value, ctx.out_dir)}")
    if ctx.figures:
        lines += ["", "## Figures", ""]
        for caption, path in ctx.figures:
            lines += [f"**{caption}**", "", f"![{caption}]({_relative(path, ctx.out_dir)})", ""]
    return "\n".join(lines) + "\n"


def write_report(ctx: DemoContext, total_seconds: float, notes: list[str]) -> Path:
    report = ctx.out_dir / "report.md"
    report.write_text(render_markdown(ctx, total_seconds, notes))
    records = [
        {"name": r.name, "title": r.title, "status": r.status, "seconds": r.seconds,
         "cpu_seconds": r.cpu_seconds,
         "summary": {k: v for k, v in r.summary.items() if k != MARKDOWN_KEY}, "error": r.error}
        for r in ctx.results
    ]
    payload = {"quick": ctx.quick, "seed": ctx.seed, "total_seconds": total_seconds,
               "ok": all(r.ok for r in ctx.results), "steps": records, "notes": notes,
               "figures": [[c, _relative(p, ctx.out_dir)] for c, p in ctx.figures]}
    (ctx.out_dir / "demo.json").write_text(json.dumps(_jsonable(payload), indent=2))
    return report
