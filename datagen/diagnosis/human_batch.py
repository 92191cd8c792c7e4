"""T8 responses of the human model for many parameter sets in one batched Newmark pass.

A diagnosis needs the response of the same trials under many parameter vectors at once (a
finite-difference Jacobian, several candidate effects refitted in lockstep). The human
model's own ``HumanTrunk.simulate`` batches over force records for one parameter set; this
module batches over (parameter set x trial) rows. Each row has its own modes (from the
model's Ritz family of stiffness scales, ``trunklab.datagen.human.reduced.ritz_modes``, whose
frequencies and T8 shapes match the exact modes to ~1e-6), Rayleigh damping anchored on its
dominant mode, and optionally one human effect at its own strength.

The recursion is the model's own: average-acceleration modal Newmark with the effect's T8
force solved by a safeguarded scalar Newton iteration per step
(``trunklab.datagen.human.nonlinear.modal_newmark_t8_nonlinear``, given one set of modes per row).
With no effect it uses the model's exact IIR filter. A test holds both paths to
``HumanTrunk.simulate``.

Effects are evaluated once per class per Newton iteration for all its rows, by giving one
effect instance an array of strengths and its context an array of stiffnesses; an effect
whose ``force_with_derivatives`` does not broadcast falls back to one call per row.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from trunklab.datagen.human.newmark import modal_newmark_filter
from trunklab.datagen.human.nonlinear import modal_newmark_t8_nonlinear
from trunklab.datagen.human.reduced import ritz_modes
from trunklab.datagen.human.structure import dominant_mode, modal_damping_ratios, rayleigh_damping

N_MODES = 20  # HumanTrunk's default


@lru_cache(maxsize=512)
def _modes_at(anthropometry, stiffness_scale: float):
    return ritz_modes(anthropometry, stiffness_scale, N_MODES)


def modal_rows(anthropometry, x) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """(omega (m,), modal damping ratios (m,), T8 shapes (m,), static T8 stiffness N/m,
    residual T8 flexibility m/N of the truncated modes, applied quasi-statically)."""
    stiffness_scale, mass_scale, damping_ratio = (float(v) for v in x)
    modes = _modes_at(anthropometry, stiffness_scale).scaled(mass_scale)
    alpha, beta = rayleigh_damping(damping_ratio, float(modes.omega_rad_s[dominant_mode(modes, 0)]))
    zeta = modal_damping_ratios(alpha, beta, modes.omega_rad_s)
    return (modes.omega_rad_s, zeta, modes.shapes[0], float(modes.static_t8_stiffness_N_per_m),
            float(modes.residual_t8_flexibility(0)))


def simulate_groups(anthropometry, X, effects, strengths, forces, dt_s) -> np.ndarray:
    """T8 displacement (G, T, n_t) of T force records under G (parameters, effect) groups.

    ``X`` (G, 3) rows of (stiffness_scale, mass_scale, damping_ratio); ``effects`` G effect
    classes or None; ``strengths`` (G,); ``forces`` (T, n_t) in N.
    """
    X = np.atleast_2d(np.asarray(X, float))
    forces = np.atleast_2d(np.asarray(forces, float))
    G, (T, n_t) = len(X), forces.shape
    rows = [modal_rows(anthropometry, x) for x in X]
    # An effect at strength 0 is the baseline, and takes the exact linear filter, unless its
    # class acts even there (a stepwise diagnosis's accepted effects: effects.human.with_accepted).
    active = [g for g in range(G) if effects[g] is not None
              and (strengths[g] != 0.0 or getattr(effects[g], "always_active", False))]
    out = np.zeros((G, T, n_t))
    for g in range(G):
        if g not in active:
            omega, zeta, phi, _, flexibility = rows[g]
            q = modal_newmark_filter(omega, zeta, forces, dt_s, participation=phi)
            out[g] = np.einsum("n,tnk->tk", phi, q) + flexibility * forces
    if active:
        out[active] = _nonlinear(rows, active, effects, strengths, forces, dt_s).reshape(
            len(active), T, n_t)
    return out


def _nonlinear(rows, active, effects, strengths, forces, dt_s) -> np.ndarray:
    T, n_t = forces.shape
    # Rows of one effect class are made contiguous, so each class is one slice of the batch.
    order = sorted(range(len(active)), key=lambda i: effects[active[i]].name)
    active = [active[i] for i in order]
    rep = lambda a: np.repeat(np.stack([a[g] for g in active]), T, axis=0)  # noqa: E731
    omega = rep([r[0] for r in rows])
    damping_ratio = rep([r[1] for r in rows])
    phi = rep([r[2] for r in rows])
    stiffness = np.repeat([rows[g][3] for g in active], T)
    flexibility = np.repeat([rows[g][4] for g in active], T)
    strength = np.repeat([float(strengths[g]) for g in active], T)
    classes = np.repeat(np.array([effects[g] for g in active], dtype=object), T)
    force = np.tile(forces, (len(active), 1))
    t8_force = _batched_t8_force(classes, strength, stiffness)
    # The model's own recursion, with one set of modes per row.
    modal, net = modal_newmark_t8_nonlinear(omega, damping_ratio, phi, force, dt_s, t8_force,
                                            residual_flexibility=flexibility)
    out = np.einsum("bmt,bm->bt", modal, phi) + flexibility[:, None] * net
    restore = np.empty(len(order), dtype=int)
    restore[order] = np.arange(len(order))
    return out.reshape(len(order), T, n_t)[restore].reshape(-1, n_t)


def _batched_t8_force(classes, strength, stiffness):
    """f(u, v) -> (force, d/du, d/dv) over all rows, one call per effect class.

    ``classes`` must hold each class in one contiguous run of rows. With several classes the
    three returned arrays are reused from call to call (the Newmark loop consumes them before
    calling again), which spares three allocations per Newton iteration.
    """
    from trunklab.datagen.effects.human import HumanEffectContext

    groups = []
    for cls in dict.fromkeys(classes):
        index = np.flatnonzero(classes == cls)
        rows = slice(int(index[0]), int(index[-1]) + 1)
        if rows.stop - rows.start != index.size:
            raise ValueError("rows of one effect class must be contiguous")
        # One call for all rows of a class, each row's strength passed to the hook: the
        # effects' forces are elementwise (a hook that is not falls back to one call per row).
        groups.append([rows, cls(0.0), HumanEffectContext(stiffness[rows]), True])

    def per_row(rows, u, v):
        parts = [cls(float(s)).t8_force(u[i:i + 1], v[i:i + 1], HumanEffectContext(float(k)))
                 for i, (cls, s, k) in enumerate(zip(classes[rows], strength[rows], stiffness[rows]))]
        return tuple(np.concatenate([np.broadcast_to(p[j], (1,)) for p in parts]) for j in range(3))

    def call(group, u, v):
        rows, effect, context, vectorised = group
        if vectorised:
            try:
                return effect.force_with_derivatives(strength[rows], u, v, context)
            except (TypeError, ValueError):
                group[3] = False
        return per_row(rows, u, v)

    if len(groups) == 1 and groups[0][0] == slice(0, classes.size):
        only = groups[0]

        def t8_force(u, v):
            force, d_du, d_dv = call(only, u, v)
            shape = u.shape
            return tuple(p if np.shape(p) == shape else np.broadcast_to(p, shape)
                         for p in (force, d_du, d_dv))

        return t8_force

    n = classes.size
    force, d_du, d_dv = np.zeros(n), np.zeros(n), np.zeros(n)

    def t8_force(u, v):
        for group in groups:
            rows = group[0]
            force[rows], d_du[rows], d_dv[rows] = call(group, u[rows], v[rows])
        return force, d_du, d_dv

    return t8_force
