"""Trunk geometry: 10 cross-sections x 5 nodes, the rod topology, masses and rod areas.

Contract: :class:`TrunkGeometry` holds the paper's defaults (Agabiti et al., "Stereotypical
force patterns of the elephant trunk in planar reaching movements", seed 001) and
:func:`build_topology` turns it into plain arrays: rest node positions (50, 3), node masses
(50,), rod end indices (R, 2), rod families/kinds, rest lengths and cross-section areas.

Frame and naming. The base (section 1 in the paper's numbering, index 0 here) is fixed at
the origin and the rest trunk hangs straight down the -z axis, so gravity (-z) loads it
axially. Section k sits at arc length s_k = k * length / 9. Its five nodes are, in order,
O (centre), P (dorsal, +x), B (lateral, +y), Q (ventral, -x), A (lateral, -y); node index is
5 * k + j. Planar reaching bends the trunk in the x-z plane.

Rods (axial only, pin-jointed):

* longitudinal muscles: P, B, Q and A lines between successive sections (4 per segment);
* radial muscles: O to each outer node of sections 1..9 (the base's radial rods join two
  fixed nodes and carry nothing, so they are left out);
* connective tissue, three kinds, each needed for a stable truss:
  - ``ring``: P-B, B-Q, Q-A, A-P in each moving section; with the radial spokes this makes
    each section rigid in its own plane;
  - ``diagonal``: both diagonals of each of the 4 side faces of a segment. Longitudinal rods
    lie in radial-axial planes, so without face diagonals a segment has zero stiffness
    against shear and twist. Crossing both diagonals keeps the x-z mirror symmetry, so a
    planar load gives a planar motion. They play the part of the crossed-helical connective
    fibres of muscular hydrostats: a cross-section shrunk by the radial muscles at
    constant diagonal length forces the segment to elongate;
  - ``core``: O_k to O_k+1. Without it the centre node, held only by four coplanar spokes,
    has no stiffness along the axis (a mechanism under axial gravity).

Areas are chosen so that each segment has the stiffness of the continuum cylinder it
stands for (radius r = mean of its two sections, height h):

* longitudinal A = pi r^2 / 8: four rods at radius r give the bending stiffness E pi r^4/4;
* core A = pi r^2 / 20: it only has to hold O along the axis; a core as stiff as the rest
  of the section (pi r^2 / 2) would lock the segment's length against radial contraction;
* diagonal A = kappa pi d^3 / (24 h), d the diagonal length: eight diagonals give the shear
  stiffness kappa G pi r^2 / h with G = E/3 (incompressible tissue) and kappa = 0.9;
* radial A = pi r h_k / 4, h_k the section's tributary length: a quarter of the section's
  slab, cut at mid-radius;
* ring A = 0.15 h_k r: compliant hoop tissue (a stiff hoop would resist the radial muscles'
  narrowing of the section, the very motion that elongates a muscular hydrostat).

Mass: the trunk is a cone frustum, base_radius_m to tip_radius_m; each section carries the
frustum slice between the midpoints of its neighbouring segments (half segments at the base
and tip), so the slices sum exactly to the whole, and the density is total mass / volume.
Each section's mass is split equally over its 5 nodes, as in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trunklab.datagen.errors import InputError

NODES_PER_SECTION = 5
NODE_NAMES = ("O", "P", "B", "Q", "A")  # centre, dorsal, lateral +y, ventral, lateral -y
OUTER_ANGLES_RAD = (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)  # P, B, Q, A about z from +x
FAMILIES = ("longitudinal", "radial", "connective")
CORE_AREA_FRACTION = 0.05  # of pi r^2
RING_AREA_FACTOR = 0.15  # ring area = factor * tributary length * radius
SHEAR_CORRECTION = 0.9  # Timoshenko factor of a solid circular section (about 6/7..0.9)


@dataclass(frozen=True)
class TrunkGeometry:
    """Shape and mass of the trunk (defaults: an adult African elephant, seed 001)."""

    length_m: float = 1.85
    total_mass_kg: float = 100.0
    n_sections: int = 10
    base_radius_m: float = 0.20  # a 100 kg frustum at ~983 kg/m^3 with a 5 cm tip
    tip_radius_m: float = 0.05  # the paper: "the physical radius of the trunk tip (around 5 cm)"

    def validate(self) -> "TrunkGeometry":
        if not (math.isfinite(self.length_m) and self.length_m > 0):
            raise InputError(f"length_m must be a positive length, got {self.length_m!r}")
        if not (math.isfinite(self.total_mass_kg) and self.total_mass_kg > 0):
            raise InputError(f"total_mass_kg must be positive, got {self.total_mass_kg!r}")
        if int(self.n_sections) != self.n_sections or self.n_sections < 3:
            raise InputError(f"n_sections must be an integer >= 3, got {self.n_sections!r}")
        for name in ("base_radius_m", "tip_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be > 0, got {value!r}")
        return self

    @property
    def n_segments(self) -> int:
        return self.n_sections - 1

    @property
    def segment_length_m(self) -> float:
        return self.length_m / self.n_segments

    def section_arc_m(self) -> np.ndarray:
        """Arc length of each section from the base, (n_sections,)."""
        return np.linspace(0.0, self.length_m, self.n_sections)

    def radius_at(self, arc_m) -> np.ndarray:
        """Cone radius at arc length(s) ``arc_m`` (linear taper)."""
        frac = np.asarray(arc_m, dtype=float) / self.length_m
        return self.base_radius_m + (self.tip_radius_m - self.base_radius_m) * frac

    def frustum_volume_m3(self, s0, s1) -> np.ndarray:
        """Volume of the cone slice between arc lengths s0 and s1."""
        r0, r1 = self.radius_at(s0), self.radius_at(s1)
        return math.pi * (np.asarray(s1) - np.asarray(s0)) * (r0**2 + r0 * r1 + r1**2) / 3.0

    @property
    def density_kg_m3(self) -> float:
        return self.total_mass_kg / float(self.frustum_volume_m3(0.0, self.length_m))

    def section_masses_kg(self) -> np.ndarray:
        """Mass of each section's tributary frustum slice, (n_sections,); sums to the total."""
        s = self.section_arc_m()
        bounds = np.concatenate(([0.0], 0.5 * (s[1:] + s[:-1]), [self.length_m]))
        return self.density_kg_m3 * self.frustum_volume_m3(bounds[:-1], bounds[1:])


