"""``trunklab sweep run|show|sensitivity``: sweep definitions into Parquet databases.

- ``run DEF.toml --out DIR [--workers N] [--scheduler ADDR] [--resume] [--quiet]``
- ``show DEF.toml [--json] [--first K]``: the resolved definition; runs no simulation
- ``seal DIR``: verify a database made by other means (footers, page checksums, rows and
  content hash against its card) and write its shard ledger, so train/eval accept it
- ``sensitivity DIR --output NAME [--out-dir D] [--json]``: Sobol' indices, a CSV and a PNG

Formats: docs/sweeps.md (definitions) and docs/data_format.md (databases).
"""

from __future__ import annotations

from trunklab.datagen.commands import add_effects_option, load_effects_option

import json
import math


def register(subparsers) -> None:
    sweep = subparsers.add_parser("sweep", help="run sweep definitions into Parquet databases")
    actions = sweep.add_subparsers(dest="action", metavar="ACTION", required=True)

    run = actions.add_parser("run", help="run a sweep definition into a database directory")
    run.add_argument("definition", help="sweep definition (TOML)")
    run.add_argument("--out", required=True, help="database directory to create or resume")
    run.add_argument("--workers", type=int, default=None,
                     help="local worker processes (default: all cores)")
    run.add_argument("--scheduler", default=None, help="Dask scheduler address, tcp://HOST:PORT")
    run.add_argument("--resume", action="store_true", help="complete an interrupted sweep")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    add_effects_option(run)
    run.set_defaults(func=_run)

    show = actions.add_parser("show", help="print the resolved definition; runs nothing")
    show.add_argument("definition")
    show.add_argument("--json", action="store_true", help="print JSON")
    show.add_argument("--first", type=int, default=5, help="how many samples to list")
    add_effects_option(show)
    show.set_defaults(func=_show)

    seal = actions.add_parser("seal", help="verify a database made by other means and write its ledger")
    seal.add_argument("database", help="database directory (data/part-*.parquet)")
    seal.set_defaults(func=_seal)

    sens = actions.add_parser("sensitivity", help="Sobol' indices of an output (SALib)")
    sens.add_argument("database", help="database directory made by sweep run")
    sens.add_argument("--output", required=True, help="a scalar output column, e.g. d0_mm")
    sens.add_argument("--out-dir", default=None, help="where the CSV and PNG go "
                      "(default: DATABASE/sensitivity)")
    sens.add_argument("--json", action="store_true", help="print the table as JSON")
    sens.set_defaults(func=_sensitivity)


def _run(args) -> int:
    load_effects_option(args)
    from trunklab.sweeps.runner import default_workers, run_sweep

    workers = default_workers() if args.workers is None else args.workers
    out = run_sweep(args.definition, args.out, workers=workers, scheduler=args.scheduler,
                    resume=args.resume, progress=not args.quiet)
    stats = json.loads((out / "stats.json").read_text())
    print(f"{out}: {stats['n_rows']} rows ({stats['n_ok']} ok, {stats['n_failed']} not ok), "
          f"content_sha256 {stats['content_sha256']}")
    if stats["n_rows"] and not stats["n_ok"]:
        import sys

        # Failures are data, but a database with no usable row is worth one line.
        print(f"trunklab sweep: warning: every row failed ({stats['status_counts']}); see the "
              "`reason` column", file=sys.stderr)
    return 0


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    return value


