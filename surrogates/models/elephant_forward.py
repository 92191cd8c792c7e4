"""Elephant forward surrogate: segment forces and stiffness profile → shape and tip path.

Inputs are the commanded per-segment forces of the rod model of seed 001 (the dorsal–ventral
longitudinal difference ΔF_L, the mean longitudinal force F_mL and the radial force F_R, one
value per segment) and every declared stiffness input (base modulus and gradient, region
moduli). Moduli are learned as logarithms. Outputs are the per-segment curvature and length
reached and the tip trajectory.
"""

from __future__ import annotations

from surrogates.database import Database
from surrogates.models.base import SurrogateSpec, register, require, scalar, series

FORCES = ("delta_force_longitudinal_N", "mean_force_longitudinal_N", "force_radial_N")
SHAPE = ("curvature_deg_per_m", "segment_length_m")
TIP = ("tip_x_m", "tip_z_m")


def stiffness_blocks(db: Database):
    """The declared scalar stiffness inputs: moduli (log) and the dimensionless gradient."""
    import pyarrow as pa

    blocks = []
    for name in db.inputs:
        if name in FORCES or not db.has(name) or db.width(name) != 1:
            continue
        t = db.schema.field(name).type
        if not (pa.types.is_floating(t) or pa.types.is_integer(t)):
            continue
        blocks.append(scalar(db, name, "log" if name.endswith("_Pa") else ""))
    return tuple(blocks)


@register("elephant-forward", model="elephant")
def build(db: Database) -> SurrogateSpec:
    require(db, *FORCES, *SHAPE)
    inputs = (*(scalar(db, f) for f in FORCES), *stiffness_blocks(db))
    outputs = [scalar(db, s) for s in SHAPE]
    outputs += [series(db, t) for t in TIP if db.has(t)]
    return SurrogateSpec(
        name="elephant-forward",
        model="elephant",
        inputs=inputs,
        outputs=tuple(outputs),
        hidden=(256, 256, 256),
    )