@dataclass(frozen=True)
class Topology:
    """Plain arrays describing the truss at rest (see the module docstring)."""

    rest_positions_m: np.ndarray  # (N, 3)
    node_mass_kg: np.ndarray  # (N,)
    fixed_nodes: np.ndarray  # (5,) node indices of the base section
    rods: np.ndarray  # (R, 2) node indices (i, j)
    rod_family: np.ndarray  # (R,) one of FAMILIES
    rod_kind: np.ndarray  # (R,) dorsal|ventral|lateral|radial|ring|diagonal|core
    rod_segment: np.ndarray  # (R,) segment 0..8 whose active force it carries (-1: none)
    rod_rest_length_m: np.ndarray  # (R,)
    rod_area_m2: np.ndarray  # (R,)
    rod_arc_m: np.ndarray  # (R,) arc length of the rod's midpoint at rest

    @property
    def n_nodes(self) -> int:
        return int(self.rest_positions_m.shape[0])

    @property
    def n_rods(self) -> int:
        return int(self.rods.shape[0])


def section_node(k: int, name: str) -> int:
    """Index of node ``name`` (O, P, B, Q, A) of section ``k`` (0 = base)."""
    return NODES_PER_SECTION * k + NODE_NAMES.index(name)


def build_topology(geometry: TrunkGeometry) -> Topology:
    """The rest truss of ``geometry`` (validated)."""
    g = geometry.validate()
    n_sec = int(g.n_sections)
    s = g.section_arc_m()
    r = g.radius_at(s)
    h = g.segment_length_m
    tributary = np.full(n_sec, h)
    tributary[[0, -1]] = 0.5 * h

    pos = np.zeros((n_sec * NODES_PER_SECTION, 3))
    for k in range(n_sec):
        pos[NODES_PER_SECTION * k] = (0.0, 0.0, -s[k])
        for j, ang in enumerate(OUTER_ANGLES_RAD, start=1):
            pos[NODES_PER_SECTION * k + j] = (r[k] * math.cos(ang), r[k] * math.sin(ang), -s[k])
    mass = np.repeat(g.section_masses_kg() / NODES_PER_SECTION, NODES_PER_SECTION)

    rows: list[tuple[int, int, str, str, int, float]] = []  # i, j, family, kind, segment, area
    outer = NODE_NAMES[1:]
    long_kind = {"P": "dorsal", "Q": "ventral", "B": "lateral", "A": "lateral"}
    for k in range(n_sec - 1):
        r_mean = 0.5 * (r[k] + r[k + 1])
        for name in outer:
            rows.append((section_node(k, name), section_node(k + 1, name), "longitudinal",
                         long_kind[name], k, math.pi * r_mean**2 / 8.0))
    for k in range(1, n_sec):
        for name in outer:
            rows.append((section_node(k, "O"), section_node(k, name), "radial", "radial",
                         k - 1, math.pi * r[k] * tributary[k] / 4.0))
    for k in range(1, n_sec):
        for a, b in zip(outer, outer[1:] + outer[:1]):
            rows.append((section_node(k, a), section_node(k, b), "connective", "ring", -1,
                         RING_AREA_FACTOR * tributary[k] * r[k]))
    for k in range(n_sec - 1):
        r_mean = 0.5 * (r[k] + r[k + 1])
        diag = math.sqrt(h**2 + 2.0 * r_mean**2)
        area = SHEAR_CORRECTION * math.pi * diag**3 / (24.0 * h)
        for a, b in zip(outer, outer[1:] + outer[:1]):
            rows.append((section_node(k, a), section_node(k + 1, b), "connective", "diagonal", -1, area))
            rows.append((section_node(k, b), section_node(k + 1, a), "connective", "diagonal", -1, area))
        rows.append((section_node(k, "O"), section_node(k + 1, "O"), "connective", "core", -1,
                     CORE_AREA_FRACTION * math.pi * r_mean**2))

    rods = np.array([(i, j) for i, j, *_ in rows], dtype=np.int64)
    rest_len = np.linalg.norm(pos[rods[:, 1]] - pos[rods[:, 0]], axis=1)
    node_arc = np.repeat(s, NODES_PER_SECTION)
    return Topology(
        rest_positions_m=pos,
        node_mass_kg=mass,
        fixed_nodes=np.arange(NODES_PER_SECTION),
        rods=rods,
        rod_family=np.array([row[2] for row in rows]),
        rod_kind=np.array([row[3] for row in rows]),
        rod_segment=np.array([row[4] for row in rows], dtype=np.int64),
        rod_rest_length_m=rest_len,
        rod_area_m2=np.array([row[5] for row in rows]),
        rod_arc_m=0.5 * (node_arc[rods[:, 0]] + node_arc[rods[:, 1]]),
    )
