"""Demo steps: validate both models against the papers' data, through the public commands.

Contract:

- ``validate_human_step`` runs ``trunklab calibrate human --table <Table 2> --json OUT``
  (the seed-000 subjects' identified step-response parameters,
  ``datasets/experimental/human_trunk_table2.csv``) and reports, per subject and load case,
  how the calibrated model's identified parameters compare with the table.
- ``validate_elephant_step`` runs ``trunklab elephant reproduce --trials N --seed S --json
  OUT`` (the seed-001 pipeline on synthetic trials: force estimation, then the stereotypical
  multilinear laws from shape to force) and reports its errors beside the paper's.

Both go through the same command line a user would type (in this process), so the demo
checks the documented contracts, not private functions. Outputs go to ``DIR/validation/``.
"""

from __future__ import annotations

import json
from pathlib import Path

from datagen.demo.steps import DemoContext

ELEPHANT_TRIALS = {"quick": 4, "full": 12}


def _repo_table() -> Path:
    import datagen

    root = Path(datagen.__file__).resolve().parents[1]
    table = root / "datasets" / "experimental" / "human_trunk_table2.csv"
    if not table.is_file():
        raise FileNotFoundError(f"the experimental table is missing: {table}")
    return table


def _run_command(argv: list[str], out: Path) -> dict:
    from datagen.cli import main

    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse exits on an unknown command or flag
        code = exc.code
    if code != 0:
        raise RuntimeError(f"`trunklab {' '.join(argv)}` exited {code}")
    return json.loads(out.read_text())


def _headline(payload, depth: int = 0) -> dict:
    """Scalar figures of a JSON report, flattened two levels deep, for the report table."""
    flat = {}
    if not isinstance(payload, dict):
        return flat
    for key, value in payload.items():
        if isinstance(value, (int, float, str, bool)) or value is None:
            flat[key] = value
        elif isinstance(value, dict) and depth < 1:
            flat.update({f"{key}.{k}": v for k, v in _headline(value, depth + 1).items()})
    return flat


def validate_human_step(ctx: DemoContext) -> dict:
    out = ctx.out_dir / "validation" / "human_calibration.json"
    payload = _run_command(["calibrate", "human", "--table", str(_repo_table()), "--json", str(out)], out)
    ctx.artifacts["calibration"] = payload
    return {"json": str(out), **_headline(payload)}


def validate_elephant_step(ctx: DemoContext) -> dict:
    out = ctx.out_dir / "validation" / "elephant_reproduce.json"
    trials = ELEPHANT_TRIALS["quick" if ctx.quick else "full"]
    payload = _run_command(["elephant", "reproduce", "--trials", str(trials), "--seed", str(ctx.seed),
                            "--json", str(out)], out)
    ctx.artifacts["elephant_reproduce"] = payload
    return {"json": str(out), **_headline(payload)}
