"""Dorsal markers and their ellipse-fit reconstruction, as in the paper's motion capture.

Contract: :func:`synthesise_dorsal_markers` places ``n_markers`` markers per section on the
dorsal arc (angles within +-``half_angle_deg`` of the dorsal node P) of the circle through
the section's outer nodes, centred on O, in the section's plane, and adds Gaussian noise.
:func:`reconstruct_centres` does what the paper did with the real markers: fit a plane to
each row of markers (SVD), fit an ellipse in that plane (Fitzgibbon, Pilu & Fisher's direct
least-squares ellipse fit), and return the ellipse centres as the backbone. Markers only
cover the dorsal side (the ventral side and tip could not be marked), so the centre is an
extrapolation and noise moves it more than it moves the markers.
"""

from __future__ import annotations

import numpy as np

from trunklab.datagen.elephant.geometry import NODES_PER_SECTION
from trunklab.datagen.errors import InputError


def synthesise_dorsal_markers(positions_m: np.ndarray, trunk, noise_m: float = 0.0, rng=None,
                              n_markers: int = 7, half_angle_deg: float = 80.0) -> np.ndarray:
    """Markers (n_t, n_sections, n_markers, 3) from node positions (n_t, 50, 3)."""
    x = np.asarray(positions_m, dtype=float)
    sec = x.reshape(x.shape[0], -1, NODES_PER_SECTION, 3)
    centre, p, b, q, a = (sec[..., j, :] for j in range(5))
    e1 = p - q
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = b - a
    e2 -= np.sum(e2 * e1, axis=-1, keepdims=True) * e1
    e2 /= np.linalg.norm(e2, axis=-1, keepdims=True)
    radius = np.mean(np.linalg.norm(sec[..., 1:, :] - centre[..., None, :], axis=-1), axis=-1)
    phi = np.radians(np.linspace(-half_angle_deg, half_angle_deg, n_markers))
    markers = centre[..., None, :] + radius[..., None, None] * (
        np.cos(phi)[:, None] * e1[..., None, :] + np.sin(phi)[:, None] * e2[..., None, :])
    if noise_m > 0:
        rng = rng if rng is not None else np.random.default_rng()
        markers = markers + rng.normal(0.0, noise_m, markers.shape)
    return markers


def _fit_ellipse_centre(uv: np.ndarray) -> np.ndarray:
    """Centre of the direct least-squares ellipse through 2D points (M, 2), M >= 5."""
    u, v = uv[:, 0], uv[:, 1]
    D = np.column_stack([u * u, u * v, v * v, u, v, np.ones_like(u)])
    S = D.T @ D
    C = np.zeros((6, 6))
    C[0, 2] = C[2, 0] = 2.0
    C[1, 1] = -1.0
    # Generalised eigenproblem S a = lambda C a; the ellipse is the eigenvector with a
    # positive eigenvalue (4ac - b^2 > 0). Solved via the inverse of S for stability.
    vals, vecs = np.linalg.eig(np.linalg.solve(S + 1e-14 * np.trace(S) * np.eye(6), C))
    vals, vecs = np.real(vals), np.real(vecs)
    cond = 4 * vecs[0] * vecs[2] - vecs[1] ** 2
    ok = np.flatnonzero((cond > 0) & np.isfinite(vals))
    if ok.size == 0:
        raise InputError("ellipse fit failed: markers of a section are collinear or too noisy")
    coef = vecs[:, ok[np.argmax(np.abs(vals[ok]))]]
    A, B, Cc, Dd, E, _ = coef
    return np.linalg.solve(np.array([[2 * A, B], [B, 2 * Cc]]), -np.array([Dd, E]))


def reconstruct_centres(markers: np.ndarray) -> np.ndarray:
    """Backbone centres (n_t, n_sections, 3) from markers (n_t, n_sections, M, 3)."""
    m = np.asarray(markers, dtype=float)
    if m.ndim != 4 or m.shape[-2] < 5:
        raise InputError(f"markers must be (n_t, sections, >= 5, 3), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise InputError("markers contain NaN or inf")
    out = np.empty(m.shape[:2] + (3,))
    for t in range(m.shape[0]):
        for s in range(m.shape[1]):
            pts = m[t, s]
            mean = pts.mean(axis=0)
            # The plane's in-plane axes are the two leading singular vectors.
            _, _, vt = np.linalg.svd(pts - mean)
            uv = (pts - mean) @ vt[:2].T
            scale = np.abs(uv).max()
            centre_uv = _fit_ellipse_centre(uv / scale) * scale
            out[t, s] = mean + centre_uv @ vt[:2]
    return out
