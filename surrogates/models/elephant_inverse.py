"""Elephant inverse surrogate: desired shape (and stiffness profile) → segment forces.

This generalises the stereotypical laws of seed 001 (Equations 12–14), which are linear in
ΔF_L, F_R and F_mL segment by segment, to a nonlinear map that sees the whole trunk at once:
a distal segment's curvature depends on the forces of the segments below it through the
rod's mechanics, which one linear law per segment cannot express. The stiffness profile is an
input because the same shape needs different forces on a stiffer trunk.
"""

from __future__ import annotations

from surrogates.database import Database
from surrogates.models.base import SurrogateSpec, register, require, scalar
from surrogates.models.elephant_forward import FORCES, SHAPE, context_blocks


@register("elephant-inverse", model="elephant")
def build(db: Database) -> SurrogateSpec:
    require(db, *FORCES, *SHAPE)
    inputs = (*(scalar(db, s) for s in SHAPE), *context_blocks(db))
    outputs = tuple(scalar(db, f) for f in FORCES)
    return SurrogateSpec(
        name="elephant-inverse",
        model="elephant",
        inputs=inputs,
        outputs=outputs,
        hidden=(256, 256, 256),
    )
