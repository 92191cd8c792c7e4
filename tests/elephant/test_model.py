"""The model's counts, mass distribution and rest stiffness against the paper and closed forms."""

import math

import numpy as np
import pytest

from trunklab.datagen.elephant import ElephantTrunk, TrunkGeometry
from trunklab.datagen.elephant.info import model_info


def test_counts_and_mass():
    info = model_info()
    assert (info["n_nodes"], info["n_dof"], info["n_segments"]) == (50, 150, 9)
    assert info["n_rods"] == {"longitudinal": 36, "radial": 36, "connective": 117}
    assert info["total_mass_kg"] == pytest.approx(100.0, rel=1e-12)
    assert info["length_m"] == 1.85
    assert 900 < info["density_kg_m3"] < 1100  # soft tissue


def test_section_masses_follow_frustum_volumes():
    g = TrunkGeometry()
    masses = g.section_masses_kg()
    # Section 2's tributary slice runs from s = h/2 to 3h/2 of a cone frustum.
    h = g.segment_length_m
    r = lambda s: g.base_radius_m + (g.tip_radius_m - g.base_radius_m) * s / g.length_m
    r0, r1 = r(0.5 * h), r(1.5 * h)
    expected = g.density_kg_m3 * math.pi * h * (r0**2 + r0 * r1 + r1**2) / 3
    assert masses[1] == pytest.approx(expected, rel=1e-12)
    assert np.all(np.diff(masses[1:]) < 0)  # decreasing base to tip


def test_longitudinal_rods_reproduce_continuum_bending_stiffness():
    trunk = ElephantTrunk()
    topo = trunk.topology
    g = trunk.geometry
    k = 3
    rods = [n for n in range(topo.n_rods) if topo.rod_segment[n] == k and topo.rod_family[n] == "longitudinal"]
    s = g.section_arc_m()
    r = 0.5 * (g.radius_at(s[k]) + g.radius_at(s[k + 1]))
    # Bending about y: sum E A x^2 over the four rods at their mean x offsets.
    x = 0.5 * (topo.rest_positions_m[topo.rods[rods, 0], 0] + topo.rest_positions_m[topo.rods[rods, 1], 0])
    ei = np.sum(trunk.rod_youngs_modulus_Pa[rods] * topo.rod_area_m2[rods] * x**2)
    assert ei == pytest.approx(1e6 * math.pi * r**4 / 4, rel=1e-9)


def test_region_moduli_and_callable():
    trunk = ElephantTrunk(youngs_modulus_Pa=(2e6, 1e6, 5e5))
    arc = trunk.topology.rod_arc_m / trunk.length_m
    e = trunk.rod_youngs_modulus_Pa
    assert np.all(e[arc < 1 / 3] == 2e6) and np.all(e[arc > 2 / 3] == 5e5)
    lin = ElephantTrunk(youngs_modulus_Pa=lambda s: 1e6 * (1 - 0.5 * s / 1.85))
    assert lin.rod_youngs_modulus_Pa == pytest.approx(1e6 * (1 - 0.5 * arc))


def test_cli_model_info(capsys):
    import json

    from trunklab.datagen.cli import main

    assert main(["model", "info", "elephant", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["n_nodes"] == 50 and payload["n_dof"] == 150
    assert sum(payload["n_rods"].values()) == payload["n_rods_total"] == 189
