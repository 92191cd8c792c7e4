"""Sobol' sensitivity indices of one database output with respect to the swept parameters.

Two estimators, chosen by how the database was sampled (its provenance says which):

- ``saltelli`` databases (``sampler = "saltelli"``): SALib's Saltelli/Jansen estimator
  (``SALib.analyze.sobol``) gives first-order S1 and total-order ST indices with bootstrap
  95 % intervals. It needs every row of the design, so a design with failed rows is refused.
- any other sampler (sobol, lhs, random): a given-data estimator, SALib's RBD-FAST
  (``SALib.analyze.rbd_fast``, Plischke 2010), which works on arbitrary samples by
  reordering them along each input. It gives S1 only (ST is reported as NaN), and it skips
  failed rows. No surrogate is fitted in either case.

Indices are computed per condition (e.g. per force level). Sobol' indices assume
independent inputs; a database sampled with correlations gets a warning column.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.datagen.io.dataset import open_dataset, read_table


def _codes(values: np.ndarray) -> np.ndarray:
    """Label inputs (strings) as category codes: RBD-FAST only needs an ordering."""
    if values.dtype == object:
        return np.unique(values.astype(str), return_inverse=True)[1].astype(float)
    return values.astype(float)


def sobol_table(db_dir: str | Path, output: str, seed: int = 0) -> list[dict]:
    info = open_dataset(db_dir)
    meta, prov = info.metadata, info.metadata.get("provenance", {})
    if output not in meta.get("outputs", []):
        known = ", ".join(meta.get("outputs", [])) or "none"
        raise InputError(f"--output {output!r}: not a scalar output of {db_dir}; known: {known}")
    swept = list(prov.get("swept", []))
    if not swept:
        raise InputError(f"{db_dir}: no swept parameters; nothing to analyse")
    sampler = prov.get("sampler")
    correlated = bool(prov.get("correlations"))
    table = read_table(db_dir, columns=["sample_id", "condition_id", "status", output, *swept])
    frame = table.to_pandas()
    problem = {"num_vars": len(swept), "names": swept, "bounds": [[0.0, 1.0]] * len(swept)}
    rows = []
    for condition_id, part in frame.groupby("condition_id", sort=True):
        part = part.sort_values("sample_id")
        y = part[output].to_numpy(dtype=float)
        ok = (part["status"] == "ok").to_numpy() & np.isfinite(y)
        if sampler == "saltelli":
            from SALib.analyze import sobol

            if not ok.all():
                raise InputError(f"{db_dir}: {int((~ok).sum())} failed row(s) in condition "
                                 f"{condition_id}; the Saltelli estimator needs the whole design")
            result = sobol.analyze(problem, y, calc_second_order=False, seed=seed)
            estimator = "saltelli-jansen"
            st, st_conf = result["ST"], result["ST_conf"]
        else:
            from SALib.analyze import rbd_fast

            if ok.sum() < 4 * len(swept) + 10:
                raise InputError(f"{db_dir}: only {int(ok.sum())} usable rows in condition "
                                 f"{condition_id}; too few for RBD-FAST")
            x = np.column_stack([_codes(part[name].to_numpy()[ok]) for name in swept])
            result = rbd_fast.analyze(problem, x, y[ok], seed=seed)
            estimator = "rbd-fast"
            st = st_conf = [math.nan] * len(swept)
        for j, name in enumerate(swept):
            rows.append({"condition_id": int(condition_id), "parameter": name,
                         "S1": float(result["S1"][j]), "S1_conf": float(result["S1_conf"][j]),
                         "ST": float(st[j]), "ST_conf": float(st_conf[j]),
                         "estimator": estimator, "n_rows": int(ok.sum()),
                         "correlated_inputs": correlated})
    return rows


def write_outputs(rows: list[dict], output: str, out_dir: Path) -> tuple[Path, Path]:
    """``sobol_<output>.csv`` and ``sobol_<output>.png`` (bars of S1 and ST per condition)."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = out_dir / f"sobol_{output}.csv", out_dir / f"sobol_{output}.png"
    with open(csv_path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    conditions = sorted({r["condition_id"] for r in rows})
    fig, axes = plt.subplots(1, len(conditions), figsize=(4 + 3 * len(conditions), 4),
                             squeeze=False, sharey=True)
    for ax, cond in zip(axes[0], conditions):
        part = [r for r in rows if r["condition_id"] == cond]
        x = np.arange(len(part))
        ax.bar(x - 0.2, [r["S1"] for r in part], 0.4, yerr=[r["S1_conf"] for r in part], label="S1")
        if not all(math.isnan(r["ST"]) for r in part):
            ax.bar(x + 0.2, [r["ST"] for r in part], 0.4, yerr=[r["ST_conf"] for r in part], label="ST")
        ax.set_xticks(x, [r["parameter"] for r in part], rotation=45, ha="right")
        ax.set_title(f"condition {cond}")
        ax.legend()
    axes[0][0].set_ylabel(f"Sobol' index of {output}")
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
    plt.close(fig)
    return csv_path, png_path
