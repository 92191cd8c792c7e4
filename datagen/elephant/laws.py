"""Stereotypical laws (Eqs. 12-14): per-segment multilinear maps between shape and force.

Contract: :func:`fit_stereotypical_laws` fits, for each segment i, by ordinary least squares

    K^i   = b0K + b1K dF_L + b2K F_R + b3K F_mL      (Eq. 12, K in deg/m)
    L^i   = b0L + b1L dF_L + b2L F_R + b3L F_mL      (Eq. 13, L in m)
    F_R^i = b0F + b1F dF_L + b3F F_mL                (Eq. 14, N)

and reports R^2, adjusted R^2 (1 - (1 - R^2)(n - 1)/(n - p - 1), p predictors) and RMSE
for each. :func:`invert_laws` solves the three equations for the three forces of each
segment given a desired (K, L): a 3 x 3 linear system per segment, shared by every time
step. An (almost) singular system is reported as an InputError naming the segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datagen.errors import InputError

CONDITION_LIMIT = 1e12


@dataclass(frozen=True)
class StereotypicalLaws:
    """Coefficients (n_seg, 4), (n_seg, 4), (n_seg, 3) and fit metrics per segment."""

    curvature_coef: np.ndarray  # [b0, b_dFL, b_FR, b_FmL] -> K (deg/m)
    length_coef: np.ndarray  # [b0, b_dFL, b_FR, b_FmL] -> L (m)
    radial_coef: np.ndarray  # [b0, b_dFL, b_FmL] -> F_R (N)
    metrics: dict  # law -> {"r2": [...], "r2_adj": [...], "rmse": [...]}
    n_samples: int

    def to_dict(self) -> dict:
        return {
            "curvature_deg_m": {"coefficients": self.curvature_coef.tolist(),
                                "terms": ["1", "dF_L_N", "F_R_N", "F_mL_N"], **self.metrics["curvature"]},
            "length_m": {"coefficients": self.length_coef.tolist(),
                         "terms": ["1", "dF_L_N", "F_R_N", "F_mL_N"], **self.metrics["length"]},
            "radial_force_N": {"coefficients": self.radial_coef.tolist(),
                               "terms": ["1", "dF_L_N", "F_mL_N"], **self.metrics["radial"]},
            "n_samples": self.n_samples,
        }


def _ols(X: np.ndarray, y: np.ndarray):
    """Coefficients and (R^2, adjusted R^2, RMSE) of y ~ [1, X]."""
    n, p = X.shape
    A = np.column_stack([np.ones(n), X])
    # Columns scaled to unit norm before lstsq: forces (N) and ones differ by ~1e3.
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    beta = np.linalg.lstsq(A / norms, y, rcond=None)[0] / norms
    resid = y - A @ beta
    ss_res = float(resid @ resid)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    r2_adj = 1.0 - (1.0 - r2) * (n - 1) / (n - p - 1) if n > p + 1 else float("nan")
    return beta, r2, r2_adj, float(np.sqrt(ss_res / n))


def fit_stereotypical_laws(curvature_deg_m, length_m, segment_forces_N) -> StereotypicalLaws:
    """Fit Eqs. 12-14 per segment on pooled samples: K, L (n, n_seg); forces (n, n_seg, 3)."""
    K = np.asarray(curvature_deg_m, dtype=float)
    L = np.asarray(length_m, dtype=float)
    F = np.asarray(segment_forces_N, dtype=float)
    if K.ndim != 2 or L.shape != K.shape or F.shape != K.shape + (3,):
        raise InputError("laws need K, L as (n, n_seg) and forces as (n, n_seg, 3)")
    ok = np.all(np.isfinite(F), axis=(1, 2)) & np.all(np.isfinite(K), axis=1) & np.all(np.isfinite(L), axis=1)
    K, L, F = K[ok], L[ok], F[ok]
    n, nseg = K.shape
    if n < 6:
        raise InputError(f"laws need at least 6 valid samples, got {n}")
    ck, cl, cf = np.zeros((nseg, 4)), np.zeros((nseg, 4)), np.zeros((nseg, 3))
    metrics = {law: {"r2": [], "r2_adj": [], "rmse": []} for law in ("curvature", "length", "radial")}
    for s in range(nseg):
        d_fl, f_ml, f_r = F[:, s, 0], F[:, s, 1], F[:, s, 2]
        fits = (("curvature", ck, np.column_stack([d_fl, f_r, f_ml]), K[:, s]),
                ("length", cl, np.column_stack([d_fl, f_r, f_ml]), L[:, s]),
                ("radial", cf, np.column_stack([d_fl, f_ml]), f_r))
        for law, coef, X, y in fits:
            beta, r2, r2_adj, rmse = _ols(X, y)
            coef[s] = beta
            metrics[law]["r2"].append(r2)
            metrics[law]["r2_adj"].append(r2_adj)
            metrics[law]["rmse"].append(rmse)
    return StereotypicalLaws(ck, cl, cf, metrics, int(n))


def invert_laws(laws: StereotypicalLaws, curvature_deg_m, length_m) -> np.ndarray:
    """Forces (..., n_seg, 3) = (dF_L, F_mL, F_R) giving the desired K, L (..., n_seg)."""
    K = np.asarray(curvature_deg_m, dtype=float)
    L = np.asarray(length_m, dtype=float)
    nseg = laws.curvature_coef.shape[0]
    if K.shape != L.shape or K.shape[-1] != nseg:
        raise InputError(f"desired curvature and length must end in {nseg} segments")
    out = np.empty(K.shape + (3,))
    for s in range(nseg):
        bk, bl, bf = laws.curvature_coef[s], laws.length_coef[s], laws.radial_coef[s]
        # Unknowns (dF_L, F_R, F_mL).
        A = np.array([[bk[1], bk[2], bk[3]],
                      [bl[1], bl[2], bl[3]],
                      [-bf[1], 1.0, -bf[2]]])
        scale = np.abs(A).max(axis=0)
        scale[scale == 0] = 1.0
        if np.linalg.cond(A / scale) > CONDITION_LIMIT:
            raise InputError(f"segment {s + 1}: the laws cannot be inverted (singular 3x3 system)")
        rhs = np.stack([K[..., s] - bk[0], L[..., s] - bl[0], np.full(K[..., s].shape, bf[0])], axis=-1)
        sol = np.linalg.solve(A, rhs[..., None])[..., 0]
        out[..., s, 0], out[..., s, 2], out[..., s, 1] = sol[..., 0], sol[..., 1], sol[..., 2]
    return out