def describe_definition(path: str, first: int = 5) -> dict:
    from trunklab.sweeps.adapters import get_adapter
    from trunklab.sweeps.definition import load_definition
    from trunklab.sweeps.distributions import describe
    from trunklab.sweeps.plan import sample_columns
    from trunklab.sweeps.samplers import draws_prefix

    definition = load_definition(path)
    adapter = get_adapter(definition.model)
    specs = adapter.parameter_specs()
    # Only the samples shown are drawn: the counts follow from the definition, so a huge
    # n_samples costs nothing here. A large lhs design has no prefix without the whole
    # design, so none of it is listed (sweeps/samplers.py).
    note = None
    if first and not draws_prefix(definition.sampler, definition.n_samples, len(definition.swept)):
        note = (f"first samples not listed: an lhs design of {definition.n_samples} points is "
                "one permutation of all of them, drawn by sweep run")
        first = 0
    columns = sample_columns(definition, adapter, first=first)
    conditions = adapter.conditions(definition)
    n_samples = definition.n_points
    layout = adapter.layout(definition)
    parameters = {}
    for name, dist in definition.parameters:
        spec = specs[name]
        parameters[name] = {**describe(dist), "swept": name in definition.swept,
                            "physical_range": None if spec.choices else spec.range_text(),
                            "description": spec.description}
    first_samples = []
    for i in range(min(first, n_samples)):
        sample = {}
        for key, values in columns.items():
            value = values[i]
            sample[key] = value if isinstance(value, str) else (
                int(value) if key == "sample_id" else np_to_py(value))
        first_samples.append(sample)
    return _jsonable({
        "name": definition.name, "model": definition.model, "definition": definition.path,
        "definition_sha256": definition.sha256, "sampler": definition.sampler,
        "seed": definition.seed, "n_base_samples": definition.n_samples, "n_samples": n_samples,
        "n_conditions": len(conditions), "n_rows": n_samples * len(conditions),
        "n_shards": -(-n_samples // definition.shard_size), "shard_size": definition.shard_size,
        "parameters": parameters, "correlations": [list(c) for c in definition.correlations],
        "effects": dict(definition.effects), "conditions": conditions,
        "task": definition.task, "outputs": definition.outputs, "base": definition.base,
        "columns": {"labels": list(layout.labels), "inputs": list(layout.inputs),
                    "outputs": list(layout.outputs), "series": dict(layout.series)},
        "first_samples": first_samples, "first_samples_note": note,
    })


def np_to_py(value):
    import numpy as np

    array = np.asarray(value, dtype=float)
    return float(array) if array.ndim == 0 else [float(v) for v in array]


def _show(args) -> int:
    load_effects_option(args)
    from trunklab.datagen.errors import InputError

    if args.first < 0:
        raise InputError(f"--first: expected >= 0, got {args.first}")
    info = describe_definition(args.definition, args.first)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"{info['name']} ({info['model']}): {info['definition']}")
    print(f"  sampler {info['sampler']}, seed {info['seed']}, n_samples {info['n_samples']}, "
          f"n_conditions {info['n_conditions']}, n_rows {info['n_rows']}, n_shards {info['n_shards']}")
    print("  parameters:")
    for name, p in info["parameters"].items():
        keys = ", ".join(f"{k}={v}" for k, v in p.items()
                         if k not in ("dist", "swept", "physical_range", "description"))
        print(f"    {name:28s} {p['dist']:12s} {keys}  (physical range {p['physical_range']})")
    for a, b, rho in info["correlations"]:
        print(f"  correlation {a} ~ {b}: rho = {rho}")
    print(f"  conditions: {info['conditions']}")
    print(f"  columns: {len(info['columns']['inputs'])} inputs, outputs {info['columns']['outputs']}, "
          f"series {info['columns']['series']}")
    if info["first_samples_note"]:
        print(f"  {info['first_samples_note']}")
        return 0
    print(f"  first {len(info['first_samples'])} samples:")
    for sample in info["first_samples"]:
        text = ", ".join(f"{k}={_short(v)}" for k, v in sample.items())
        print(f"    {text}")
    return 0


def _short(value):
    if isinstance(value, float):
        return f"{value:.5g}"
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.4g}" for v in value[:3]) + (", ...]" if len(value) > 3 else "]")
    return str(value)


def _seal(args) -> int:
    from trunklab.datagen.io.sealing import check_and_seal

    done = check_and_seal(args.database, flag="sweep seal")
    card = {"checked": "rows and content_sha256 match stats.json",
            "rows": "rows match stats.json (it records no content_sha256)",
            "written": "no stats.json: wrote one from the data"}[done.card]
    verb = "already sealed, nothing changed" if done.already_sealed else "sealed: wrote ledger.jsonl"
    print(f"{args.database}: {done.n_shards} shards, {done.n_rows} rows, every page read back; "
          f"{card}; content_sha256 {done.content_sha256}; {verb}")
    return 0


def _sensitivity(args) -> int:
    from pathlib import Path

    from trunklab.sweeps.sensitivity import sobol_table, write_outputs

    rows = sobol_table(args.database, args.output)
    out_dir = Path(args.out_dir) if args.out_dir else Path(args.database) / "sensitivity"
    csv_path, png_path = write_outputs(rows, args.output, out_dir)
    if args.json:
        print(json.dumps(_jsonable(rows), indent=2))
    else:
        print(f"{'cond':>4} {'parameter':28s} {'S1':>8} {'±':>6} {'ST':>8} {'±':>6}  estimator")
        for r in rows:
            print(f"{r['condition_id']:>4} {r['parameter']:28s} {r['S1']:8.3f} {r['S1_conf']:6.3f} "
                  f"{r['ST']:8.3f} {r['ST_conf']:6.3f}  {r['estimator']}")
        print(f"wrote {csv_path} and {png_path}")
    return 0
