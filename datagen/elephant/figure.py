"""Topology figure of the rod model: ``python -m trunklab.datagen.elephant.figure OUT.png``.

Contract: :func:`draw_topology` writes a PNG with the 50-node truss at rest (side view of
the whole trunk, coloured by rod kind) and one segment in 3D with its node names, so the
documentation's figure is always drawn from the model's own topology.
"""

from __future__ import annotations

import sys

import numpy as np

from trunklab.datagen.elephant.geometry import NODE_NAMES
from trunklab.datagen.elephant.trunk import ElephantTrunk

COLOURS = {"dorsal": "tab:red", "ventral": "tab:blue", "lateral": "tab:purple", "radial": "tab:green",
           "ring": "tab:orange", "diagonal": "0.6", "core": "k"}


def draw_topology(path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trunk = ElephantTrunk()
    topo = trunk.topology
    x = topo.rest_positions_m
    fig = plt.figure(figsize=(11, 6))
    side = fig.add_subplot(1, 2, 1)
    for (i, j), kind in zip(topo.rods, topo.rod_kind):
        if kind in ("diagonal", "ring"):
            continue
        side.plot(x[[i, j], 0], x[[i, j], 2], color=COLOURS[kind], lw=1.2)
    side.scatter(x[:, 0], x[:, 2], s=8, c="k", zorder=3)
    side.scatter(x[:5, 0], x[:5, 2], s=40, marker="s", c="k", label="fixed base section")
    side.set_aspect("equal")
    side.set_xlabel("x (m, dorsal +)")
    side.set_ylabel("z (m)")
    side.set_title("10 sections x 5 nodes, side view (x-z)")
    for name, c in COLOURS.items():
        side.plot([], [], color=c, label=name)
    side.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))

    seg = fig.add_subplot(1, 2, 2, projection="3d")
    k = 4
    nodes = set(range(5 * k, 5 * k + 10))
    for (i, j), kind in zip(topo.rods, topo.rod_kind):
        if i in nodes and j in nodes:
            seg.plot(*x[[i, j]].T, color=COLOURS[kind], lw=1.5)
    for n in sorted(nodes):
        seg.text(*x[n], f"{NODE_NAMES[n % 5]}{n // 5 + 1}", fontsize=8)
    seg.set_title(f"segment {k + 1}: sections {k + 1}-{k + 2}, all rod kinds")
    seg.set_box_aspect((1, 1, 0.8))
    counts = trunk.n_rods_by_kind()
    fig.suptitle("Elephant trunk rod model: " + ", ".join(f"{v} {k}" for k, v in counts.items()), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    draw_topology(sys.argv[1] if len(sys.argv) > 1 else "docs/img/elephant_topology.png")
