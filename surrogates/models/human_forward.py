"""Human forward surrogate: subject and load → T8 displacement series and identified parameters.

Inputs are every scalar the sweep declares as an input (anthropometrics, effective
parameters, force level and profile, ``effect_<name>`` strengths when present). Outputs are
the T8 anterior displacement series and the step-response parameters identified from it
(d0, K, M, ωn, ωd, ε), the quantities of Table 2 of the human-trunk paper (seed 000).

The FE model is linear, so displacement is proportional to force: the series and d0 are
learned per newton of peak force (``per:force_max_N``), which makes the baseline response
independent of the force level and leaves the network only the nonlinear effects' share.
The positive parameters are learned as logarithms so their loss is a relative error.

The series goes through a low-rank basis (:mod:`trunklab.surrogates.basis`): the responses of a
population are a smooth family (a few modes, damped), so eight or so principal components
of the training responses span them to 0.5 % (a quarter of the 2 % target), the network
predicts those coefficients, and one matmul makes the 4000 samples. With a compact network
(three 48-wide layers) the surrogate costs a few microseconds per row, much of it writing
the series out.
"""

from __future__ import annotations

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import Database
from trunklab.surrogates.models.base import SurrogateSpec, register, require, scalar, series

FORCE = "force_max_N"
SERIES = "t8_displacement_mm"
# Identified parameters, in Table 2's order; d0 and ωn are required by the eval contract.
REQUIRED_SCALARS = ("d0_mm", "wn_Hz")
# Then the structure's own static T8 stiffness, when the sweep records it: the physics
# returns it beside the identified ones, so the surrogate does too.
OPTIONAL_SCALARS = ("K_N_per_m", "M_kg", "wd_Hz", "damping_ratio_identified", "static_stiffness_N_per_m")
# Multiplicative inputs whose natural scale is logarithmic.
LOG_INPUTS = ("stiffness_scale", "mass_scale", "stiffness_factor", "mass_factor")


def input_blocks(db: Database, exclude: tuple[str, ...] = ()):
    """Every declared scalar numeric input, log-encoded where it is a multiplicative scale."""
    blocks = []
    for name in db.inputs:
        if name in exclude or not db.has(name) or db.width(name) != 1:
            continue
        if not _is_numeric(db, name):
            continue
        blocks.append(scalar(db, name, "log" if name in LOG_INPUTS else ""))
    return tuple(blocks)


def _is_numeric(db: Database, name: str) -> bool:
    import pyarrow as pa

    t = db.schema.field(name).type
    return pa.types.is_floating(t) or pa.types.is_integer(t)


@register("human-forward", model="human")
def build(db: Database) -> SurrogateSpec:
    require(db, FORCE, SERIES, *REQUIRED_SCALARS)
    inputs = input_blocks(db)
    if FORCE not in {b.column for b in inputs}:
        raise InputError(f"--db {db.path}: {FORCE!r} is not declared in trunklab.inputs")
    outputs = [series(db, SERIES, f"per:{FORCE}")]
    outputs.append(scalar(db, "d0_mm", f"per:{FORCE}|log"))
    outputs.append(scalar(db, "wn_Hz", "log"))
    for name in OPTIONAL_SCALARS:
        if db.has(name):
            outputs.append(scalar(db, name, "log"))
    return SurrogateSpec(
        name="human-forward",
        model="human",
        inputs=inputs,
        outputs=tuple(outputs),
        hidden=(48, 48, 48),
        series_rank=64,
        series_tolerance=5e-3,
        # The series is the headline signal; its block gets the weight of all scalars.
        output_weights={SERIES: float(len(outputs) - 1)},
    )
