"""Inputs of human sweeps: the parameter table and the resolution of defaults and derived
anthropometrics.

Height, mass and BMI are tied by BMI = mass / height²: a definition gives at most two of
them (the usual population model samples height and BMI, which are nearly independent in
adults, and derives mass), and the third is derived per sample. Stiffness and mass may be
given absolutely (``stiffness_scale``, ``mass_scale``, the model's own scales) or relative to
the base subject's calibrated values (``stiffness_factor``, ``mass_factor``); both columns are
always written. Unswept inputs default to the base subject (Table 1 anthropometrics, the
calibrated parameters) or to the model's nominal values.
"""

from __future__ import annotations

import math

import numpy as np

from trunklab.datagen.errors import InputError
from trunklab.sweeps.adapters.base import ParameterSpec

SUBJECT_NAMES = ("P1", "P2")
DEFAULT_RISE_TIME_S = 0.010  # the model's default actuator rise (trunklab.datagen.human.excitation)
HUMAN_PARAMETERS = (
    ParameterSpec("subject", "base subject of Table 1", choices=SUBJECT_NAMES),
    ParameterSpec("age_y", "age (year)", 5, 110),
    ParameterSpec("height_cm", "standing height (cm)", 100, 230),
    ParameterSpec("mass_kg", "body mass (kg)", 20, 250),
    ParameterSpec("bmi_kg_per_m2", "body-mass index (kg/m²)", 12, 60),
    ParameterSpec("stiffness_scale", "soft-tissue stiffness scale of the model (> 0)", 0, 20,
                  lo_open=True),
    ParameterSpec("stiffness_factor", "stiffness relative to the base calibration (> 0)", 0, 20,
                  lo_open=True),
    ParameterSpec("mass_scale", "mass scale of the model (> 0)", 0, 20, lo_open=True),
    ParameterSpec("mass_factor", "mass relative to the base calibration (> 0)", 0, 20, lo_open=True),
    ParameterSpec("damping_ratio", "damping ratio of the dominant T8 mode, underdamped", 0, 1,
                  lo_open=True, hi_open=True),
    ParameterSpec("force_max_N", "step force at T8 (N)", 0, 2000, lo_open=True),
    ParameterSpec("rise_time_s", "rise time of the force (s)", 0, 0.5, default=DEFAULT_RISE_TIME_S),
)
NUMERIC_INPUTS = tuple(p.name for p in HUMAN_PARAMETERS if p.choices is None)
SPECS = {p.name: p for p in HUMAN_PARAMETERS}


def base_values(base: dict, subject: str | None) -> dict:
    """Anthropometrics and model parameters of one base subject (or the custom base)."""
    from trunklab.datagen.human import SUBJECTS, TrunkParameters, calibrated_parameters

    values: dict = {}
    if subject is not None:
        person = SUBJECTS[subject]
        values.update(age_y=person.age_y, mass_kg=person.mass_kg, height_cm=person.height_cm)
        params = calibrated_parameters(subject) if base["calibrated"] else TrunkParameters()
    else:
        params = TrunkParameters()
    values.update({k: base[k] for k in ("age_y", "mass_kg", "height_cm") if base.get(k) is not None})
    values.update(stiffness_scale=params.stiffness_scale, mass_scale=params.mass_scale,
                  damping_ratio=params.damping_ratio)
    return values


def _pair(columns, given, absolute, relative, base_value, where):
    if absolute in given and relative in given:
        raise InputError(f"{where}: give {absolute} or {relative}, not both")
    if absolute in given:
        columns[relative] = columns[absolute] / base_value
    else:
        columns.setdefault(relative, np.ones_like(base_value))
        columns[absolute] = columns[relative] * base_value


def resolve(definition, columns: dict) -> dict:
    """Fill every human input column; raise InputError if a derived value leaves its range."""
    where = f"{definition.path.rsplit('/', 1)[-1]}: parameters"
    n = len(columns["sample_id"])
    given = {name for name, _ in definition.parameters}
    base = definition.base
    if "subject" not in given and base["subject"] is None and \
            None in (base["age_y"], base["mass_kg"], base["height_cm"]):
        raise InputError(f"{where.split(':')[0]}: base: give subject = \"P1\" or \"P2\" (here or as a "
                         "swept parameter), or all of age_y, mass_kg, height_cm")
    subjects = columns.get("subject", np.full(n, base["subject"] or "custom", dtype=object))
    columns["subject"] = np.asarray(subjects, dtype=object)
    per_subject = {s: base_values(base, None if s == "custom" else s) for s in set(subjects)}

    def base_column(key):
        return np.array([per_subject[s][key] for s in columns["subject"]], dtype=float)

    for key in ("age_y", "damping_ratio"):
        columns.setdefault(key, base_column(key))
    columns.setdefault("rise_time_s", np.full(n, DEFAULT_RISE_TIME_S))
    anthropometric = {"height_cm", "mass_kg", "bmi_kg_per_m2"} & given
    if len(anthropometric) == 3:
        raise InputError(f"{where}: height_cm, mass_kg and bmi_kg_per_m2 are tied by "
                         "BMI = mass / height²; give at most two")
    if "bmi_kg_per_m2" in given:
        if "mass_kg" in given:
            columns["height_cm"] = 100.0 * np.sqrt(columns["mass_kg"] / columns["bmi_kg_per_m2"])
        else:
            columns.setdefault("height_cm", base_column("height_cm"))
            columns["mass_kg"] = columns["bmi_kg_per_m2"] * (columns["height_cm"] / 100.0) ** 2
    else:
        columns.setdefault("height_cm", base_column("height_cm"))
        columns.setdefault("mass_kg", base_column("mass_kg"))
        columns["bmi_kg_per_m2"] = columns["mass_kg"] / (columns["height_cm"] / 100.0) ** 2
    _pair(columns, given, "stiffness_scale", "stiffness_factor", base_column("stiffness_scale"), where)
    _pair(columns, given, "mass_scale", "mass_factor", base_column("mass_scale"), where)
    for name in ("height_cm", "mass_kg", "bmi_kg_per_m2", "stiffness_scale", "mass_scale"):
        spec = SPECS[name]
        values = columns[name]
        bad = ~((values >= spec.lo) & (values <= spec.hi) & np.isfinite(values))
        if spec.lo_open:
            bad |= values <= spec.lo
        if np.any(bad):
            worst = values[bad][0]
            raise InputError(f"{where}: {int(bad.sum())} sample(s) give {name} = {worst:.4g} "
                             f"(derived), outside {spec.range_text()}")
    if not all(math.isfinite(v) for v in columns["age_y"]):
        raise InputError(f"{where}.age_y: not finite")
    return columns
