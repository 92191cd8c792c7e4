"""Elephant trunk rod model (seed 001): geometry, batched dynamics, kinematics, force
estimation, stereotypical laws and synthetic reaching trials.

Public API (documented in docs/elephant.md)::

    TrunkGeometry, ElephantTrunk                     model
    simulate_batch, BatchTrajectory                  batched forward dynamics
    static_equilibrium, natural_frequencies_hz       statics / modes of a RodSystem
    segment_lengths, segment_curvature,              kinematics (one path for model and data)
    segment_curvature_components, trunk_volume,
    tip_position, movement_class
    interpolate_shapes                               Eqs. 15-16
    generate_reaching_trials, trials_from_frame      synthetic data in the docs/diagnosis.md schema
    reaching_programme                               one trial's smooth force programme
    Synergy, synergy_programme                       the eleven-number reach force model
    synthesise_dorsal_markers, reconstruct_centres   dorsal markers and ellipse-fit centres
    estimate_forces, choose_smoothness_weight        cvxpy force estimation (imports cvxpy lazily)
    fit_stereotypical_laws, invert_laws              Eqs. 12-14
"""

from trunklab.datagen.elephant.dynamics import BatchTrajectory, simulate_batch
from trunklab.datagen.elephant.geometry import TrunkGeometry
from trunklab.datagen.elephant.kinematics import (
    movement_class,
    segment_curvature,
    segment_curvature_components,
    segment_lengths,
    tip_position,
    trunk_volume,
)
from trunklab.datagen.elephant.markers import reconstruct_centres, synthesise_dorsal_markers
from trunklab.datagen.elephant.reaching import interpolate_shapes
from trunklab.datagen.elephant.statics import natural_frequencies_hz, static_equilibrium
from trunklab.datagen.elephant.synergy import Synergy, synergy_programme
from trunklab.datagen.elephant.synthetic import generate_reaching_trials, reaching_programme, trials_from_frame
from trunklab.datagen.elephant.trunk import ElephantTrunk

_LAZY = {
    "estimate_forces": "trunklab.datagen.elephant.estimation",
    "ForceEstimate": "trunklab.datagen.elephant.estimation",
    "choose_smoothness_weight": "trunklab.datagen.elephant.estimation",
    "fit_stereotypical_laws": "trunklab.datagen.elephant.laws",
    "invert_laws": "trunklab.datagen.elephant.laws",
    "StereotypicalLaws": "trunklab.datagen.elephant.laws",
}


def __getattr__(name):
    # cvxpy costs about a second to import; only pay it when estimation is used.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(name)


__all__ = [
    "BatchTrajectory", "ElephantTrunk", "TrunkGeometry", "generate_reaching_trials", "reaching_programme",
    "Synergy", "synergy_programme",
    "interpolate_shapes", "movement_class", "reconstruct_centres", "synthesise_dorsal_markers", "natural_frequencies_hz", "segment_curvature",
    "segment_curvature_components", "segment_lengths", "simulate_batch", "static_equilibrium",
    "tip_position", "trials_from_frame", "trunk_volume", *_LAZY,
]
