"""Demo step: the quickstart sweep of one model into a Parquet database, and its views.

Contract: ``sweep_step(model)`` returns a step that runs the shipped quickstart definition
for ``model`` (``sweeps/quickstart*.toml`` whose ``[sweep] model`` matches) into
``DIR/db/<model>``, logs the parameter scatter and the per-sample properties (keyed by
``sample_id``) to the demo recording, saves a scatter plot, and hands the database path on as
``ctx.artifacts["db_<model>"]``. The demo runs a copy of the definition with ``n_samples``
set to ``DEMO_SAMPLES`` (enough samples that the surrogate's split by ``sample_id`` leaves
training, validation and test samples; fewer with ``--quick``). The copy is written to
``DIR/definitions/`` and beside the database as ``definition.toml``, so the database's
provenance names the definition that actually ran and its physics can be rerun.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np

from trunklab.datagen.demo.steps import DemoContext

DEMO_SAMPLES = {"human": {"quick": 32, "full": 96}, "elephant": {"quick": 24, "full": 48}}


def quickstart_definition(model: str) -> Path:
    """The shipped quickstart definition for ``model``."""
    import trunklab.sweeps
    from trunklab.sweeps.definition import load_definition

    root = Path(trunklab.sweeps.__file__).parent
    for path in sorted(root.glob("quickstart*.toml")) + sorted(root.glob("definitions/quickstart*.toml")):
        if load_definition(path).model == model:
            return path
    raise FileNotFoundError(f"no quickstart sweep definition for the {model} model under {root}")


def demo_copy(path: Path, n_samples: int, out_dir: Path) -> Path:
    """A copy of the definition at ``path`` with ``n_samples`` replaced, in ``out_dir/definitions``."""
    text = path.read_text()
    text, n_subs = re.subn(r"(?m)^(\s*n_samples\s*=\s*)(\d+)", lambda m: f"{m.group(1)}{n_samples}", text)
    if n_subs != 1:
        raise ValueError(f"{path.name}: expected one n_samples line to set for the demo")
    copy = out_dir / "definitions" / f"{path.stem}_demo.toml"
    copy.parent.mkdir(parents=True, exist_ok=True)
    copy.write_text(text)
    return copy


def per_sample_columns(db: Path) -> tuple[np.ndarray, dict, dict, list[str]]:
    """``sample_id``, swept scalar inputs and scalar outputs under the first load condition.

    Every property is taken under the same condition (the lowest ``condition_id``, e.g. the
    first force level), so values compare across samples; a sample whose row under that
    condition failed is left out (its outputs are null). Returns (ids, inputs, outputs, swept).
    """
    import pyarrow.compute as pc

    from trunklab.datagen.io.dataset import open_dataset, read_table

    info = open_dataset(db)
    swept = list(info.metadata.get("provenance", {}).get("swept", []))
    scalar_inputs = [n for n in swept if n in info.schema.names
                     and not hasattr(info.schema.field(n).type, "list_size")]
    outputs = list(info.metadata.get("outputs", []))
    table = read_table(db, ["sample_id", "condition_id", "status", *scalar_inputs, *outputs])
    first_condition = pc.min(table["condition_id"]).as_py()
    table = table.filter(pc.and_(pc.equal(table["status"], "ok"),
                                 pc.equal(table["condition_id"], first_condition)))
    table = table.sort_by([("sample_id", "ascending")])
    pick = lambda name: table[name].to_numpy(zero_copy_only=False).astype(float)  # noqa: E731
    return (table["sample_id"].to_numpy(), {n: pick(n) for n in scalar_inputs},
            {n: pick(n) for n in outputs}, scalar_inputs)


def _scatter_png(path: Path, model: str, x, y, color, names) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 3.6), dpi=110)
    points = ax.scatter(x, y, c=color, cmap="viridis", s=18)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(f"{model} quickstart sweep")
    fig.colorbar(points, ax=ax, label=names[2])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def sweep_step(model: str):
    def step(ctx: DemoContext) -> dict:
        from trunklab.sweeps.runner import default_workers, run_sweep

        from trunklab.datagen.viz.sweep import log_parameter_scatter, log_sample_properties

        n_samples = DEMO_SAMPLES[model]["quick" if ctx.quick else "full"]
        definition = demo_copy(quickstart_definition(model), n_samples, ctx.out_dir)
        db = run_sweep(definition, ctx.out_dir / "db" / model, workers=default_workers(),
                       progress=ctx.progress)
        # Keep the definition beside the database, where the surrogate evaluation looks for it
        # to rerun the physics on held-out rows (the database's provenance holds its hash).
        shutil.copyfile(definition, db / "definition.toml")
        ctx.artifacts[f"db_{model}"] = db
        ids, inputs, outputs, swept = per_sample_columns(db)
        if len(ids) == 0:
            raise RuntimeError(f"the {model} sweep produced no successful sample")
        if outputs:
            log_sample_properties(ctx.stream, model, ids, {**inputs, **outputs},
                                  swept=[name for name in swept if name in inputs])
        summary = {"database": str(db), "definition": str(definition), "n_samples_ok": int(len(ids)),
                   "swept": swept, "outputs": list(outputs)}
        if len(swept) >= 2 and outputs:
            color_name = next(iter(outputs))
            x_name, y_name = swept[:2]
            log_parameter_scatter(ctx.stream, model, ids, inputs[x_name], inputs[y_name], x_name, y_name,
                                  color_by=outputs[color_name], color_name=color_name)
            figure = _scatter_png(ctx.out_dir / f"sweep_{model}.png", model, inputs[x_name],
                                  inputs[y_name], outputs[color_name], (x_name, y_name, color_name))
            ctx.figures.append((f"{model} sweep: {x_name} against {y_name}, coloured by {color_name} "
                                f"(first load condition)", figure))
            summary["ranges"] = {n: [float(np.min(v)), float(np.max(v))] for n, v in outputs.items()}
        return summary

    return step
