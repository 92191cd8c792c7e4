"""Kinematics against closed forms: circular arcs (curvature, chord length), pyramid-frustum
volume, invariance under rigid motion, and the paper's movement-class thresholds."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trunklab.datagen.elephant import ElephantTrunk, movement_class, segment_curvature, segment_lengths
from trunklab.datagen.elephant.kinematics import segment_curvature_components, segment_curvature_signed, trunk_volume


def arc(kappa_per_m, spacing_m=0.2, n=10):
    """Points on a circle in the x-z plane, hanging from the origin along -z, bending to +x."""
    s = spacing_m * np.arange(n)
    if kappa_per_m == 0:
        return np.stack([0 * s, 0 * s, -s], -1)
    th = kappa_per_m * s
    return np.stack([(1 - np.cos(th)) / kappa_per_m, 0 * s, -np.sin(th) / kappa_per_m], -1)


@pytest.mark.parametrize("kappa", [0.3, 1.5, 4.0])
def test_circular_arc_curvature_and_length(kappa):
    c = arc(kappa)
    assert segment_curvature(c) == pytest.approx(np.full(9, np.degrees(kappa)), rel=1e-9)
    assert segment_lengths(c) == pytest.approx(np.full(9, 2 * np.sin(0.1 * kappa) / kappa), rel=1e-12)
    k_alpha, k_beta = segment_curvature_components(c)
    assert k_alpha == pytest.approx(np.full(9, np.degrees(kappa)), rel=1e-9)  # dorsal bend > 0
    assert np.abs(k_beta).max() < 1e-9


def s_curve(kappa_per_m, spacing_m=0.2, n=10, turn=5):
    """Two tangent circular arcs in the x-z plane: sections 0..turn bend dorsally (+x) with
    curvature kappa, the rest ventrally with -kappa (point-symmetric about section ``turn``)."""
    first = arc(kappa_per_m, spacing_m, turn + 1)
    # The second arc is the first rotated by pi about the turn point, walked outward.
    mirrored = 2 * first[-1] - first[::-1]
    return np.concatenate([first, mirrored[1 : n - turn]])


def test_signed_curvature_tells_dorsal_from_ventral():
    kappa = 1.5
    dorsal = arc(kappa)
    ventral = dorsal * np.array([-1.0, 1.0, 1.0])  # mirror image through the y-z plane
    expected = np.full(9, np.degrees(kappa))
    assert segment_curvature_signed(dorsal) == pytest.approx(expected, rel=1e-9)
    assert segment_curvature_signed(ventral) == pytest.approx(-expected, rel=1e-9)
    assert segment_curvature(ventral) == pytest.approx(expected, rel=1e-9)  # the norm cannot
    # One reach bending both ways: the sign flips at the inflection, the norm does not.
    signed, norm = segment_curvature_signed(s_curve(kappa)), segment_curvature(s_curve(kappa))
    assert np.all(signed[:5] > 0) and np.all(signed[5:] < 0) and np.all(norm > 0)
    # Away from the inflection section the section tangents are exact (neighbours on one
    # arc); the two segments that meet there see a chord, not the tangent, at that section.
    away = np.r_[0:4, 6:9]
    assert signed[away] == pytest.approx(np.degrees(kappa) * np.sign(signed[away]), rel=1e-9)


def test_curvature_invariant_under_rigid_motion_and_batched():
    c = arc(2.0)
    rot = Rotation.from_euler("zyx", [0.4, -0.3, 1.1]).as_matrix()
    moved = c @ rot.T + np.array([0.3, -1.0, 2.0])
    assert segment_curvature(moved) == pytest.approx(segment_curvature(c), rel=1e-9)
    batch = np.stack([c, moved, arc(0.5)])
    assert segment_curvature(batch)[2] == pytest.approx(np.full(9, np.degrees(0.5)), rel=1e-9)


def test_volume_of_pyramid_frustum_and_rigid_invariance():
    trunk = ElephantTrunk()
    g = trunk.geometry
    r = g.radius_at(g.section_arc_m())
    area = 2 * r**2  # square with circumradius r
    h = g.segment_length_m
    exact = np.sum(h / 3 * (area[:-1] + area[1:] + np.sqrt(area[:-1] * area[1:])))
    x = trunk.rest_positions_m
    assert trunk_volume(x) == pytest.approx(exact, rel=1e-12)
    rot = Rotation.from_euler("xyz", [0.7, 0.2, -1.3]).as_matrix()
    assert trunk_volume(x @ rot.T + 5.0) == pytest.approx(exact, rel=1e-10)
    # Uniform stretch by a factor s scales volume by s^3.
    assert trunk_volume(1.1 * x) == pytest.approx(1.1**3 * exact, rel=1e-12)


def test_movement_class_thresholds():
    straight = np.repeat(arc(0.0)[None], 5, 0)
    assert movement_class(straight) == "none"
    bend = np.stack([arc(0.0), arc(np.radians(25.0))])  # 25 deg/m > 20 deg/m
    assert movement_class(bend) == "B"
    below = np.stack([arc(0.0), arc(np.radians(15.0))])
    assert movement_class(below) == "none"
    stretched = np.stack([arc(0.0), arc(np.radians(25.0), spacing_m=0.225)])  # +0.025 m
    assert movement_class(stretched) == "BE"
