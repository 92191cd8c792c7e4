"""The PyElastica truth generator (tests/foreign/elephant_truth.py) against closed forms, and its independence.

The end-to-end scores (null files report nothing, planted files name their effect) are
the scorecard's (``python tests/foreign/elephant_scorecard.py``, docs/diagnosis.md): one
calibrated diagnosis of a PyElastica file takes minutes, not the seconds a suite allows.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("elastica")

HERE = Path(__file__).resolve().parent

_SCRIPT = """
import json, sys
sys.path.insert(0, {here!r})
import elephant_truth as et
frame, truth = et.generate("none", 0.0, 5, n_reaches=1, duration_range_s=(0.3, 0.3), noise_m=0.0)
tip = frame[frame.section == 10]
print(json.dumps({{"tip_z": float(tip.z_m.iloc[0]), "tip_x": float(tip.x_m.iloc[0]),
                  "bent_tip_x": float(tip.x_m.iloc[-1]), "bent_y": float(frame.y_m.abs().max()),
                  "columns": list(frame.columns), "rows": len(frame),
                  "trunklab": sorted(m for m in sys.modules if m.startswith("trunklab"))}}))
"""


@pytest.fixture(scope="module")
def generated() -> dict:
    out = subprocess.run([sys.executable, "-c", _SCRIPT.format(here=str(HERE))], capture_output=True,
                         text=True, timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_generator_imports_no_trunklab_and_writes_the_backbone_schema(generated):
    assert generated["trunklab"] == []
    assert generated["columns"] == ["trial", "movement_class", "t_s", "section", "x_m", "y_m", "z_m"]
    assert generated["rows"] == 31 * 10  # 0.3 s at 100 Hz, both ends, 10 sections


def test_hanging_rod_stretches_as_the_closed_form_says(generated):
    """Under gravity alone (a reach's start) the rod hangs straight, and its tip sinks by the sum over
    elements of l_i T_i / (E A_i - T_i), T_i the weight below element i (PyElastica's
    stress is E A (e - 1) / e for a dilatation e), computed here from the rod's own
    geometry and not from the simulation."""
    import elephant_truth as et

    n = et.N_ELEMENTS
    edges = np.linspace(0.0, 1.0, n + 1)
    radius = et.BASE_RADIUS_M + (et.TIP_RADIUS_M - et.BASE_RADIUS_M) * 0.5 * (edges[1:] + edges[:-1])
    element_mass = et.MASS_KG * radius**2 / np.sum(radius**2)
    node_mass = np.zeros(n + 1)
    node_mass[:-1] += 0.5 * element_mass
    node_mass[1:] += 0.5 * element_mass
    below = np.array([node_mass[i + 1:].sum() for i in range(n)]) * et.GRAVITY_M_S2
    area_stiffness = et.YOUNGS_MODULUS_PA * np.pi * radius**2
    stretch = np.sum(et.LENGTH_M / n * below / (area_stiffness - below))
    assert generated["tip_x"] == pytest.approx(0.0, abs=1e-9)
    assert -generated["tip_z"] - et.LENGTH_M == pytest.approx(stretch, rel=0.02)
    assert stretch > 0.005  # a sag the check can see (about 8 mm)


def test_muscle_couples_bend_the_trunk_dorsally_in_its_plane(generated):
    assert generated["bent_tip_x"] > 0.05  # towards +x, the side our synergy's dF_L bends to
    assert generated["bent_y"] < 1e-9  # a planar reach stays planar


def test_movement_class_is_what_the_backbone_did():
    import elephant_truth as et

    base = np.zeros((3, 10, 3))
    base[:, :, 2] = -np.arange(10) * 0.2
    assert et.movement_class(base) == "B"
    stretched = base.copy()
    stretched[2, 5:, 2] -= 0.03  # segment 5 lengthens by 3 cm
    assert et.movement_class(stretched) == "BE"
