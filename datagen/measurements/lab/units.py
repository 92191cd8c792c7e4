"""Units a lab file may use, and their factors to SI.

Contract: :func:`si_factor(quantity, unit)` returns the factor that turns a value in ``unit``
into SI (newtons, metres, seconds) for ``quantity`` ("force", "length", "time"); a unit that
cannot measure that quantity (a force in kg, a displacement in V without a scale, an unknown
word) raises an :class:`~trunklab.datagen.errors.InputError` with one line saying what would
be accepted. Unit strings are compared without case and surrounding spaces, and the usual
spellings of micro (``um``, ``µm``, ``μm``) are one unit.
"""

from __future__ import annotations

from trunklab.datagen.errors import InputError

_UNITS: dict[str, dict[str, float]] = {
    "force": {"n": 1.0, "newton": 1.0, "newtons": 1.0, "kn": 1e3, "mn": 1e-3,
              "lbf": 4.4482216152605, "kgf": 9.80665},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254, "inch": 0.0254,
               "ft": 0.3048},
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0},
}
# Why named: an analog channel left in its electrical unit needs the sensor's calibration.
_ELECTRICAL = {"v", "mv", "uv", "volt", "volts", "a", "ma", "counts", "adc"}


def normalise_unit(unit: str) -> str:
    return str(unit).strip().lower().replace("µ", "u").replace("μ", "u")


def si_factor(quantity: str, unit: str | None, what: str) -> float:
    """SI per ``unit`` for ``quantity``; ``what`` names the channel in the error."""
    if unit is None or str(unit).strip() == "":
        raise InputError(f"{what}: no unit in the file or the map; give unit = \"...\" in the map")
    key = normalise_unit(unit)
    table = _UNITS[quantity]
    if key in table:
        return table[key]
    accepted = ", ".join(sorted({k for k in table if len(k) <= 3}))
    if key in _ELECTRICAL:
        raise InputError(f"{what} is in {unit}: give the calibrated unit and scale (units per "
                         f"{unit}) in the map, e.g. unit = \"{'N' if quantity == 'force' else 'mm'}\", "
                         "scale = ...")
    raise InputError(f"{what}: unit {unit!r} cannot measure a {quantity} (accepted: {accepted})")
