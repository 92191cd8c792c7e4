"""The human inverse surrogate as a calibrator, checked against the optimiser on P1 and P2.

For every consistent row of the shipped Table 2 (seed 000; the rows ``trunklab.datagen.human.table``
flags as inconsistent are skipped, as the optimiser skips them), the surrogate gets the
row's measured features (d0, ωn, ε at its force level) and the subject's Table-1
anthropometrics, and returns (stiffness scale, mass scale, damping ratio). The optimiser
(:func:`trunklab.datagen.human.calibration.fit_parameters`, least squares on the FE model) fits the same
row. Reported: the relative difference per parameter, and both times per subject-row, timed
one row at a time (a calibrator is used one subject at a time).
"""

from __future__ import annotations

import time

import numpy as np

from trunklab.surrogates.checkpoint import Surrogate

PARAMETERS = ("stiffness_scale", "mass_scale", "damping_ratio")


def _surrogate_columns(surrogate: Surrogate, row: dict, anthropometry) -> dict:
    from trunklab.datagen.human.excitation import DEFAULT_RISE_TIME_S

    known = {
        "d0_mm": row["overshoot_d0_mm"],
        "wn_Hz": row["wn_Hz"],
        "damping_ratio_identified": row["damping_ratio"],
        "force_max_N": row["force_max_N"],
        "age_y": anthropometry.age_y,
        "mass_kg": anthropometry.mass_kg,
        "height_cm": anthropometry.height_cm,
        "bmi_kg_per_m2": anthropometry.bmi,
        "rise_time_s": DEFAULT_RISE_TIME_S,  # the shipped calibration's step
    }
    return {b.column: np.array([float(known[b.column])]) for b in surrogate.spec.inputs}


def compare_with_calibration(surrogate: Surrogate, max_rows: int | None = None) -> dict:
    import torch

    from trunklab.datagen.human.anthropometry import subject_anthropometry
    from trunklab.datagen.human.calibration import fit_parameters
    from trunklab.datagen.human.table import SHIPPED_TABLE2, check_row, load_table

    missing = [b.column for b in surrogate.spec.inputs if b.column not in (
        "d0_mm", "wn_Hz", "damping_ratio_identified", "force_max_N", "age_y", "mass_kg",
        "height_cm", "bmi_kg_per_m2", "rise_time_s")]
    if missing:
        return {"skipped": f"the surrogate needs inputs Table 2 does not give: {missing}"}
    rows = [r for r in load_table(SHIPPED_TABLE2).to_dict("records") if not check_row(r)]
    rows = rows[:max_rows] if max_rows else rows
    report, surrogate_s, optimiser_s = [], [], []
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        for row in rows:
            anthropometry = subject_anthropometry(row["subject"])
            columns = _surrogate_columns(surrogate, row, anthropometry)
            surrogate.predict(columns)  # warm-up
            start = time.perf_counter()
            predicted = surrogate.predict(columns)
            surrogate_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            fitted = fit_parameters(anthropometry, [row])
            optimiser_s.append(time.perf_counter() - start)
            entry = {"subject": row["subject"], "force_max_N": float(row["force_max_N"])}
            for name in PARAMETERS:
                if name not in predicted:
                    continue
                value = float(predicted[name][0])
                reference = float(getattr(fitted, name))
                entry[name] = {"surrogate": value, "optimiser": reference,
                               "rel_diff": value / reference - 1.0}
            report.append(entry)
    finally:
        torch.set_num_threads(threads)
    worst = {
        name: max(abs(e[name]["rel_diff"]) for e in report if name in e)
        for name in PARAMETERS if any(name in e for e in report)
    }
    return {
        "rows": report,
        "max_abs_rel_diff": worst,
        "within_5_percent": bool(report) and all(v <= 0.05 for v in worst.values()),
        "surrogate_ms_per_subject": 1e3 * float(np.median(surrogate_s)),
        "optimiser_ms_per_subject": 1e3 * float(np.median(optimiser_s)),
    }
