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
from numba import njit

from trunklab.datagen.errors import InputError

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
    if x.ndim < 2 or x.shape[-1] != 3 or x.shape[-2] % nodes_per_section:
        raise InputError(f"positions must be (..., 5 * sections, 3), got {x.shape}")
    # max and min see a NaN or an inf without a boolean array the size of x
    if x.size and not (np.isfinite(x.max()) and np.isfinite(x.min())):
        raise InputError("positions contain NaN or inf")
    frames = np.ascontiguousarray(x.reshape((-1,) + x.shape[-2:]))
    volumes = _frame_volumes(frames, nodes_per_section).reshape(x.shape[:-2])
    return volumes[()] if volumes.ndim == 0 else volumes  # one frame: a scalar


# Compiled: written with numpy arrays of (frame, segment, face, xyz), the volumes of a
# sweep shard (24 reaches x 201 frames) took as long as its rod dynamics, most of it in
# allocating and first touching the temporaries.
@njit(cache=True, nogil=True)
def _frame_volumes(x, nodes_per_section):
    n_frames, n_nodes = x.shape[0], x.shape[1]
    n_sections, n_ring = n_nodes // nodes_per_section, nodes_per_section - 1
    out = np.empty(n_frames)
    for f in range(n_frames):
        total = 0.0
        for s in range(n_sections - 1):
            # Reference point: the segment's base centre, so the base fan adds nothing.
            base, top = s * nodes_per_section, (s + 1) * nodes_per_section
            segment = 0.0
            for j in range(n_ring):
                lo, lo_n = base + 1 + j, base + 1 + (j + 1) % n_ring
                hi, hi_n = top + 1 + j, top + 1 + (j + 1) % n_ring
                m0 = 0.25 * (x[f, lo, 0] + x[f, lo_n, 0] + x[f, hi, 0] + x[f, hi_n, 0])
                m1 = 0.25 * (x[f, lo, 1] + x[f, lo_n, 1] + x[f, hi, 1] + x[f, hi_n, 1])
                m2 = 0.25 * (x[f, lo, 2] + x[f, lo_n, 2] + x[f, hi, 2] + x[f, hi_n, 2])
                face = _tetrahedron(x, f, x[f, top, 0], x[f, top, 1], x[f, top, 2], hi, hi_n, base)
                face += _tetrahedron(x, f, m0, m1, m2, lo, lo_n, base)
                face += _tetrahedron(x, f, m0, m1, m2, lo_n, hi_n, base)
                face += _tetrahedron(x, f, m0, m1, m2, hi_n, hi, base)
                face += _tetrahedron(x, f, m0, m1, m2, hi, lo, base)
                segment += face
            total += abs(segment)
        out[f] = total
    return out


@njit(cache=True, nogil=True, inline="always")
def _tetrahedron(x, f, a0, a1, a2, b, c, p):
    """Signed volume ((b - a) x (c - a)) . (p - a) / 6 of point a and nodes b, c, p."""
    u0, u1, u2 = x[f, b, 0] - a0, x[f, b, 1] - a1, x[f, b, 2] - a2
    v0, v1, v2 = x[f, c, 0] - a0, x[f, c, 1] - a1, x[f, c, 2] - a2
    w0, w1, w2 = x[f, p, 0] - a0, x[f, p, 1] - a1, x[f, p, 2] - a2
    return ((u1 * v2 - u2 * v1) * w0 + (u2 * v0 - u0 * v2) * w1 + (u0 * v1 - u1 * v0) * w2) / 6.0
