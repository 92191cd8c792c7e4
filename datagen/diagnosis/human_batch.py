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

Each row carries a sum of effect terms (a stepwise diagnosis's accepted effects, at strengths
refitted with the rest, and its candidate). Where every term is a library effect in closed
form the rows run through the compiled recursion
(:mod:`trunklab.datagen.human.nonlinear_kernel`); otherwise (a plug-in) effects are evaluated
once per class per Newton iteration for all its rows, by giving one effect instance an array
of strengths and its context an array of stiffnesses; an effect whose
``force_with_derivatives`` does not broadcast falls back to one call per row. A stateful
effect's state (:mod:`trunklab.datagen.effects.human`) is held here, one array per class and
term slot with a row per batch row, handed to its force and advanced once per step.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from trunklab.datagen.human.newmark import modal_newmark_filter
from trunklab.datagen.human.nonlinear import modal_newmark_t8_nonlinear, modal_velocity
from trunklab.datagen.human.reduced import ritz_modes
from trunklab.datagen.human.structure import dominant_mode, modal_damping_ratios, rayleigh_damping

N_MODES = 20  # HumanTrunk's default


@lru_cache(maxsize=512)
def _modes_at(anthropometry, stiffness_scale: float):
    return ritz_modes(anthropometry, stiffness_scale, N_MODES)


class ModalRow(NamedTuple):
    """One parameter set's T8 dynamics as unit-mass modes: q'' + 2 zeta omega q' + omega^2 q =
    phi (F - f_nl), T8's displacement sum(output q) + flexibility (F - f_nl)."""

    omega: np.ndarray  # (m,) rad/s
    zeta: np.ndarray  # (m,) modal damping ratios
    phi: np.ndarray  # (m,) how T8's force loads each mode
    static_stiffness: float  # N/m at T8 (what an effect's strength is relative to)
    flexibility: float  # m/N, the quasi-static share of modes left out
    output: np.ndarray | None = None  # (m,) each mode's weight in T8's displacement; None: phi
    output_rate: np.ndarray | None = None  # (m,) each mode's velocity's weight there; None: 0


def modal_rows(anthropometry, x) -> ModalRow:
    """The FE model's T8 modes at (stiffness_scale, mass_scale, damping_ratio): Ritz modes,
    Rayleigh damping anchored on the dominant mode, the truncated modes' residual
    flexibility applied quasi-statically."""
    stiffness_scale, mass_scale, damping_ratio = (float(v) for v in x)
    modes = _modes_at(anthropometry, stiffness_scale).scaled(mass_scale)
    alpha, beta = rayleigh_damping(damping_ratio, float(modes.omega_rad_s[dominant_mode(modes, 0)]))
    zeta = modal_damping_ratios(alpha, beta, modes.omega_rad_s)
    return ModalRow(modes.omega_rad_s, zeta, modes.shapes[0], float(modes.static_t8_stiffness_N_per_m),
                    float(modes.residual_t8_flexibility(0)))


def simulate_groups(anthropometry, X, effects, strengths, forces, dt_s) -> np.ndarray:
    """T8 displacement (G, T, n_t) of T force records under G (parameters, effect) groups.

    ``X`` (G, 3) rows of (stiffness_scale, mass_scale, damping_ratio); ``effects`` G effect
    classes or None; ``strengths`` (G,); ``forces`` (T, n_t) in N.
    """
    X = np.atleast_2d(np.asarray(X, float))
    terms = [() if cls is None else ((cls, float(s)),) for cls, s in zip(effects, strengths)]
    return simulate_rows([modal_rows(anthropometry, x) for x in X], terms, forces, dt_s)


