"""Elephant inverse surrogate: desired shape (and stiffness profile) → segment forces.

This generalises the stereotypical laws of seed 001 (Equations 12–14), which are linear in
ΔF_L, F_R and F_mL segment by segment, to a nonlinear map that sees the whole trunk at once:
a distal segment's curvature depends on the forces of the segments below it through the
rod's mechanics, which one linear law per segment cannot express. The stiffness profile is an
input because the same shape needs different forces on a stiffer trunk.

The desired curvature is the signed in-plane one (``curvature_signed_deg_per_m``, > 0
bending dorsally), so a segment bent by +ΔF_L and one bent by −ΔF_L differ; the unsigned norm
of seed 001's Eq. 2 made them alike. When the database records the final tip position
(``tip_final_x_m``, ``tip_final_z_m``), it is part of the desired shape too: the reach target.
"""

from __future__ import annotations

from trunklab.surrogates.database import Database
from trunklab.surrogates.models.base import SurrogateSpec, register, require, scalar
from trunklab.surrogates.models.elephant_forward import FORCES, SHAPE, context_blocks

TIP_TARGET = ("tip_final_x_m", "tip_final_z_m")


@register("elephant-inverse", model="elephant")
def build(db: Database) -> SurrogateSpec:
    require(db, *FORCES, *SHAPE)
    tip = tuple(scalar(db, t) for t in TIP_TARGET if db.has(t))
    inputs = (*(scalar(db, s) for s in SHAPE), *tip, *context_blocks(db))
    outputs = tuple(scalar(db, f) for f in FORCES)
    return SurrogateSpec(
        name="elephant-inverse",
        model="elephant",
        inputs=inputs,
        outputs=outputs,
        hidden=(256, 256, 256),
    )
