"""``model info human``: counts, mass and first modes of the trunk model as a dict.

Contract: :func:`model_info` takes either a Table-1 subject (then its calibrated
per-subject parameters are used) or explicit anthropometrics (nominal parameters), and
returns JSON-ready numbers. Impossible anthropometrics raise :class:`InputError` naming the
field.
"""

from __future__ import annotations

from trunklab.datagen.errors import InputError
from trunklab.datagen.human.anthropometry import Anthropometry, subject_anthropometry
from trunklab.datagen.human.model import HumanTrunk
from trunklab.datagen.human.parameters import TrunkParameters


def model_info(subject=None, age_y=None, mass_kg=None, height_cm=None, sex="male") -> dict:
    if subject is not None:
        anthropometry = subject_anthropometry(subject)
        from trunklab.datagen.human.calibration import calibrated_parameters

        params = calibrated_parameters(subject, "per_subject")
    else:
        defaults = subject_anthropometry("P1")
        anthropometry = Anthropometry(
            age_y=defaults.age_y if age_y is None else float(age_y),
            mass_kg=defaults.mass_kg if mass_kg is None else float(mass_kg),
            height_cm=defaults.height_cm if height_cm is None else float(height_cm),
            sex=sex,
        )
        params = TrunkParameters()
    anthropometry.validate()
    trunk = HumanTrunk(anthropometry, params, n_modes=20)
    if trunk.n_dof <= 0:
        raise InputError("model: no free degrees of freedom")
    return {
        "model": "human",
        "subject": subject,
        "anthropometry": {"age_y": anthropometry.age_y, "mass_kg": anthropometry.mass_kg,
                          "height_cm": anthropometry.height_cm, "sex": anthropometry.sex,
                          "bmi": round(anthropometry.bmi, 3)},
        "parameters": {"stiffness_scale": params.stiffness_scale, "mass_scale": params.mass_scale,
                       "damping_ratio": params.damping_ratio},
        "n_elements": trunk.n_elements,
        "n_muscle_elements": trunk.n_muscle_elements,
        "n_nodes": trunk.n_nodes,
        "n_dof": trunk.n_dof,
        "total_mass_kg": trunk.total_mass_kg,
        "simulated_mass_kg": trunk.simulated_mass_kg,
        "static_t8_stiffness_N_per_m": trunk.static_t8_stiffness_N_per_m,
        "modes_hz": [float(f) for f in trunk.modes_hz[:10]],
    }
