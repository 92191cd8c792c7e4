"""Topology figure of the trunk model: ``python -m trunklab.datagen.human.figure [OUT.png]``.

Contract: :func:`topology_figure` draws the subject's nodes and 335 elements, coloured by
element group (muscles by named group), in a 3D view and in the sagittal plane together with
the deformed shape at the overshoot of a 120 N step at T8, and saves a PNG
(default ``docs/img/human_trunk_topology.png``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from trunklab.datagen.human.geometry import MUSCLE_GROUPS, SKELETAL_GROUPS

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "docs" / "img" / "human_trunk_topology.png"


def topology_figure(out=DEFAULT_OUT, subject: str = "P1", deformation_gain: float = 3.0) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trunklab.datagen.human import SUBJECTS, HumanTrunk, calibrated_parameters, step_force

    trunk = HumanTrunk(SUBJECTS[subject], calibrated_parameters(subject))
    xyz, elements, groups = trunk.node_positions_m, trunk.elements, np.array(trunk.element_group)
    t, force = step_force(120.0, duration_s=1.0)
    response = trunk.simulate(force, keep_nodes=True)
    peak = int(np.argmax(response.t8_displacement_m))
    deformed = xyz + deformation_gain * response.node_displacement_m[peak]

    palette = plt.get_cmap("tab20")
    colours = {g: palette(i % 20) for i, g in enumerate(MUSCLE_GROUPS + SKELETAL_GROUPS)}
    for g in SKELETAL_GROUPS:
        colours[g] = "0.15" if g not in ("costal_cartilage", "intervertebral_disc") else "0.55"
    fig = plt.figure(figsize=(13, 6.5))
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax2d = fig.add_subplot(1, 2, 2)
    for group in MUSCLE_GROUPS + SKELETAL_GROUPS:
        mask = groups == group
        width = 2.2 if group in SKELETAL_GROUPS else 0.9
        for a, b in elements[mask]:
            ax3d.plot(*xyz[[a, b]].T, color=colours[group], lw=width)
            ax2d.plot(xyz[[a, b], 1], xyz[[a, b], 2], color=colours[group], lw=width, alpha=0.35)
        ax3d.plot([], [], color=colours[group], lw=2, label=f"{group} ({mask.sum()})")
    spine = [trunk.structure.topology.node(v) for v in
             [f"T{i}" for i in range(1, 13)] + [f"L{i}" for i in range(1, 6)] + ["S1"]]
    ax2d.plot(xyz[spine, 1], xyz[spine, 2], "k-o", ms=3, label="spine, at rest")
    ax2d.plot(deformed[spine, 1], deformed[spine, 2], "r-o", ms=3,
              label=f"spine at the 120 N overshoot (×{deformation_gain:g})")
    t8 = trunk.structure.topology.t8_node
    ax2d.annotate("F at T8", xy=(xyz[t8, 1], xyz[t8, 2]), xytext=(xyz[t8, 1] - 0.12, xyz[t8, 2]),
                  arrowprops={"arrowstyle": "->", "color": "tab:blue"}, color="tab:blue")
    ax3d.scatter(*xyz[trunk.structure.topology.fixed_nodes].T, color="tab:red", s=12, label="fixed (pelvis)")
    ax3d.set_box_aspect(np.ptp(xyz, axis=0))
    ax3d.set_title(f"{subject}: {trunk.n_elements} beam elements, {trunk.n_muscle_elements} muscle elements, "
                   f"{trunk.n_nodes} nodes", fontsize=9)
    ax3d.set_xlabel("x left (m)")
    ax3d.set_ylabel("y anterior (m)")
    ax3d.set_zlabel("z up (m)")
    ax3d.view_init(elev=12, azim=-60)
    ax3d.legend(fontsize=6, loc="upper left", bbox_to_anchor=(-0.15, 1.0))
    ax2d.set_aspect("equal")
    ax2d.set_xlabel("y anterior (m)")
    ax2d.set_ylabel("z up (m)")
    ax2d.set_title("sagittal plane", fontsize=9)
    ax2d.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(topology_figure(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT))