def simulate_rows(rows: list[ModalRow], terms, forces, dt_s) -> np.ndarray:
    """T8 displacement (G, T, n_t) for G rows of modes given directly (any linear T8 dynamics
    in modal form, not only the FE model's), each with its effect terms: ``terms[g]`` a
    tuple of (effect class, strength) pairs whose forces add (a stepwise diagnosis's
    accepted effects and its candidate)."""
    forces = np.atleast_2d(np.asarray(forces, float))
    G, (T, n_t) = len(rows), forces.shape
    # Every effect at strength 0 is the baseline, and takes the exact linear filter.
    active = [g for g in range(G) if any(s != 0.0 for _, s in terms[g])]
    out = np.zeros((G, T, n_t))
    for g in range(G):
        if g not in active:
            row = rows[g]
            q = modal_newmark_filter(row.omega, row.zeta, forces, dt_s, participation=row.phi)
            read = row.phi if row.output is None else row.output
            out[g] = np.einsum("n,tnk->tk", read, q) + row.flexibility * forces
            if row.output_rate is not None:
                out[g] += np.einsum("n,tnk->tk", row.output_rate, modal_velocity(q, dt_s))
    # Rows whose every term has a closed form take the compiled recursion; the rest (a
    # plug-in among their terms) the Python one, so one plug-in slows only its own rows.
    compiled = [g for g in active if _kernel_terms([g], terms) is not None]
    python = [g for g in active if g not in compiled]
    for part in (compiled, python):
        if part:
            out[part] = _nonlinear(rows, part, terms, forces, dt_s).reshape(len(part), T, n_t)
    return out


def _kernel_terms(active, terms):
    """(kinds, strengths, parameters) arrays (len(active), n_terms) of the compiled path, or
    None where an effect has no closed form there (a plug-in)."""
    table = []
    for g in active:
        row = []
        for cls, strength in terms[g]:
            closed = cls.kernel_terms(strength) if hasattr(cls, "kernel_terms") else None
            if closed is None:
                return None
            row += closed
        table.append(row)
    width = max(1, max(len(r) for r in table))
    out = np.zeros((3, len(active), width))
    for i, row in enumerate(table):
        for j, term in enumerate(row):
            out[:, i, j] = term
    return out[0].astype(np.int64), out[1], out[2]


def _compiled(rows, active, kernel_terms, forces, dt_s) -> np.ndarray:
    from trunklab.datagen.human.nonlinear_kernel import t8_response

    T, n_t = forces.shape
    rep = lambda a: np.ascontiguousarray(np.repeat(np.stack(a), T, axis=0))  # noqa: E731
    sel = [rows[g] for g in active]
    kinds, strength, parameter = (np.repeat(t, T, axis=0) for t in kernel_terms)
    return t8_response(
        rep([r.omega for r in sel]), rep([r.zeta for r in sel]), rep([r.phi for r in sel]),
        rep([r.phi if r.output is None else r.output for r in sel]),
        rep([np.zeros_like(r.omega) if r.output_rate is None else r.output_rate for r in sel]),
        np.repeat([r.flexibility for r in sel], T), np.ascontiguousarray(np.tile(forces, (len(sel), 1))),
        float(dt_s), kinds, strength, parameter, np.repeat([r.static_stiffness for r in sel], T))


def _nonlinear(rows, active, terms, forces, dt_s) -> np.ndarray:
    """(len(active) * T, n_t) T8 displacement of the rows ``active`` with their effects."""
    T, n_t = forces.shape
    closed = _kernel_terms(active, terms)
    if closed is not None:  # every effect in closed form: the compiled recursion, row by row
        return _compiled(rows, active, closed, forces, dt_s)
    rep = lambda a: np.repeat(np.stack([a[g] for g in active]), T, axis=0)  # noqa: E731
    omega = rep([r.omega for r in rows])
    damping_ratio = rep([r.zeta for r in rows])
    phi = rep([r.phi for r in rows])
    read = rep([r.phi if r.output is None else r.output for r in rows])
    with_rate = any(rows[g].output_rate is not None for g in active)
    rate = rep([np.zeros_like(r.omega) if r.output_rate is None else r.output_rate for r in rows]) \
        if with_rate else None
    stiffness = np.repeat([rows[g].static_stiffness for g in active], T)
    flexibility = np.repeat([rows[g].flexibility for g in active], T)
    n_slots = max(len(terms[g]) for g in active)
    slots = []
    for j in range(n_slots):  # the j-th term of every row: one class array, one strength array
        classes = np.array([terms[g][j][0] if j < len(terms[g]) else None for g in active], dtype=object)
        strength = np.array([terms[g][j][1] if j < len(terms[g]) else 0.0 for g in active])
        slots.append((np.repeat(classes, T), np.repeat(strength, T)))
    force = np.tile(forces, (len(active), 1))
    t8_force, advance = _batched_t8_force(slots, stiffness, dt_s)
    # The model's own recursion, with one set of modes per row.
    modal, net = modal_newmark_t8_nonlinear(omega, damping_ratio, phi, force, dt_s, t8_force,
                                            residual_flexibility=flexibility, output_shape=read,
                                            output_rate=rate, advance=advance)
    out = np.einsum("bmt,bm->bt", modal, read) + flexibility[:, None] * net
    if rate is not None:
        out += np.einsum("bmt,bm->bt", modal_velocity(modal, dt_s), rate)
    return out


