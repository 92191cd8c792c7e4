"""``trunklab model info elephant``: the rod model's counts as a JSON-ready dict."""

from __future__ import annotations

from trunklab.datagen.elephant.dynamics import default_time_step
from trunklab.datagen.elephant.statics import natural_frequencies_hz, static_equilibrium
from trunklab.datagen.elephant.trunk import ElephantTrunk


def model_info() -> dict:
    """n_nodes, n_dof, n_rods (by family), total_mass_kg, length_m and a few derived figures."""
    trunk = ElephantTrunk()
    hanging = static_equilibrium(trunk.rod_system, None, rest_positions_m=trunk.rest_positions_m)
    modes_hz, _ = natural_frequencies_hz(trunk.rod_system, hanging, n_modes=6)
    return {
        "model": "elephant",
        "n_nodes": trunk.n_nodes,
        "n_dof": trunk.n_dof,
        "n_free_dof": int(trunk.rod_system.free_dofs.size),
        "n_sections": int(trunk.geometry.n_sections),
        "n_segments": trunk.n_segments,
        "n_rods": trunk.n_rods_by_family(),
        "n_rods_by_kind": trunk.n_rods_by_kind(),
        "n_rods_total": int(trunk.topology.n_rods),
        "total_mass_kg": trunk.total_mass_kg,
        "length_m": trunk.length_m,
        "youngs_modulus_Pa": float(trunk.youngs_modulus_Pa),
        "density_kg_m3": trunk.geometry.density_kg_m3,
        "section_mass_kg": [float(m) for m in trunk.geometry.section_masses_kg()],
        "hanging_modes_hz": [float(f) for f in modes_hz],
        "stable_dt_s": default_time_step(trunk),
    }
