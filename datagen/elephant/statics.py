"""Static equilibrium and small-oscillation modes of a rod system.

Contract: :func:`static_equilibrium` solves F_rods(x) + m g = 0 on the free nodes for
constant active tensions by Newton's method with the exact tangent stiffness and load
stepping (gravity and active tensions ramped together), and raises if it fails to converge;
its forces and tangent are the compiled ones of :mod:`trunklab.datagen.elephant.static_kernel`
(bit-identical to the readable ones in ``rods.py``).
:func:`natural_frequencies_hz` linearises about a configuration (material plus geometric
stiffness) and solves K phi = omega^2 M phi on the free DOFs.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

from trunklab.datagen.elephant.rods import RodSystem, tangent_stiffness
from trunklab.datagen.elephant.static_kernel import rod_forces, rod_tangent


class EquilibriumNotReached(RuntimeError):
    """Newton's iteration found no static equilibrium for these loads (a trunk too soft for
    its tone, or a posture the truss cannot hold)."""


def _residual(system: RodSystem, x, active, load):
    forces = rod_forces(system, x, None if active is None else load * active)
    gravity = load * system.node_mass_kg[:, None] * system.gravity_m_s2[None, :]
    return (forces + gravity).reshape(-1)[system.free_dofs]


def _newton_step(K: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """Solve K dx = residual; a slack mechanism (a string at zero tension has no lateral
    stiffness) makes K singular, and then the minimum-norm step is taken."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        # LU via LAPACK directly: much faster than np.linalg.solve under thread contention.
        step = sla.lu_solve(sla.lu_factor(K, check_finite=False), residual, check_finite=False)
    if not np.all(np.isfinite(step)) or np.linalg.norm(K @ step - residual) > 1e-8 * (1 + np.linalg.norm(residual)):
        step = np.linalg.lstsq(K, residual, rcond=1e-12)[0]
    return step


def _free_block(K: np.ndarray, free: np.ndarray) -> np.ndarray:
    """K restricted to the free DOFs; a slice when they are contiguous (the trunk's fixed
    base section comes first), which is 20x cheaper than fancy indexing."""
    if free.size and free[-1] - free[0] + 1 == free.size:
        return K[free[0]:free[-1] + 1, free[0]:free[-1] + 1]
    return K[np.ix_(free, free)]


def static_equilibrium(system: RodSystem, active_tension_N: np.ndarray | None = None,
                       x0: np.ndarray | None = None, rest_positions_m: np.ndarray | None = None,
                       n_load_steps: int = 4, tol_N: float = 1e-8, max_iter: int = 40) -> np.ndarray:
    """Equilibrium positions (N, 3) under gravity and constant active tensions (R,)."""
    # From the rest state the loads are ramped (Newton from an unloaded guess can jump to a
    # buckled branch); from a given nearby guess one full-load solve is enough.
    ramp = x0 is None
    if ramp:
        if rest_positions_m is None:
            raise ValueError("give x0 or rest_positions_m")
        x0 = rest_positions_m
    x = np.array(x0, dtype=float)
    free = system.free_dofs
    scale = max(1.0, float(np.sum(system.node_mass_kg) * np.linalg.norm(system.gravity_m_s2)))
    if active_tension_N is not None:
        scale = max(scale, float(np.max(np.abs(active_tension_N))))
    loads = np.linspace(0.0, 1.0, n_load_steps + 1)[1:] if ramp else [1.0]
    for load in loads:
        for _ in range(max_iter):
            res = _residual(system, x, active_tension_N, load)
            norm = np.linalg.norm(res)
            if norm < tol_N * scale:
                break
            K = rod_tangent(system, x, None if active_tension_N is None else load * active_tension_N)
            step = _newton_step(_free_block(K, free), res)
            # Backtracking keeps Newton from overshooting through a buckled state.
            alpha = 1.0
            while alpha > 1e-3:
                trial = x.copy()
                trial.reshape(-1)[free] += alpha * step
                if np.linalg.norm(_residual(system, trial, active_tension_N, load)) < norm:
                    break
                alpha *= 0.5
            x = trial
        else:
            raise EquilibriumNotReached(f"static equilibrium did not converge (residual {norm:.3g} N)")
    return x


def natural_frequencies_hz(system: RodSystem, x: np.ndarray,
                           active_tension_N: np.ndarray | None = None, n_modes: int | None = None):
    """Natural frequencies (Hz, ascending) and mode shapes (free DOFs x modes) about x."""
    K = tangent_stiffness(system, x, active_tension_N)
    free = system.free_dofs
    Kf = K[np.ix_(free, free)]
    mass = np.repeat(system.node_mass_kg, 3)[free]
    vals, vecs = sla.eigh(Kf, np.diag(mass))
    omega = np.sqrt(np.clip(vals, 0.0, None))
    if n_modes is not None:
        omega, vecs = omega[:n_modes], vecs[:, :n_modes]
    return omega / (2 * np.pi), vecs
