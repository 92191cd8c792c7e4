"""The elephant trunk rod model: topology plus per-rod stiffness, damping and the force map.

Contract: ``ElephantTrunk(geometry, youngs_modulus_Pa, effects)`` is an immutable model.
It exposes the counts (``n_nodes`` 50, ``n_dof`` 150), the rest truss, per-rod axial
stiffness ``E A / L0`` (N/m) and Kelvin-Voigt damping ``tau * E A / L0`` (N s/m), node
masses, and :meth:`rod_tensions`, which maps the paper's per-segment force variables
(dF_L, F_mL, F_R) to per-rod active tensions.

Young's modulus may be one number (the paper's apparent 1e6 Pa), a (proximal, middle,
distal) triple applied to rods whose midpoint lies in the first, second or last third of
the arc length (the paper's Table S1 regions, three segments each), or a callable of arc
length in metres. Effects (``trunklab.datagen.effects.elephant``) multiply the modulus rod by rod and
add retardation time or a hydrostatic bulk modulus; strength 0 leaves every array
bit-for-bit unchanged.

Active forces. Per segment i: the dorsal longitudinal rod carries F_mL + dF_L/2, the
ventral one F_mL - dF_L/2, the two lateral ones F_mL (they take part in shortening, not in
planar bending) and each of the four radial rods of the segment's distal section carries
F_R. Muscles only pull: per-rod tensions are clipped at 0 N.

Baseline damping (documented, always on unless set to 0): Kelvin-Voigt rods with
retardation time ``baseline_retardation_time_s`` = 0.5 ms (damps the fast rod modes that a
100 Hz recording cannot resolve) and a mass-proportional drag ``baseline_drag_per_s`` =
2 /s (about 15 % of critical for the 1.1 Hz first bending mode of the hanging trunk, which
tissue damping alone would leave almost undamped).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Callable, Sequence

import numpy as np

from trunklab.datagen.elephant.geometry import FAMILIES, Topology, TrunkGeometry, build_topology
from trunklab.datagen.elephant.hydrostatics import build_segment_volumes
from trunklab.datagen.elephant.rods import RodSystem
from trunklab.datagen.errors import InputError

GRAVITY_M_S2 = 9.81
APPARENT_YOUNGS_MODULUS_PA = 1.0e6  # seed 001, after Wilson et al.'s apparent trunk stiffness
N_FORCE_VARIABLES = 3  # dF_L, F_mL, F_R per segment

ModulusSpec = float | Sequence[float] | Callable[[np.ndarray], np.ndarray]


class ElephantTrunk:
    """A rod model of the trunk. Parameters are stored and validated here, arrays derived once."""

    def __init__(
        self,
        geometry: TrunkGeometry | None = None,
        youngs_modulus_Pa: ModulusSpec = APPARENT_YOUNGS_MODULUS_PA,
        effects: Sequence = (),
        baseline_retardation_time_s: float = 5.0e-4,
        baseline_drag_per_s: float = 2.0,
        gravity_m_s2: float = GRAVITY_M_S2,
    ):
        self.geometry = (geometry or TrunkGeometry()).validate()
        self.youngs_modulus_Pa = youngs_modulus_Pa
        self.effects = tuple(effects)
        for eff in self.effects:
            if getattr(eff, "model", None) != "elephant":
                raise InputError(f"effect {getattr(eff, 'name', eff)!r} is not an elephant effect")
            eff.validate()
        for name, value in (("baseline_retardation_time_s", baseline_retardation_time_s),
                            ("baseline_drag_per_s", baseline_drag_per_s)):
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be >= 0, got {value!r}")
        self.baseline_retardation_time_s = float(baseline_retardation_time_s)
        self.baseline_drag_per_s = float(baseline_drag_per_s)
        self.gravity_m_s2 = float(gravity_m_s2)
        self.topology: Topology = build_topology(self.geometry)
        self.rod_youngs_modulus_Pa = self._rod_moduli()

    # -- counts and rest state -------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.topology.n_nodes

    @property
    def n_dof(self) -> int:
        return 3 * self.n_nodes

    @property
    def n_segments(self) -> int:
        return self.geometry.n_segments

    @property
    def rods(self) -> np.ndarray:
        return self.topology.rods

    @property
    def rod_family(self) -> np.ndarray:
        return self.topology.rod_family

    @property
    def rest_positions_m(self) -> np.ndarray:
        return self.topology.rest_positions_m

    @property
    def node_mass_kg(self) -> np.ndarray:
        return self.topology.node_mass_kg

    @property
    def total_mass_kg(self) -> float:
        return float(self.node_mass_kg.sum())

    @property
    def length_m(self) -> float:
        return self.geometry.length_m

    def n_rods_by_family(self) -> dict[str, int]:
        return {f: int(np.sum(self.rod_family == f)) for f in FAMILIES}

    def n_rods_by_kind(self) -> dict[str, int]:
        kinds, counts = np.unique(self.topology.rod_kind, return_counts=True)
        return {str(k): int(c) for k, c in zip(kinds, counts)}

    # -- constitutive arrays ---------------------------------------------------------------
    def _rod_moduli(self) -> np.ndarray:
        topo = self.topology
        spec = self.youngs_modulus_Pa
        arc = topo.rod_arc_m
        if callable(spec):
            modulus = np.asarray(spec(arc), dtype=float) * np.ones_like(arc)
        elif np.ndim(spec) == 0:
            modulus = np.full(arc.shape, float(spec))
        else:
            regions = np.asarray(spec, dtype=float)
            if regions.shape != (3,):
                raise InputError("youngs_modulus_Pa: give one number, a (proximal, middle, distal) "
                                 "triple or a callable of arc length")
            third = np.minimum((3.0 * arc / self.length_m).astype(int), 2)
            modulus = regions[third]
        if not np.all(np.isfinite(modulus)) or np.any(modulus <= 0):
            raise InputError(f"youngs_modulus_Pa must be > 0 everywhere, got min {np.min(modulus)!r}")
        frac = arc / self.length_m
        for eff in self.effects:
            modulus = modulus * eff.modulus_factor(frac, topo.rod_family, topo.rod_kind)
        return modulus

    @cached_property
    def rod_stiffness_N_m(self) -> np.ndarray:
        t = self.topology
        return self.rod_youngs_modulus_Pa * t.rod_area_m2 / t.rod_rest_length_m

    @property
    def retardation_time_s(self) -> float:
        return self.baseline_retardation_time_s + sum(e.retardation_time_s() for e in self.effects)

    @cached_property
    def rod_damping_N_s_m(self) -> np.ndarray:
        return self.retardation_time_s * self.rod_stiffness_N_m

    # -- active force map ------------------------------------------------------------------
    @cached_property
    def force_map(self) -> np.ndarray:
        """(R, 3 * n_segments): rod tension = force_map @ [dF_L, F_mL, F_R per segment]."""
        t = self.topology
        nseg = self.n_segments
        out = np.zeros((t.n_rods, N_FORCE_VARIABLES * nseg))
        for r, (kind, seg) in enumerate(zip(t.rod_kind, t.rod_segment)):
            if seg < 0:
                continue
            col = N_FORCE_VARIABLES * seg
            if kind == "dorsal":
                out[r, col], out[r, col + 1] = 0.5, 1.0
            elif kind == "ventral":
                out[r, col], out[r, col + 1] = -0.5, 1.0
            elif kind == "lateral":
                out[r, col + 1] = 1.0
            elif kind == "radial":
                out[r, col + 2] = 1.0
        return out

    @cached_property
    def muscle_rods(self) -> np.ndarray:
        return np.flatnonzero(np.isin(self.rod_family, ("longitudinal", "radial")))

    def rod_tensions(self, segment_forces_N: np.ndarray) -> np.ndarray:
        """Per-rod active tension (..., R) from per-segment forces (..., n_segments, 3), >= 0."""
        f = np.asarray(segment_forces_N, dtype=float)
        if f.shape[-2:] != (self.n_segments, N_FORCE_VARIABLES):
            raise InputError(f"segment forces must end in ({self.n_segments}, 3), got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise InputError("segment forces contain NaN or inf")
        flat = f.reshape(f.shape[:-2] + (-1,))
        return np.maximum(flat @ self.force_map.T, 0.0)

    @cached_property
    def rod_system(self) -> RodSystem:
        """The truss as plain arrays for the solvers in :mod:`trunklab.datagen.elephant.rods`."""
        t = self.topology
        fixed = np.zeros(self.n_nodes, dtype=bool)
        fixed[t.fixed_nodes] = True
        return RodSystem(
            rods=t.rods,
            stiffness_N_m=self.rod_stiffness_N_m,
            rest_length_m=t.rod_rest_length_m,
            damping_N_s_m=self.rod_damping_N_s_m,
            node_mass_kg=t.node_mass_kg,
            fixed=fixed,
            gravity_m_s2=np.array([0.0, 0.0, -self.gravity_m_s2]),
            drag_per_s=self.baseline_drag_per_s,
            volumes=(build_segment_volumes(t.rest_positions_m, self.bulk_modulus_Pa)
                     if self.bulk_modulus_Pa > 0 else None),
        )

    @property
    def bulk_modulus_Pa(self) -> float:
        """Bulk modulus of the segments' enclosed tissue (0: the paper's pure rod model)."""
        return float(sum(getattr(e, "bulk_modulus_Pa", lambda: 0.0)() for e in self.effects))

    def without_damping(self) -> "ElephantTrunk":
        """The same trunk with every damping term set to zero (for energy checks)."""
        return ElephantTrunk(self.geometry, self.youngs_modulus_Pa,
                             tuple(e for e in self.effects if e.retardation_time_s() == 0),
                             baseline_retardation_time_s=0.0, baseline_drag_per_s=0.0,
                             gravity_m_s2=self.gravity_m_s2)

    def describe(self) -> str:
        names = ", ".join(f"{e.name}={e.strength:g}" for e in self.effects) or "none"
        return f"ElephantTrunk(E={self.youngs_modulus_Pa!r}, effects={names})"
