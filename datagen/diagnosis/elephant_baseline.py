"""The elephant diagnosis's baseline trunk: the paper's uniform model, or one calibrated to reference backbones.

Contract: :class:`ElephantBaseline` holds the baseline's global parameters (Young's modulus
at three knots along the arc fraction, 0, 0.5 and 1, interpolated linearly in log E; the
mass-proportional drag; the mass scale) and builds the rod model with
:meth:`ElephantBaseline.trunk`. ``ElephantBaseline()`` is the paper's uniform model exactly
(the trunk :class:`~trunklab.datagen.elephant.trunk.ElephantTrunk` builds by default).
:func:`load_baseline` reads the JSON that ``trunklab calibrate elephant`` writes
(:func:`baseline_json`) and raises :class:`~trunklab.datagen.errors.InputError` on a file
that is not one.

Why a mass scale that is always 1: with the muscle forces unknown (fitted per reach), a
trunk of mass a m moves exactly as one of mass m with modulus E / a and forces F / a (divide
a m x'' = F_el(E) + F + a m g - a m c x' by a; the retardation time is unchanged), so the
backbones fix E / m and not the two apart. The calibration fits the modulus and says so.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from trunklab.datagen.elephant.geometry import TrunkGeometry
from trunklab.datagen.elephant.trunk import APPARENT_YOUNGS_MODULUS_PA, ElephantTrunk
from trunklab.datagen.errors import InputError

KIND = "trunklab.elephant_baseline"
KNOTS = (0.0, 0.5, 1.0)  # arc fraction of the modulus knots
PAPER_DRAG_PER_S = 2.0


@dataclass(frozen=True)
class LogLinearModulus:
    """E(s) on arc length s (m): log E linear between the knots (picklable, for workers)."""

    moduli_Pa: tuple[float, float, float]
    length_m: float

    def __call__(self, arc_m: np.ndarray) -> np.ndarray:
        x = np.clip(np.asarray(arc_m, dtype=float) / self.length_m, 0.0, 1.0)
        return np.exp(np.interp(x, KNOTS, np.log(self.moduli_Pa)))


@dataclass(frozen=True)
class ElephantBaseline:
    """Global parameters of the baseline trunk (SI)."""

    youngs_modulus_knots_Pa: tuple[float, float, float] = (APPARENT_YOUNGS_MODULUS_PA,) * 3
    drag_per_s: float = PAPER_DRAG_PER_S
    mass_scale: float = 1.0
    source: str = "paper"  # "paper" or the reference file it was calibrated on

    @property
    def is_paper(self) -> bool:
        return (self.mass_scale == 1.0 and self.drag_per_s == PAPER_DRAG_PER_S
                and all(e == APPARENT_YOUNGS_MODULUS_PA for e in self.youngs_modulus_knots_Pa))

    def trunk(self, effects=()) -> ElephantTrunk:
        if self.is_paper:
            return ElephantTrunk(effects=tuple(effects))
        geometry = TrunkGeometry(total_mass_kg=TrunkGeometry().total_mass_kg * self.mass_scale)
        modulus = LogLinearModulus(tuple(float(e) for e in self.youngs_modulus_knots_Pa), geometry.length_m)
        return ElephantTrunk(geometry, modulus, effects=tuple(effects), baseline_drag_per_s=self.drag_per_s)

    def describe_numbers(self) -> dict:
        """The numeric parameters, for a report's parameter list."""
        return {k: v for k, v in self.describe().items() if k != "source"}

    def describe(self) -> dict:
        e = self.youngs_modulus_knots_Pa
        return {"youngs_modulus_base_Pa": float(e[0]), "youngs_modulus_middle_Pa": float(e[1]),
                "youngs_modulus_tip_Pa": float(e[2]), "drag_per_s": self.drag_per_s,
                "mass_scale": self.mass_scale, "source": self.source}


def baseline_json(baseline: ElephantBaseline, **extra) -> dict:
    return {"kind": KIND, "baseline": asdict(baseline), **extra}


def load_baseline(path: str | Path) -> ElephantBaseline:
    """The calibrated baseline of a ``trunklab calibrate elephant`` JSON file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"--baseline: cannot read {path}: {exc.strerror or exc}") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(f"--baseline: {path} is not JSON") from None
    if not isinstance(data, dict) or data.get("kind") != KIND or not isinstance(data.get("baseline"), dict):
        raise InputError(f"--baseline: {path} is not a `trunklab calibrate elephant` file (kind {KIND!r})")
    b = data["baseline"]
    try:
        knots = tuple(float(v) for v in b["youngs_modulus_knots_Pa"])
        out = ElephantBaseline(knots, float(b["drag_per_s"]), float(b.get("mass_scale", 1.0)),
                               str(b.get("source", path.name)))
    except (KeyError, TypeError, ValueError):
        raise InputError(f"--baseline: {path} lacks a valid baseline (modulus knots, drag)") from None
    if (len(knots) != 3 or not all(math.isfinite(v) and v > 0 for v in (*knots, out.mass_scale))
            or not (math.isfinite(out.drag_per_s) and out.drag_per_s >= 0)):
        raise InputError(f"--baseline: {path}: moduli and mass scale must be > 0, drag >= 0")
    return out
