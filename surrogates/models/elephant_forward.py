"""Elephant forward surrogate: segment forces and stiffness profile → shape and tip path.

Inputs are the commanded per-segment forces of the rod model of seed 001 (the dorsal–ventral
longitudinal difference ΔF_L, the mean longitudinal force F_mL and the radial force F_R, one
value per segment) and the trunk's stiffness profile, reach duration and effect strengths
(:func:`context_blocks`). Moduli are learned as logarithms. Outputs are the per-segment signed
in-plane curvature (``curvature_signed_deg_per_m``, > 0 bending dorsally, see
:func:`trunklab.datagen.elephant.kinematics.segment_curvature_signed`) and length reached, and the tip
trajectory.
"""

from __future__ import annotations

from trunklab.surrogates.database import Database
from trunklab.surrogates.models.base import SurrogateSpec, register, require, scalar, series

FORCES = ("delta_force_longitudinal_N", "mean_force_longitudinal_N", "force_radial_N")
SHAPE = ("curvature_signed_deg_per_m", "segment_length_m")
TIP = ("tip_x_m", "tip_z_m")
REGIONS = ("youngs_modulus_proximal_Pa", "youngs_modulus_middle_Pa", "youngs_modulus_distal_Pa")


def context_blocks(db: Database):
    """What the trunk and the task are, besides the forces: the stiffness profile (the
    applied per-segment moduli when the sweep records them, else base modulus, gradient and
    region moduli), the reach duration, and any effect strengths. The force programme's own
    scalars (``bend_force_*``, ...) are left out: they would hand the inverse its answer."""
    blocks = []
    if db.has("youngs_modulus_segment_Pa"):
        blocks.append(scalar(db, "youngs_modulus_segment_Pa", "log"))
    else:
        require(db, "youngs_modulus_base_Pa")
        blocks.append(scalar(db, "youngs_modulus_base_Pa", "log"))
        gradient = "stiffness_gradient_applied" if db.has("stiffness_gradient_applied") else "stiffness_gradient"
        if db.has(gradient):
            blocks.append(scalar(db, gradient))
        blocks += [scalar(db, name, "log") for name in REGIONS if db.has(name)]
    if db.has("reach_duration_s"):
        blocks.append(scalar(db, "reach_duration_s"))
    blocks += [scalar(db, n) for n in db.inputs if n.startswith("effect_") and db.has(n)]
    return tuple(blocks)


@register("elephant-forward", model="elephant")
def build(db: Database) -> SurrogateSpec:
    require(db, *FORCES, *SHAPE)
    inputs = (*(scalar(db, f) for f in FORCES), *context_blocks(db))
    outputs = [scalar(db, s) for s in SHAPE]
    outputs += [series(db, t) for t in TIP if db.has(t)]
    return SurrogateSpec(
        name="elephant-forward",
        model="elephant",
        inputs=inputs,
        outputs=tuple(outputs),
        hidden=(256, 256, 256),
    )
