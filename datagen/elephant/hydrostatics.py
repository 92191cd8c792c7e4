"""Hydrostatic (bulk) resistance of each segment's enclosed volume: the muscular hydrostat.

Contract: :class:`SegmentVolumes` describes the closed polyhedron of every segment (the same
surface as :func:`trunklab.datagen.elephant.kinematics.trunk_volume`: the distal section fanned from
its centre, four side faces fanned from their mean points, volumes taken against the
segment's proximal centre) as sparse gather/scatter matrices. With a bulk modulus kappa the
stored energy is U = sum_k kappa (V_k - V0_k)^2 / (2 V0_k), so each segment carries the
pressure p_k = -kappa (V_k - V0_k) / V0_k and node forces p_k dV_k/dx.

The rod truss alone does not conserve volume (radial narrowing outpaces the lengthening the
diagonals impose, most at the thin tip); this term is the incompressible tissue of a
muscular hydrostat, which the paper's rod model leaves out and credits to the coordinated
muscle forces instead. It enters only through the ``hydrostatic_pressure`` effect; with no
bulk modulus nothing here is evaluated, so the baseline is unchanged.

Every routine accepts positions (N, 3) or the batched layout (N, 3, B).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True, eq=False)
class SegmentVolumes:
    """Sparse description of the segment polyhedra and their bulk modulus."""

    edge_a: sp.csr_matrix  # (T, N): a - p for each surface triangle (a, b, c), p the reference
    edge_b: sp.csr_matrix
    edge_c: sp.csr_matrix
    scatter: sp.csr_matrix  # (N, 4T): gradient w.r.t. (a, b, c, p) back onto the nodes
    triangle_segment: np.ndarray  # (T,)
    orientation: np.ndarray  # (n_seg,) +-1 so that volumes are positive at rest
    rest_volume_m3: np.ndarray  # (n_seg,)
    bulk_modulus_Pa: float

    @property
    def n_segments(self) -> int:
        return int(self.rest_volume_m3.size)


def build_segment_volumes(rest_positions_m: np.ndarray, bulk_modulus_Pa: float,
                          nodes_per_section: int = 5) -> SegmentVolumes:
    """The polyhedra of a 5-nodes-per-section truss at rest."""
    n = rest_positions_m.shape[0]
    n_sec = n // nodes_per_section
    outer = list(range(1, nodes_per_section))
    mids: list[list[int]] = []  # each side face's four corner nodes
    tris: list[tuple] = []  # (a, b, c, p, segment) with a/b/c either ("n", i) or ("m", j)
    for k in range(n_sec - 1):
        base, top = nodes_per_section * k, nodes_per_section * (k + 1)
        for m, m_next in zip(outer, outer[1:] + outer[:1]):
            tris.append((("n", top), ("n", top + m), ("n", top + m_next), base, k))
            lo, lo_n, hi, hi_n = base + m, base + m_next, top + m, top + m_next
            mids.append([lo, lo_n, hi, hi_n])
            mid = ("m", len(mids) - 1)
            for a, b in ((lo, lo_n), (lo_n, hi_n), (hi_n, hi), (hi, lo)):
                tris.append((mid, ("n", a), ("n", b), base, k))
    n_mid = len(mids)
    rows, cols = np.repeat(np.arange(n_mid), 4), np.array(mids).ravel()
    to_mid = sp.csr_matrix((np.full(rows.size, 0.25), (rows, cols)), shape=(n_mid, n))
    augment = sp.vstack([sp.identity(n, format="csr"), to_mid]).tocsr()  # (N + n_mid, N)

    def select(points, ref=None):
        idx = np.array([p[1] + (0 if p[0] == "n" else n) for p in points])
        out = augment[idx]
        return out if ref is None else (out - sp.identity(n, format="csr")[ref]).tocsr()

    ref = np.array([t[3] for t in tris])
    edge_a = select([t[0] for t in tris], ref)
    edge_b = select([t[1] for t in tris], ref)
    edge_c = select([t[2] for t in tris], ref)
    ref_sel = sp.identity(n, format="csr")[ref]
    scatter = sp.hstack([select([t[j] for t in tris]).T for j in range(3)] + [ref_sel.T]).tocsr()
    seg = np.array([t[4] for t in tris])
    probe = SegmentVolumes(edge_a, edge_b, edge_c, scatter, seg, np.ones(n_sec - 1),
                           np.ones(n_sec - 1), float(bulk_modulus_Pa))
    signed = segment_volumes(probe, rest_positions_m)
    return SegmentVolumes(edge_a, edge_b, edge_c, scatter, seg, np.sign(signed), np.abs(signed),
                          float(bulk_modulus_Pa))


def _edges(sv: SegmentVolumes, x: np.ndarray):
    flat = x.reshape(x.shape[0], -1)
    shape = (sv.edge_a.shape[0],) + x.shape[1:]
    return tuple(np.asarray(m @ flat).reshape(shape) for m in (sv.edge_a, sv.edge_b, sv.edge_c))


def _per_segment(sv: SegmentVolumes, values: np.ndarray) -> np.ndarray:
    out = np.zeros((sv.n_segments,) + values.shape[1:])
    np.add.at(out, sv.triangle_segment, values)  # 180 rows once per call: cheap
    return out


def segment_volumes(sv: SegmentVolumes, x: np.ndarray) -> np.ndarray:
    """Oriented volume of each segment, (n_seg,) or (n_seg, B), m^3."""
    a, b, c = _edges(sv, x)
    tet = np.sum(a * np.cross(b, c, axis=1), axis=1) / 6.0
    orient = sv.orientation if x.ndim == 2 else sv.orientation[:, None]
    return orient * _per_segment(sv, tet)


def volume_gradients(sv: SegmentVolumes, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(volumes (n_seg, ...), per-triangle gradients (4T, 3, ...) w.r.t. (a, b, c, p))."""
    a, b, c = _edges(sv, x)
    ga, gb, gc = (np.cross(b, c, axis=1) / 6.0, np.cross(c, a, axis=1) / 6.0,
                  np.cross(a, b, axis=1) / 6.0)
    tet = np.sum(a * ga, axis=1)
    orient = sv.orientation if x.ndim == 2 else sv.orientation[:, None]
    volume = orient * _per_segment(sv, tet)
    tri_orient = sv.orientation[sv.triangle_segment]
    tri_orient = tri_orient[:, None] if x.ndim == 2 else tri_orient[:, None, None]
    grads = np.concatenate([ga, gb, gc, -(ga + gb + gc)], axis=0) * np.tile(tri_orient, (4,) + (1,) * (x.ndim - 1))
    return volume, grads


