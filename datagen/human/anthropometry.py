"""Subject anthropometry, the two measured subjects, and de Leva segment mass fractions.

Contract: :class:`Anthropometry` stores age, body mass, height and sex in SI-friendly units
(year, kg, cm as printed by the paper) and :meth:`Anthropometry.validate` raises
:class:`~trunklab.datagen.errors.InputError` naming the field when a value is physically impossible.
``SUBJECTS`` holds P1 and P2 of Table 1 of seed 000 ("Extended Study of Human Trunk Model
Including Inter-Individual Variability").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trunklab.datagen.errors import InputError

# de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters":
# segment masses as fractions of body mass, (male, female).
DE_LEVA_MASS_FRACTION = {
    "head_neck": (0.0694, 0.0669),
    "upper_trunk": (0.1596, 0.1545),
    "middle_trunk": (0.1633, 0.1465),
    "lower_trunk": (0.1117, 0.1247),
}
# de Leva's whole trunk fraction; the three sub-segments sum to it within rounding.
DE_LEVA_TRUNK_FRACTION = (0.4346, 0.4257)
# de Leva's reference male stature; geometry is scaled by height relative to it.
REFERENCE_HEIGHT_M = 1.741

_HEIGHT_RANGE_CM = (100.0, 230.0)
_MASS_RANGE_KG = (20.0, 250.0)
_AGE_RANGE_Y = (5.0, 110.0)
_BMI_RANGE = (12.0, 60.0)


@dataclass(frozen=True)
class Anthropometry:
    """A subject: age (year), body mass (kg), standing height (cm), sex ("male"/"female")."""

    age_y: float
    mass_kg: float
    height_cm: float
    sex: str = "male"

    @property
    def height_m(self) -> float:
        return self.height_cm / 100.0

    @property
    def bmi(self) -> float:
        """Body-mass index in kg/m²."""
        return self.mass_kg / self.height_m**2

    @property
    def height_scale(self) -> float:
        """Height relative to de Leva's reference male; lengths of the geometry scale with it."""
        return self.height_m / REFERENCE_HEIGHT_M

    def mass_fraction(self, segment: str) -> float:
        """de Leva mass fraction of ``segment`` for this subject's sex."""
        male, female = DE_LEVA_MASS_FRACTION[segment]
        return male if self.sex == "male" else female

    def validate(self) -> "Anthropometry":
        """Raise :class:`InputError` naming the first impossible field; return self."""
        for field_name, value, (lo, hi), unit in (
            ("height_cm", self.height_cm, _HEIGHT_RANGE_CM, "cm"),
            ("mass_kg", self.mass_kg, _MASS_RANGE_KG, "kg"),
            ("age_y", self.age_y, _AGE_RANGE_Y, "year"),
        ):
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"{field_name}: {value!r} is not a finite number")
            if not lo <= value <= hi:
                raise InputError(
                    f"{field_name}: {value:g} {unit} is outside the plausible range [{lo:g}, {hi:g}]"
                )
        if self.sex not in ("male", "female"):
            raise InputError(f"sex: {self.sex!r} must be 'male' or 'female'")
        lo, hi = _BMI_RANGE
        if not lo <= self.bmi <= hi:
            raise InputError(
                f"bmi: {self.bmi:.1f} kg/m^2 (from mass_kg and height_cm) is outside [{lo:g}, {hi:g}]"
            )
        return self


# Table 1 of seed 000 (ages, weights and sizes as printed; BMI follows from them).
SUBJECTS: dict[str, Anthropometry] = {
    "P1": Anthropometry(age_y=28.0, mass_kg=68.0, height_cm=173.0, sex="male"),
    "P2": Anthropometry(age_y=38.0, mass_kg=75.0, height_cm=178.0, sex="male"),
}


def subject_anthropometry(name: str) -> Anthropometry:
    """The Table-1 subject called ``name``; an :class:`InputError` if unknown."""
    try:
        return SUBJECTS[name]
    except KeyError:
        raise InputError(f"subject: {name!r} unknown; known subjects: {', '.join(SUBJECTS)}") from None
