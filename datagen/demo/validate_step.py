"""Demo steps: validate both models against the papers' data, through the public commands.

Contract:

- ``validate_human_step`` compares the calibrated model with Table 2 of seed 000 (the
  subjects' identified step-response parameters, ``datasets/experimental/human_trunk_table2.csv``).
  It calibrates each subject once to its Table-2 rows (both subjects; P1 only with
  ``--quick``; the cached calibration that the sweep, the synthetic measurements and the 3D
  view reuse), simulates every load case, identifies the responses as the experiment does,
  and reports the relative error of d0, ω_n and ε against each row. Rows the table itself
  contradicts (its relations fail, see ``trunklab.datagen.human.table.check_row``) are reported, not
  scored. ``trunklab calibrate human --table FILE`` adds per-load-case fits; the demo leaves
  them out for time (six more calibrations).
- ``validate_elephant_step`` runs ``trunklab elephant reproduce --trials N --seed S --json
  OUT`` (the seed-001 pipeline on synthetic trials: force estimation, then the stereotypical
  multilinear laws from shape to force) and reports its errors beside the paper's.

The elephant check goes through the command line a user would type (in this process), so
the demo checks the documented contract. Outputs go to ``DIR/validation/``.
"""

from __future__ import annotations

import json
from pathlib import Path

from trunklab.datagen.demo.report import MARKDOWN_KEY
from trunklab.datagen.demo.steps import DemoContext

ELEPHANT_TRIALS = {"quick": 4, "full": 12}


def _repo_table() -> Path:
    from trunklab.datagen.human.table import SHIPPED_TABLE2 as table

    if not table.is_file():
        raise FileNotFoundError(f"the experimental table is missing: {table}")
    return table


def _run_command(argv: list[str], out: Path) -> dict:
    from trunklab.datagen.cli import main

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


SUBJECTS = {"quick": ("P1",), "full": ("P1", "P2")}
# Table-2 columns and the identified feature each is compared with (name, table column, scale to table units).
_FEATURES = (("d0_mm", "overshoot_d0_mm", "d0_m", 1e3), ("wn_Hz", "wn_Hz", "wn_Hz", 1.0),
             ("damping_ratio", "damping_ratio", "damping_ratio", 1.0))


def _calibrated_rows(subjects: tuple[str, ...], out: Path, progress: bool = True) -> dict:
    from trunklab.datagen.progress import progress_bar

    from trunklab.datagen.human import calibrated_parameters
    from trunklab.datagen.human.anthropometry import subject_anthropometry
    from trunklab.datagen.human.calibration import simulated_features
    from trunklab.datagen.human.table import check_row, load_table

    rows, parameters = [], {}
    table = load_table(_repo_table()).to_dict("records")
    bar = progress_bar(total=len(subjects) + sum(r["subject"] in subjects for r in table), desc="calibrate and check",
                       enabled=progress)
    for subject in subjects:
        bar.set_postfix(subject=subject)
        params = calibrated_parameters(subject)  # the slow part: a least-squares calibration
        bar.update(1)
        parameters[subject] = params.__dict__.copy()
        anthropometry = subject_anthropometry(subject)
        for row in (r for r in table if r["subject"] == subject):
            features = simulated_features(anthropometry, params, float(row["force_max_N"])).as_dict()
            simulated = {name: features[attr] * scale for name, _, attr, scale in _FEATURES}
            measured = {name: float(row[column]) for name, column, _, _ in _FEATURES}
            rows.append({"subject": subject, "force_max_N": float(row["force_max_N"]),
                         "consistent": not check_row(row), "measured": measured, "simulated": simulated,
                         "rel_error": {k: simulated[k] / measured[k] - 1.0 for k in simulated}})
            bar.update(1)
    bar.close()
    scored = [r for r in rows if r["consistent"]]
    payload = {"subjects": list(subjects), "parameters": parameters, "rows": rows, "n_rows_scored": len(scored),
               **{f"max_rel_error_{name}": max((abs(r["rel_error"][name]) for r in scored), default=None)
                  for name, *_ in _FEATURES}}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(payload, indent=2))
    return payload


def _rows_table(rows: list[dict]) -> list[str]:
    """Markdown: each Table-2 row against the calibrated model (table / model, relative error)."""
    if not rows:
        return []
    names = list(rows[0]["measured"])
    lines = ["| subject | F (N) | row consistent | " + " | ".join(f"{n}: table / model (rel. error)" for n in names) + " |",
             "|---|---|---|" + "---|" * len(names)]
    for row in rows:
        cells = []
        for name in names:
            measured = row["measured"][name]
            if row.get("simulated") is None:
                cells.append(f"{measured:.4g} / -")
            else:
                cells.append(f"{measured:.4g} / {row['simulated'][name]:.4g} ({row['rel_error'][name]:+.1%})")
        lines.append(f"| {row['subject']} | {row['force_max_N']:g} | "
                     f"{'yes' if row['consistent'] else 'no (not scored)'} | " + " | ".join(cells) + " |")
    return lines


def validate_human_step(ctx: DemoContext) -> dict:
    subjects = SUBJECTS["quick" if ctx.quick else "full"]
    out = ctx.out_dir / "validation" / "human_vs_table2.json"
    payload = _calibrated_rows(subjects, out, progress=ctx.progress)
    ctx.artifacts["calibration"] = payload
    caption = f"Each subject ({', '.join(subjects)}) calibrated once to its consistent Table-2 rows:"
    return {"json": str(out), MARKDOWN_KEY: [caption, "", *_rows_table(payload["rows"])], **_headline(payload)}


# Seed 001's published reconstruction errors (B: bending, BE: bending and extension).
PAPER_ELEPHANT = {"tip_rmae_B": 4.52, "tip_rmae_BE": 5.23, "tip_mae_m_B": 0.0365, "tip_mae_m_BE": 0.0411}


def _paper_table(errors: dict) -> list[str]:
    lines = ["| figure | this run | seed 001 |", "|---|---|---|"]
    for key, paper in PAPER_ELEPHANT.items():
        ours = errors.get(key)
        unit = " %" if "rmae" in key else " m"
        lines.append(f"| {key} | {'-' if ours is None else format(ours, '.4g') + unit} | {paper:g}{unit} |")
    return lines


def validate_elephant_step(ctx: DemoContext) -> dict:
    out = ctx.out_dir / "validation" / "elephant_reproduce.json"
    trials = ELEPHANT_TRIALS["quick" if ctx.quick else "full"]
    payload = _run_command(["elephant", "reproduce", "--trials", str(trials), "--seed", str(ctx.seed),
                            "--json", str(out)], out)
    ctx.artifacts["elephant_reproduce"] = payload
    table = _paper_table(payload.get("errors", {}) if isinstance(payload.get("errors"), dict) else {})
    return {"json": str(out), MARKDOWN_KEY: ["Stereotypical laws on synthetic trials against the paper:", "", *table],
            **_headline(payload)}
