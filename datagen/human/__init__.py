"""The human trunk: a calibrated 3D beam finite-element model loaded at T8 (seed 000)."""

from trunklab.datagen.human.anthropometry import SUBJECTS, Anthropometry
from trunklab.datagen.human.excitation import half_sine_force, step_force
from trunklab.datagen.human.identification import ResponseFeatures, identify_response
from trunklab.datagen.human.model import HumanResponse, HumanTrunk
from trunklab.datagen.human.parameters import TrunkParameters


def calibrated_parameters(subject: str, mode: str = "per_subject", force_max_N: float | None = None) -> TrunkParameters:
    """The calibrated :class:`TrunkParameters` of a Table-1 subject (computed once, cached).

    ``mode="per_load_case"`` needs ``force_max_N`` (90, 100 or 120).
    """
    from trunklab.datagen.human.calibration import calibrated_parameters as _calibrated

    return _calibrated(subject, mode, force_max_N)


__all__ = [
    "SUBJECTS", "Anthropometry", "HumanResponse", "HumanTrunk", "ResponseFeatures",
    "TrunkParameters", "calibrated_parameters", "half_sine_force", "identify_response",
    "step_force",
]
