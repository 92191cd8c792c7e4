"""Trunk kinematics from backbone centres: one code path for the model and for measurements.

Contract: every function takes backbone centres shaped (..., n_sections, 3) in metres,
section 0 at the base, and works on any leading shape (a frame, a trial (n_t, 10, 3), a
batch). Model output and measured data go through exactly these functions.

* :func:`segment_lengths` (m): the paper's Eq. 1, the distance between successive centres.
* :func:`segment_curvature_components` and :func:`segment_curvature` (deg/m): Eqs. 2-3.
  Section frames are built from the centres alone, because measurements give only them:
  the tangent at an interior section is the direction of the chord through its two
  neighbours (exactly the arc tangent for equally spaced points on a circle); at the two
  end sections it is the neighbour's tangent reflected about the end chord (again exact on
  a circle). The rotation from section k's tangent to section k+1's is the rotation vector
  theta n (minimal rotation); its components on the frame's normal and binormal axes are
  alpha and beta. The normal axis starts as the global -y axis at the base (the bending
  axis of planar x-z reaching, oriented so that bending towards the dorsal side, +x, gives
  K_alpha > 0) and is parallel-transported along the backbone. The segment's
  arc length is recovered from its chord c and turning angle theta as
  c (theta/2) / sin(theta/2) (exact on a circular arc), so K = theta / arc.
* :func:`segment_curvature_signed` (deg/m): the in-plane component K_alpha alone, signed by
  the bending direction: > 0 when the segment turns towards the dorsal side (the +x, "P"
  side of the trunk's sections, which the clamped base keeps body-fixed), < 0 towards the
  ventral side. The norm K of Eq. 2 cannot tell a dorsal from a ventral bend, so a law
  linear in dF_L (Eq. 12) only holds for it on one-direction reaches; K_alpha is linear
  through zero in dF_L both ways.
* :func:`tip_position`: the last centre.
* :func:`movement_class`: "B" if some segment's curvature exceeds 20 deg/m at some time,
  "BE" if in addition some segment's length exceeds its initial length by 0.02 m, else
  "none" (the paper's thresholds).
* :func:`trunk_volume` (m^3): of the full 50-node truss, the closed polyhedron of each
  segment (two quadrilateral sections, four side faces) by the divergence theorem.
"""

from __future__ import annotations

import numpy as np

from datagen.errors import InputError

CURVATURE_THRESHOLD_DEG_M = 20.0
ELONGATION_THRESHOLD_M = 0.02
_REFERENCE_NORMAL = np.array([0.0, -1.0, 0.0])  # dorsal (+x) bending gives K_alpha > 0


def check_centres(centres_m, min_sections: int = 10) -> np.ndarray:
    """Validated float array (..., n_sections, 3); InputError naming what is wrong."""
    c = np.asarray(centres_m, dtype=float)
    if c.ndim < 2 or c.shape[-1] != 3:
        raise InputError(f"backbone centres must be (..., sections, 3), got shape {c.shape}")
    if c.shape[-2] < min_sections:
        raise InputError(f"backbone has {c.shape[-2]} sections; at least {min_sections} needed")
    if not np.all(np.isfinite(c)):
        raise InputError("backbone centres contain NaN or inf")
    return c


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n == 0):
        raise InputError("two successive backbone centres coincide (zero-length segment)")
    return v / n


def segment_lengths(centres_m) -> np.ndarray:
    """Eq. 1: centre-to-centre distance per segment, (..., n_sections - 1), metres."""
    c = check_centres(centres_m, min_sections=2)
    return np.linalg.norm(np.diff(c, axis=-2), axis=-1)


def section_tangents(centres_m) -> np.ndarray:
    """Unit tangent of each section, (..., n_sections, 3) (see the module docstring)."""
    c = check_centres(centres_m, min_sections=3)
    chords = _unit(np.diff(c, axis=-2))
    t = np.empty_like(c)
    t[..., 1:-1, :] = _unit(c[..., 2:, :] - c[..., :-2, :])

    def reflect(tan, chord):
        return 2.0 * np.sum(tan * chord, axis=-1, keepdims=True) * chord - tan

    t[..., 0, :] = reflect(t[..., 1, :], chords[..., 0, :])
    t[..., -1, :] = reflect(t[..., -2, :], chords[..., -1, :])
    return t


def _rotate(v, axis_unit, angle):
    """Rodrigues rotation of vectors v about unit axes by angles (broadcast)."""
    cos, sin = np.cos(angle)[..., None], np.sin(angle)[..., None]
    return (v * cos + np.cross(axis_unit, v) * sin
            + axis_unit * np.sum(axis_unit * v, axis=-1, keepdims=True) * (1.0 - cos))


