"""Measurement noise of the instruments behind each kind of file (documented, realistic).

- Human: the T8 displacement comes from a laser distance sensor and the force from a load
  cell, both sampled at 2 kHz behind a 4th-order Butterworth low-pass (seed 000, 2.1).
  Triangulation lasers of the range used (tens of mm) resolve a few hundredths of a mm;
  we take 0.05 mm (1 sd, white, per sample). A 500 N-class load cell with its amplifier
  shows about 0.1 % of full scale: 0.5 N.
- Elephant: motion-capture markers on a moving, deforming trunk skin are good to a few
  millimetres (marker wobble dominates the camera error); we take 3 mm per coordinate.

``NoiseModel.scaled(k)`` multiplies all of them, which is how ``--noise 2`` is read;
``parse_noise("laser_mm=0.1,load_cell_N=1")`` sets them one by one. Either way each level
lies between 0 and ``MAX_NOISE_FACTOR`` times the realistic one (NaN, inf and 1e308 are
refused).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from trunklab.datagen.errors import InputError


@dataclass(frozen=True)
class NoiseModel:
    laser_sd_m: float = 0.05e-3
    load_cell_sd_N: float = 0.5
    marker_sd_m: float = 3e-3

    def scaled(self, factor: float) -> "NoiseModel":
        return NoiseModel(self.laser_sd_m * factor, self.load_cell_sd_N * factor,
                          self.marker_sd_m * factor)

    def as_dict(self) -> dict:
        return {"laser_mm": self.laser_sd_m * 1e3, "load_cell_N": self.load_cell_sd_N,
                "marker_mm": self.marker_sd_m * 1e3}


REALISTIC = NoiseModel()
# Ten times the realistic levels: 0.5 mm of laser noise, 5 N of load cell, 30 mm of marker
# wobble. More buries a trunk's response (a few mm at T8; 0.2 m between backbone sections)
# and is a typo, not an experiment; inf or NaN would write a file of inf.
MAX_NOISE_FACTOR = 10.0

# Command-line keys (in the units users read off a data sheet) and the field they set.
_KEYS = {"laser_mm": ("laser_sd_m", 1e-3), "load_cell_N": ("load_cell_sd_N", 1.0),
         "marker_mm": ("marker_sd_m", 1e-3)}


def parse_noise(spec: str | None) -> NoiseModel:
    """``None``/"realistic" -> the documented levels; a number scales them; or key=value,..."""
    if spec is None or spec.strip().lower() in ("", "realistic", "default"):
        return REALISTIC
    text = spec.strip()
    if text.lower() == "none":
        return REALISTIC.scaled(0.0)
    if "=" not in text:
        try:
            factor = float(text)
        except ValueError:
            raise InputError(f"--noise {spec!r}: expected a scale factor or key=value pairs") from None
        if not 0 <= factor <= MAX_NOISE_FACTOR:
            raise InputError(f"--noise {spec!r}: the scale factor must lie in [0, {MAX_NOISE_FACTOR:g}] "
                             "(times the realistic noise)")
        return REALISTIC.scaled(factor)
    noise = REALISTIC
    for item in text.split(","):
        key, _, value = item.partition("=")
        key = key.strip()
        if key not in _KEYS:
            raise InputError(f"--noise: unknown key {key!r}; known keys: {', '.join(_KEYS)}")
        try:
            number = float(value)
        except ValueError:
            raise InputError(f"--noise: {key} = {value!r} is not a number") from None
        field, to_si = _KEYS[key]
        most = MAX_NOISE_FACTOR * getattr(REALISTIC, field) / to_si
        if not 0 <= number <= most * (1 + 1e-12):  # the bound itself, despite rounding
            raise InputError(f"--noise: {key} = {value.strip()} must lie in [0, {most:g}] "
                             f"({MAX_NOISE_FACTOR:g} times the realistic level)")
        noise = replace(noise, **{field: number * to_si})
    return noise
