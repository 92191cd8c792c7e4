"""Stereotypical laws (Eqs. 12-14): per-segment multilinear maps between shape and force.

Contract: :func:`fit_stereotypical_laws` fits, for each segment i, by ordinary least squares

    K^i   = b0K + b1K dF_L + b2K F_R + b3K F_mL      (Eq. 12, K in deg/m)
    L^i   = b0L + b1L dF_L + b2L F_R + b3L F_mL      (Eq. 13, L in m)
    F_R^i = b0F + b1F dF_L + b3F F_mL                (Eq. 14, N)

and reports R^2, adjusted R^2 (1 - (1 - R^2)(n - 1)/(n - p - 1), p predictors) and RMSE
for each. :func:`invert_laws` solves the three equations for the three forces of each
segment given a desired (K, L): a 3 x 3 linear system per segment, shared by every time
step. An (almost) singular system is reported as an InputError naming the segment.

K is whatever curvature the caller passes. With the signed in-plane curvature
(:func:`trunklab.datagen.elephant.kinematics.segment_curvature_signed`, > 0 dorsal) Eq. 12 is linear
through zero for reaches that bend both ways; with the unsigned norm of Eq. 2 it only holds
on one-direction reaches (the paper's), because K(dF_L) is then V-shaped.

Higher-order laws (the paper's future work): :func:`fit_quadratic_laws` adds every square
and pairwise product of each law's predictors (K and L: 10 terms, F_R: 6), fitted by least
squares on standardised forces; :func:`invert_quadratic_laws` solves the three quadratic
equations per segment by damped Newton iteration, from a given start (e.g. the linear laws'
forces) or from the mean forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunklab.datagen.errors import InputError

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


def _valid_samples(curvature_deg_m, length_m, segment_forces_N):
    """K, L (n, n_seg) and forces (n, n_seg, 3) as arrays, samples with a non-finite value dropped."""
    K = np.asarray(curvature_deg_m, dtype=float)
    L = np.asarray(length_m, dtype=float)
    F = np.asarray(segment_forces_N, dtype=float)
    if K.ndim != 2 or L.shape != K.shape or F.shape != K.shape + (3,):
        raise InputError("laws need K, L as (n, n_seg) and forces as (n, n_seg, 3)")
    ok = np.all(np.isfinite(F), axis=(1, 2)) & np.all(np.isfinite(K), axis=1) & np.all(np.isfinite(L), axis=1)
    return K[ok], L[ok], F[ok]


def fit_stereotypical_laws(curvature_deg_m, length_m, segment_forces_N) -> StereotypicalLaws:
    """Fit Eqs. 12-14 per segment on pooled samples: K, L (n, n_seg); forces (n, n_seg, 3)."""
    K, L, F = _valid_samples(curvature_deg_m, length_m, segment_forces_N)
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


@dataclass(frozen=True)
class QuadraticLaws:
    """Eqs. 12-14 to second order in the forces; coefficients over :func:`quadratic_terms`."""

    curvature_coef: np.ndarray  # (n_seg, 10) over the terms of (dF_L, F_R, F_mL)
    length_coef: np.ndarray  # (n_seg, 10)
    radial_coef: np.ndarray  # (n_seg, 6) over the terms of (dF_L, F_mL)
    force_mean_N: np.ndarray  # (n_seg, 3): dF_L, F_R, F_mL
    force_scale_N: np.ndarray  # (n_seg, 3)
    metrics: dict
    n_samples: int


def quadratic_terms(u: np.ndarray) -> np.ndarray:
    """[1, u_0..u_{p-1}, u_i u_k for i <= k] of standardised predictors u (..., p)."""
    p = u.shape[-1]
    pairs = [u[..., i] * u[..., k] for i in range(p) for k in range(i, p)]
    return np.stack([np.ones(u.shape[:-1]), *np.moveaxis(u, -1, 0), *pairs], axis=-1)


def _quadratic_terms_grad(u: np.ndarray) -> np.ndarray:
    """d quadratic_terms / d u: (..., n_terms, p)."""
    p = u.shape[-1]
    eye = np.broadcast_to(np.eye(p), u.shape[:-1] + (p, p))
    rows = [np.zeros(u.shape), *np.moveaxis(eye, -2, 0)]
    for i in range(p):
        for k in range(i, p):
            rows.append(eye[..., i, :] * u[..., k, None] + u[..., i, None] * eye[..., k, :])
    return np.stack(rows, axis=-2)


def _fit_terms(X, y):
    """Least squares of y on the columns of X (terms incl. the constant); R^2, adj. R^2, RMSE."""
    n, q = X.shape
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    resid = y - X @ beta
    ss_res, ss_tot = float(resid @ resid), float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
    r2_adj = 1.0 - (1.0 - r2) * (n - 1) / (n - q) if n > q else float("nan")
    return beta, r2, r2_adj, float(np.sqrt(ss_res / n))


def fit_quadratic_laws(curvature_deg_m, length_m, segment_forces_N) -> QuadraticLaws:
    """Second-order Eqs. 12-14 per segment: K, L (n, n_seg); forces (n, n_seg, 3) as in
    :func:`fit_stereotypical_laws` (dF_L, F_mL, F_R)."""
    K, L, F = _valid_samples(curvature_deg_m, length_m, segment_forces_N)
    F = F[..., [0, 2, 1]]  # unknowns in the order (dF_L, F_R, F_mL)
    n, nseg = K.shape
    if n < 20:
        raise InputError(f"quadratic laws need at least 20 valid samples, got {n}")
    mean, scale = F.mean(axis=0), F.std(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    u = (F - mean) / scale
    ck, cl, cf = np.zeros((nseg, 10)), np.zeros((nseg, 10)), np.zeros((nseg, 6))
    metrics = {law: {"r2": [], "r2_adj": [], "rmse": []} for law in ("curvature", "length", "radial")}
    for s in range(nseg):
        full, radial = quadratic_terms(u[:, s]), quadratic_terms(u[:, s, [0, 2]])
        for law, coef, X, y in (("curvature", ck, full, K[:, s]), ("length", cl, full, L[:, s]),
                                ("radial", cf, radial, F[:, s, 1])):
            beta, r2, r2_adj, rmse = _fit_terms(X, y)
            coef[s] = beta
            for key, value in zip(("r2", "r2_adj", "rmse"), (r2, r2_adj, rmse)):
                metrics[law][key].append(value)
    return QuadraticLaws(ck, cl, cf, mean, scale, metrics, int(n))


def invert_quadratic_laws(laws: QuadraticLaws, curvature_deg_m, length_m, start_forces_N=None,
                          iterations: int = 50, tolerance: float = 1e-9):
    """Forces (..., n_seg, 3) = (dF_L, F_mL, F_R) for the desired K, L (..., n_seg), and a
    boolean (..., n_seg) of where Newton met ``tolerance`` (the residual vector in units of
    1 deg/m, 1 mm and 1 N). Where it does
    not, the iterate with the smallest residual is returned: the closest shape the laws
    reach. ``start_forces_N`` (same layout as the result) seeds the iteration."""
    K = np.asarray(curvature_deg_m, dtype=float)
    L = np.asarray(length_m, dtype=float)
    nseg = laws.curvature_coef.shape[0]
    if K.shape != L.shape or K.shape[-1] != nseg:
        raise InputError(f"desired curvature and length must end in {nseg} segments")
    mean, scale = laws.force_mean_N, laws.force_scale_N
    if start_forces_N is None:
        u = np.zeros(K.shape + (3,))
    else:
        u = (np.asarray(start_forces_N, dtype=float)[..., [0, 2, 1]] - mean) / scale
    units = np.array([1.0, 1e-3, 1.0])

    def residual(u):
        t, tr = quadratic_terms(u), quadratic_terms(u[..., [0, 2]])
        f_r = mean[:, 1] + scale[:, 1] * u[..., 1]
        e = np.stack([np.sum(t * laws.curvature_coef, -1) - K, np.sum(t * laws.length_coef, -1) - L,
                      f_r - np.sum(tr * laws.radial_coef, -1)], axis=-1)
        return e / units

    def jacobian(u):
        g, gr = _quadratic_terms_grad(u), _quadratic_terms_grad(u[..., [0, 2]])
        jk = np.einsum("...tp,...t->...p", g, laws.curvature_coef)
        jl = np.einsum("...tp,...t->...p", g, laws.length_coef)
        jr2 = np.einsum("...tp,...t->...p", gr, laws.radial_coef)
        jr = np.zeros(u.shape)
        jr[..., 1] = scale[:, 1]
        jr[..., 0] -= jr2[..., 0]
        jr[..., 2] -= jr2[..., 1]
        return np.stack([jk, jl, jr], axis=-2) / units[:, None]

    e = residual(u)
    norm = np.linalg.norm(e, axis=-1)
    for _ in range(iterations):
        if np.all(norm < tolerance):
            break
        J = jacobian(u)
        singular = np.abs(np.linalg.det(J)) < 1e-300
        J = np.where(singular[..., None, None], J + 1e-6 * np.eye(3), J)
        step = np.linalg.solve(J, -e[..., None])[..., 0]
        lam = np.ones(norm.shape)
        for _ in range(12):  # backtrack until the residual falls
            trial = u + lam[..., None] * step
            e_trial = residual(trial)
            n_trial = np.linalg.norm(e_trial, axis=-1)
            better = n_trial < norm
            if np.all(better | (norm < tolerance)):
                break
            lam = np.where(better, lam, 0.5 * lam)
        accept = (n_trial < norm)[..., None]
        u = np.where(accept, trial, u)
        e = np.where(accept, e_trial, e)
        norm = np.linalg.norm(e, axis=-1)
    forces = mean + scale * u
    return forces[..., [0, 2, 1]], norm < tolerance