def _batched_t8_force(slots, stiffness, dt_s):
    """(t8_force, advance): f(u, v) -> (force, d/du, d/dv) over all rows, the sum over term
    slots, one call per effect class and slot with that class's rows (a class None adds
    nothing); and the states' step (None where no effect carries a state). A stateful
    effect's state is one array per group, its first axis the group's rows, so that a row's
    state is its own whatever the others' strengths."""
    from trunklab.datagen.effects.human import HumanEffectContext

    groups = []
    for classes, strength in slots:
        for cls in dict.fromkeys(classes):
            if cls is None:
                continue
            index = np.flatnonzero(classes == cls)
            whole = index.size == classes.size
            context = HumanEffectContext(stiffness[index], dt_s)
            instance = cls(0.0)
            # One call for all rows of a class, each row's strength passed to the hook: the
            # effects' forces are elementwise (a hook that is not falls back to one call per row).
            state = instance.initial_state(strength[index], (index.size,), context)
            groups.append([slice(None) if whole else index, cls, strength[index], context, True,
                           instance, None if state is None else np.array(state, dtype=float)])

    def row_context(context, i):
        k = np.broadcast_to(context.static_t8_stiffness_N_per_m, (i + 1,))[i]
        return HumanEffectContext(float(k), context.dt_s)

    def per_row(cls, strengths, context, u, v, state):
        parts = []
        for i, s in enumerate(strengths):
            effect, at = cls(float(s)), (u[i:i + 1], v[i:i + 1], row_context(context, i))
            parts.append(effect.t8_force(*at) if state is None
                         else effect.force_with_derivatives(float(s), *at, state[i:i + 1]))
        return tuple(np.concatenate([np.broadcast_to(p[j], (1,)) for p in parts]) for j in range(3))

    def call(group, u, v):
        _, cls, strengths, context, vectorised, instance, state = group
        extra = () if state is None else (state,)
        if vectorised:
            try:
                return instance.force_with_derivatives(strengths, u, v, context, *extra)
            except (TypeError, ValueError):
                group[4] = False
        return per_row(cls, strengths, context, u, v, state)

    def t8_force(u, v):
        if len(groups) == 1 and isinstance(groups[0][0], slice):  # one class on every row
            return tuple(np.broadcast_to(x, u.shape) for x in call(groups[0], u, v))
        force, d_du, d_dv = np.zeros_like(u), np.zeros_like(u), np.zeros_like(u)
        for group in groups:
            index = group[0]
            f, fu, fv = call(group, u[index], v[index])
            force[index] += f
            d_du[index] += fu
            d_dv[index] += fv
        return force, d_du, d_dv

    def advance(u, v):
        for group in groups:
            state = group[6]
            if state is None:
                continue
            index, cls, strengths, context, vectorised, instance = group[:6]
            if vectorised:
                new = instance.advance(strengths, u[index], v[index], context, state)
            else:
                new = np.concatenate([cls(float(s)).advance(float(s), u[index][i:i + 1], v[index][i:i + 1],
                                                            row_context(context, i), state[i:i + 1])
                                      for i, s in enumerate(strengths)])
            group[6] = np.asarray(new, dtype=float)

    stateful = any(group[6] is not None for group in groups)
    return t8_force, (advance if stateful else None)
