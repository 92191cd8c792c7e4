"""Parametric trunk topology: nodes on a sagittal spine curve, rib cage, pelvis, muscles.

Contract: :func:`build_topology` maps an :class:`Anthropometry` to a frozen
:class:`TrunkTopology` holding node positions (m; x lateral to the subject's left,
y anterior, z up, origin at the S1 body), two-node elements, each element's named group,
the fixed (pelvic) nodes and the T8 node. Counts are fixed by the model: 144 nodes and
335 beam elements, 174 of them muscle elements in named groups (seed 000).

All lengths are nominal values for de Leva's 1.741 m reference male, scaled by height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.human.anthropometry import Anthropometry

VERTEBRAE = tuple(f"T{i}" for i in range(1, 13)) + tuple(f"L{i}" for i in range(1, 6)) + ("S1",)
# Centre-to-centre spacing of consecutive vertebral bodies from T1–T2 down to L5–S1 (m):
# thoracic levels grow from 22 to 29 mm, lumbar levels are 31–39 mm (body plus disc).
_SPACING_M = np.concatenate([np.linspace(0.022, 0.029, 11), [0.031, 0.035, 0.037, 0.038, 0.039, 0.038]])
_LORDOSIS_DEPTH_M = 0.020  # anterior bulge of the lumbar curve
_KYPHOSIS_DEPTH_M = 0.035  # posterior bulge of the thoracic curve
_POSTERIOR_OFFSET_M = 0.050  # vertebral body centre to transverse process / lamina
_LATERAL_OFFSET_M = 0.030
# Rib hoops, ribs 1–12: half-width, antero-posterior semi-depth, fall of the anterior end.
_RIB_HALF_WIDTH_M = np.array([0.055, 0.075, 0.095, 0.110, 0.120, 0.128, 0.133, 0.135, 0.135, 0.132, 0.125, 0.110])
_RIB_SEMI_DEPTH_M = np.array([0.045, 0.060, 0.072, 0.082, 0.090, 0.095, 0.098, 0.100, 0.100, 0.098, 0.090, 0.080])
_RIB_DROP_M = np.array([0.030, 0.045, 0.060, 0.070, 0.080, 0.085, 0.090, 0.090, 0.090, 0.085, 0.060, 0.050])
_RIB_ANGLES_DEG = {"true": (40.0, 95.0, 145.0), "floating": (40.0, 80.0, 115.0)}
_PELVIS_M = {  # relative to S1; (x, y, z) with x for the left side
    "PSIS": (0.045, -0.060, 0.010), "iliac_crest": (0.130, -0.010, 0.060),
    "ASIS": (0.115, 0.090, 0.000), "iliopubic": (0.070, 0.070, -0.060),
}
_PUBIS_M = (0.0, 0.100, -0.100)

MUSCLE_GROUPS = (
    "multifidus", "longissimus", "iliocostalis", "rectus_abdominis", "external_oblique",
    "internal_oblique", "quadratus_lumborum", "psoas", "external_intercostals",
    "internal_intercostals",
)
SKELETAL_GROUPS = (
    "intervertebral_disc", "cervical_column", "head_link", "vertebral_posterior", "rib",
    "costal_cartilage", "sternum", "pelvis",
)


@dataclass(frozen=True)
class TrunkTopology:
    node_positions_m: np.ndarray  # (n_nodes, 3)
    node_names: tuple[str, ...]
    elements: np.ndarray  # (n_el, 2) node indices
    element_group: tuple[str, ...]
    fixed_nodes: np.ndarray  # node indices clamped in all six DOFs (pelvis and sacrum)
    t8_node: int

    @property
    def n_nodes(self) -> int:
        return len(self.node_names)

    @property
    def is_muscle(self) -> np.ndarray:
        return np.array([g in MUSCLE_GROUPS for g in self.element_group])

    def node(self, name: str) -> int:
        return self.node_names.index(name)


def spine_curve(height_scale: float) -> np.ndarray:
    """Vertebral body centres T1…S1 (18, 3) on a lordosis/kyphosis curve, S1 at the origin."""
    spacing = _SPACING_M[::-1] * height_scale  # from S1 upwards
    arc = np.concatenate([[0.0], np.cumsum(spacing)])
    lumbar_end = arc[6]  # T12: S1, L5 … L1 are the first six points, lordosis spans them
    anterior = np.where(
        arc <= lumbar_end,
        _LORDOSIS_DEPTH_M * height_scale * np.sin(np.pi * arc / lumbar_end),
        -_KYPHOSIS_DEPTH_M * height_scale * np.sin(np.pi * (arc - lumbar_end) / (arc[-1] - lumbar_end)),
    )
    # Keep the arc length of each segment: the vertical step shrinks where the curve bends.
    rise = np.sqrt(np.maximum(np.diff(arc) ** 2 - np.diff(anterior) ** 2, 0.0))
    vertical = np.concatenate([[0.0], np.cumsum(rise)])
    points = np.stack([np.zeros_like(arc), anterior, vertical], axis=1)
    return points[::-1]  # T1 first


def build_topology(anthropometry: Anthropometry) -> TrunkTopology:
    h = anthropometry.height_scale
    names: list[str] = []
    positions: list[np.ndarray] = []
    elements: list[tuple[int, int]] = []
    groups: list[str] = []

    def add_node(name: str, xyz) -> int:
        names.append(name)
        positions.append(np.asarray(xyz, float))
        return len(names) - 1

    def connect(a: int, b: int, group: str) -> None:
        elements.append((a, b))
        groups.append(group)

    spine = spine_curve(h)
    body = {v: add_node(v, p) for v, p in zip(VERTEBRAE, spine)}
    sides = {"L": 1.0, "R": -1.0}
    posterior = {}
    for v in VERTEBRAE[:-1]:
        for side, sign in sides.items():
            xyz = spine[VERTEBRAE.index(v)] + h * np.array([sign * _LATERAL_OFFSET_M, -_POSTERIOR_OFFSET_M, 0.0])
            posterior[v, side] = add_node(f"{v}_posterior_{side}", xyz)

    rib_nodes = {}
    for rib in range(1, 13):
        vertebra = spine[rib - 1]
        a, b, drop = _RIB_HALF_WIDTH_M[rib - 1] * h, _RIB_SEMI_DEPTH_M[rib - 1] * h, _RIB_DROP_M[rib - 1] * h
        angles = np.radians(_RIB_ANGLES_DEG["floating" if rib >= 11 else "true"])
        for side, sign in sides.items():
            for k, theta in enumerate(angles, start=1):
                xyz = vertebra + np.array([sign * a * np.sin(theta), 0.5 * b - b * np.cos(theta),
                                           -drop * 0.5 * (1.0 - np.cos(theta))])
                rib_nodes[rib, side, k] = add_node(f"rib{rib}_{side}_{k}", xyz)
    sternum = []
    for rib in range(1, 8):
        vertebra = spine[rib - 1]
        b, drop = _RIB_SEMI_DEPTH_M[rib - 1] * h, _RIB_DROP_M[rib - 1] * h
        sternum.append(add_node(f"sternum_{rib}", vertebra + np.array([0.0, 1.5 * b, -drop])))
    xiphoid = add_node("xiphoid", positions[sternum[-1]] + h * np.array([0.0, -0.010, -0.040]))
    pelvis = {}
    for part, (x, y, z) in _PELVIS_M.items():
        for side, sign in sides.items():
            pelvis[part, side] = add_node(f"{part}_{side}", h * np.array([sign * x, y, z]))
    pubis = add_node("pubis", h * np.array(_PUBIS_M))
    c7 = add_node("C7", spine[0] + h * np.array([0.0, 0.005, 0.022]))
    c4 = add_node("C4", positions[c7] + h * np.array([0.0, 0.015, 0.050]))
    head = add_node("head_com", positions[c4] + h * np.array([0.0, 0.020, 0.110]))

    # --- skeleton and passive tissue (161 elements) ---
    for upper, lower in zip(VERTEBRAE[:-1], VERTEBRAE[1:]):
        connect(body[upper], body[lower], "intervertebral_disc")
    connect(body["T1"], c7, "cervical_column")
    connect(c7, c4, "cervical_column")
    connect(c4, head, "head_link")
    for (v, side), node in posterior.items():
        connect(body[v], node, "vertebral_posterior")
    for rib in range(1, 13):
        for side in sides:
            chain = [body[f"T{rib}"]] + [rib_nodes[rib, side, k] for k in (1, 2, 3)]
            for a, b in zip(chain[:-1], chain[1:]):
                connect(a, b, "rib")
            if rib <= 7:
                connect(rib_nodes[rib, side, 3], sternum[rib - 1], "costal_cartilage")
            elif rib <= 10:  # false ribs join the cartilage of the rib above
                connect(rib_nodes[rib, side, 3], rib_nodes[rib - 1, side, 3], "costal_cartilage")
    for a, b in zip(sternum + [xiphoid], sternum[1:] + [xiphoid]):
        if a != b:
            connect(a, b, "sternum")
    for side in sides:
        connect(body["S1"], pelvis["PSIS", side], "pelvis")
        connect(pelvis["PSIS", side], pelvis["iliac_crest", side], "pelvis")
        connect(pelvis["iliac_crest", side], pelvis["ASIS", side], "pelvis")
        connect(pelvis["ASIS", side], pubis, "pelvis")

    # --- 174 muscle elements, 87 per side ---
    for side in sides:
        chain = [posterior[v, side] for v in VERTEBRAE[:-1]] + [pelvis["PSIS", side]]
        for i in range(len(chain) - 2):
            connect(chain[i], chain[i + 2], "multifidus")
        for i in range(len(chain) - 4):
            connect(chain[i], chain[i + 4], "longissimus")
        for rib in range(6, 13):
            connect(rib_nodes[rib, side, 1], pelvis["iliac_crest", side], "iliocostalis")
        for rib in range(1, 7):
            connect(rib_nodes[rib, side, 1], rib_nodes[rib + 6, side, 1], "iliocostalis")
        for rib in (5, 6, 7):
            connect(pubis, rib_nodes[rib, side, 3], "rectus_abdominis")
        for rib in range(5, 13):
            anchor = pelvis["ASIS", side] if rib <= 8 else pelvis["iliac_crest", side]
            connect(rib_nodes[rib, side, 2], anchor, "external_oblique")
        for rib in (10, 11, 12):
            connect(pelvis["iliac_crest", side], rib_nodes[rib, side, 3], "internal_oblique")
        for rib in (8, 9):
            connect(pelvis["ASIS", side], rib_nodes[rib, side, 3], "internal_oblique")
        connect(pelvis["iliac_crest", side], rib_nodes[12, side, 1], "quadratus_lumborum")
        for v in ("L1", "L2", "L3", "L4"):
            connect(pelvis["iliac_crest", side], posterior[v, side], "quadratus_lumborum")
        for v in ("T12", "L1", "L2", "L3", "L4", "L5"):
            connect(body[v], pelvis["iliopubic", side], "psoas")
        for rib in range(1, 12):
            connect(rib_nodes[rib, side, 2], rib_nodes[rib + 1, side, 2], "external_intercostals")
        for rib in range(1, 7):
            connect(rib_nodes[rib, side, 3], rib_nodes[rib + 1, side, 3], "internal_intercostals")

    fixed = [body["S1"], pubis] + list(pelvis.values())
    return TrunkTopology(
        node_positions_m=np.array(positions),
        node_names=tuple(names),
        elements=np.array(elements, dtype=int),
        element_group=tuple(groups),
        fixed_nodes=np.array(sorted(fixed), dtype=int),
        t8_node=body["T8"],
    )