def pressure_forces(sv: SegmentVolumes, x: np.ndarray) -> np.ndarray:
    """Node forces (shape of x) of the segment pressures p_k = -kappa (V_k - V0_k) / V0_k."""
    volume, grads = volume_gradients(sv, x)
    rest = sv.rest_volume_m3 if x.ndim == 2 else sv.rest_volume_m3[:, None]
    pressure = -sv.bulk_modulus_Pa * (volume - rest) / rest
    per_tri = np.tile(pressure[sv.triangle_segment], (4,) + (1,) * (pressure.ndim - 1))
    weighted = grads * (per_tri[:, None] if x.ndim == 2 else per_tri[:, None, :])
    return np.asarray(sv.scatter @ weighted.reshape(weighted.shape[0], -1)).reshape(x.shape)


def bulk_energy(sv: SegmentVolumes, x: np.ndarray) -> np.ndarray:
    """Stored bulk energy sum_k kappa (V_k - V0_k)^2 / (2 V0_k), scalar or (B,)."""
    volume = segment_volumes(sv, x)
    rest = sv.rest_volume_m3 if x.ndim == 2 else sv.rest_volume_m3[:, None]
    return np.sum(0.5 * sv.bulk_modulus_Pa * (volume - rest) ** 2 / rest, axis=0)


def bulk_tangent(sv: SegmentVolumes, x: np.ndarray, step_m: float = 1e-6) -> np.ndarray:
    """Tangent (3N, 3N) = -dF/dx of the pressure forces at x (N, 3).

    Central differences of the analytic forces, all 6N perturbed states in one batched
    call: exact to ~1e-9 relative, and it keeps the pressure-times-curvature part that a
    Gauss-Newton form would drop (that part is as large as the rods' own stiffness once
    the volume has changed, and Newton would then converge only linearly)."""
    n3 = x.size
    eye = np.eye(n3).reshape(n3, x.shape[0], 3)
    shifted = np.concatenate([x[None] + step_m * eye, x[None] - step_m * eye])  # (2*3N, N, 3)
    forces = pressure_forces(sv, np.transpose(shifted, (1, 2, 0)))  # (N, 3, 6N)
    forces = np.transpose(forces, (2, 0, 1)).reshape(2, n3, n3)
    K = -(forces[0] - forces[1]) / (2 * step_m)  # row i: -dF/dx_i
    return 0.5 * (K + K.T)  # symmetric: the forces derive from a potential