def segment_curvature_components(centres_m) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3: (K_alpha, K_beta) per segment in deg/m, signed, (..., n_sections - 1) each."""
    c = check_centres(centres_m, min_sections=3)
    t = section_tangents(c)
    chord_len = segment_lengths(c)
    t0, t1 = t[..., :-1, :], t[..., 1:, :]
    axis = np.cross(t0, t1)
    sin_th = np.linalg.norm(axis, axis=-1)
    theta = np.arctan2(sin_th, np.sum(t0 * t1, axis=-1))
    safe = sin_th > 1e-15
    axis_unit = np.where(safe[..., None], axis / np.where(safe, sin_th, 1.0)[..., None], 0.0)
    half = 0.5 * theta
    arc = chord_len * np.where(half > 1e-8, half / np.where(half > 1e-8, np.sin(half), 1.0), 1.0)

    # Parallel-transport the normal axis from the base section along the tangents.
    normal = np.empty_like(t)
    n0 = _REFERENCE_NORMAL - np.sum(_REFERENCE_NORMAL * t[..., 0, :], axis=-1, keepdims=True) * t[..., 0, :]
    if np.any(np.linalg.norm(n0, axis=-1) < 1e-9):
        n0 = np.where((np.linalg.norm(n0, axis=-1) < 1e-9)[..., None], np.cross(t[..., 0, :], [1.0, 0, 0]), n0)
    normal[..., 0, :] = _unit(n0)
    for k in range(t.shape[-2] - 1):
        normal[..., k + 1, :] = _rotate(normal[..., k, :], axis_unit[..., k, :], theta[..., k])
    binormal = np.cross(t, normal)
    rot_vec = axis_unit * theta[..., None]
    alpha = np.sum(rot_vec * normal[..., :-1, :], axis=-1)
    beta = np.sum(rot_vec * binormal[..., :-1, :], axis=-1)
    to_deg_per_m = np.degrees(1.0) / arc
    return alpha * to_deg_per_m, beta * to_deg_per_m


def segment_curvature(centres_m) -> np.ndarray:
    """Eq. 2: K = sqrt(K_alpha^2 + K_beta^2) per segment, deg/m, (..., n_sections - 1)."""
    k_alpha, k_beta = segment_curvature_components(centres_m)
    return np.hypot(k_alpha, k_beta)


def segment_curvature_signed(centres_m) -> np.ndarray:
    """Signed in-plane curvature K_alpha per segment, deg/m, > 0 bending dorsally (+x)."""
    return segment_curvature_components(centres_m)[0]


def tip_position(centres_m) -> np.ndarray:
    """Position of the most distal centre, (..., 3)."""
    return check_centres(centres_m, min_sections=1)[..., -1, :]


def movement_class(centres_m, curvature_threshold_deg_m: float = CURVATURE_THRESHOLD_DEG_M,
                   elongation_threshold_m: float = ELONGATION_THRESHOLD_M) -> str:
    """"B", "BE" or "none" for one trial (n_t, n_sections, 3) by the paper's thresholds."""
    c = check_centres(centres_m)
    if c.ndim != 3:
        raise InputError(f"movement_class wants one trial (n_t, sections, 3), got {c.shape}")
    bends = bool(np.any(segment_curvature(c) > curvature_threshold_deg_m))
    lengths = segment_lengths(c)
    elongates = bool(np.any(lengths - lengths[0] > elongation_threshold_m))
    if bends and elongates:
        return "BE"
    return "B" if bends else "none"


def trunk_volume(positions_m, nodes_per_section: int = 5) -> np.ndarray:
    """Volume (m^3) enclosed by the truss's outer surface, (...,) for positions (..., N, 3).

    Each segment is the polyhedron with the two quadrilateral sections (fanned from their
    centres O) and four side faces (fanned from each face's mean point) as its boundary;
    the signed tetrahedra against the segment's first centre sum to its volume.
    """
    x = np.asarray(positions_m, dtype=float)
    if x.shape[-1] != 3 or x.shape[-2] % nodes_per_section:
        raise InputError(f"positions must be (..., 5 * sections, 3), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("positions contain NaN or inf")
    sec = x.reshape(x.shape[:-2] + (-1, nodes_per_section, 3))
    centre, ring = sec[..., 0, :], sec[..., 1:, :]
    ring_next = np.roll(ring, -1, axis=-2)
    # All segments at once, (..., segment, face, xyz); the reference point of each is its
    # base centre, so the base fan adds nothing.
    p = centre[..., :-1, None, :]
    top = centre[..., 1:, None, :]
    lo, lo_n = ring[..., :-1, :, :], ring_next[..., :-1, :, :]
    hi, hi_n = ring[..., 1:, :, :], ring_next[..., 1:, :, :]
    mid = 0.25 * (lo + lo_n + hi + hi_n)
    signed = _tetrahedron(top, hi, hi_n, p)
    for a, b in ((lo, lo_n), (lo_n, hi_n), (hi_n, hi), (hi, lo)):
        signed = signed + _tetrahedron(mid, a, b, p)
    return np.sum(np.abs(np.sum(signed, axis=-1)), axis=-1)


def _tetrahedron(a, b, c, p):
    """Signed volume ((b - a) x (c - a)) . (p - a) / 6, the cross product written out
    (``np.cross`` on these small trailing axes took most of a sweep's output time)."""
    u, v, w = b - a, c - a, p - a
    return ((u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]) * w[..., 0]
            + (u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]) * w[..., 1]
            + (u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]) * w[..., 2]) / 6.0
