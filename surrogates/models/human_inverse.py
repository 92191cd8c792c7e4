"""Human inverse surrogate: measured response features → the subject's effective parameters.

It is a fast calibrator: given what a step test measures (peak displacement per newton,
natural frequency and damping ratio identified from the T8 response, the force level and
profile) and the subject's anthropometrics, it returns the parameters the optimiser-based
calibration would fit (stiffness and mass scales, damping ratio). It trains on baseline rows
only (all ``effect_*`` strengths zero): calibration fits the baseline model.

K and M are not inputs: in the paper's identification K = Fmax/d0 and M = K/ωn², so they are
functions of the inputs already, and Table 2 is not consistent about them (seed 000, P1).
"""

from __future__ import annotations

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import Database
from trunklab.surrogates.models.base import SurrogateSpec, register, require, scalar

FORCE = "force_max_N"
ANTHROPOMETRICS = ("age_y", "mass_kg", "height_cm")
PROTOCOL = ("rise_time_s",)
#: The calibrated parameters, in the order the calibration module reports them.
PARAMETERS = ("stiffness_scale", "mass_scale", "damping_ratio")


@register("human-inverse", model="human")
def build(db: Database) -> SurrogateSpec:
    require(db, FORCE, "d0_mm", "wn_Hz", "damping_ratio_identified", *ANTHROPOMETRICS)
    inputs = [
        scalar(db, "d0_mm", f"per:{FORCE}|log"),
        scalar(db, "wn_Hz", "log"),
        scalar(db, "damping_ratio_identified", "log"),
        scalar(db, FORCE),
        *(scalar(db, name) for name in ANTHROPOMETRICS),
        *(scalar(db, name) for name in PROTOCOL if db.has(name)),
    ]
    targets = [name for name in PARAMETERS if db.has(name)]
    if not targets:
        raise InputError(f"--db {db.path}: column 'stiffness_scale' is missing")
    outputs = [scalar(db, name, "log") for name in targets]
    return SurrogateSpec(
        name="human-inverse",
        model="human",
        inputs=tuple(inputs),
        outputs=tuple(outputs),
        hidden=(128, 128, 128),
        zero_columns=tuple(n for n in db.inputs if n.startswith("effect_") and db.has(n)),
    )
