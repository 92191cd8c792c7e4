"""The human trunk model: a subject, effective parameters, effects, and its step responses.

Contract: ``HumanTrunk(anthropometry, params, effects, n_modes, modal_solver=None)`` stores
its arguments; the structure and modes are built (and cached per anthropometry and stiffness
scale) on first use, the modes by the exact sparse eigen-solve unless a ``modal_solver``
(e.g. ``trunklab.datagen.human.population_basis.ReducedBasisModes``) is given. :meth:`HumanTrunk.simulate` takes a force history at T8, directed anteriorly, of shape
(n_t,) or (B, n_t), and returns a :class:`HumanResponse` with T8's anterior displacement (m)
of the same shape and, on request, every node's translation. With no active effect it runs
linear modal Newmark exactly, as an FFT convolution with the modes' cached discrete impulse
responses (``trunklab.datagen.human.convolution``); with effects, the batched nonlinear modal Newmark.
Either way T8 also gets the quasi-static share of the truncated modes (static correction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from trunklab.datagen.effects.base import Effect
from trunklab.datagen.errors import InputError
from trunklab.datagen.human.anthropometry import Anthropometry
from trunklab.datagen.human.beam import DOF_PER_NODE
from trunklab.datagen.human.convolution import ModalKernels, convolve_modes, modal_kernels
from trunklab.datagen.human.nonlinear import modal_newmark_t8_nonlinear
from trunklab.datagen.human.parameters import TrunkParameters
from trunklab.datagen.human.structure import (
    Modes, dominant_mode, modal_damping_ratios, rayleigh_damping, trunk_modes, trunk_structure,
)

DEFAULT_DT_S = 1.0 / 2000.0


@dataclass(frozen=True)
class HumanResponse:
    t_s: np.ndarray  # (n_t,)
    force_N: np.ndarray  # (n_t,) or (B, n_t)
    t8_displacement_m: np.ndarray  # same shape as force_N, anterior positive
    node_displacement_m: np.ndarray | None = None  # (n_t, n_nodes, 3) or (B, n_t, n_nodes, 3)


class HumanTrunk:
    def __init__(self, anthropometry: Anthropometry, params: TrunkParameters = TrunkParameters(),
                 effects: tuple[Effect, ...] = (), n_modes: int = 20, modal_solver=None):
        self.anthropometry = anthropometry
        self.params = params
        self.effects = tuple(effects)
        self.n_modes = n_modes
        # None: the exact sparse eigen-solve (``trunk_modes``). Otherwise an object with
        # ``modes(anthropometry, stiffness_scale, n_modes) -> Modes`` and
        # ``t8_dof(anthropometry) -> int`` (e.g. ``population_basis.ReducedBasisModes``).
        self.modal_solver = modal_solver

    # --- validation and cached pieces -------------------------------------------------
    def _validated(self) -> None:
        self.anthropometry.validate()
        self.params.validate()
        if not isinstance(self.n_modes, int) or not 1 <= self.n_modes <= 200:
            raise InputError(f"n_modes: {self.n_modes!r} must be an integer in [1, 200]")
        for effect in self.effects:
            if getattr(effect, "model", None) != "human":
                raise InputError(f"effects: {effect!r} is not a human effect")
            effect.validate()

    @cached_property
    def structure(self):
        self._validated()
        return trunk_structure(self.anthropometry)

    @cached_property
    def modes(self) -> Modes:
        if self.modal_solver is None:
            self.structure  # validates and builds the structure first
            base = trunk_modes(self.anthropometry, float(self.params.stiffness_scale), self.n_modes)
        else:  # the solver needs no assembled structure: validate only
            self._validated()
            base = self.modal_solver.modes(self.anthropometry, float(self.params.stiffness_scale), self.n_modes)
        return base.scaled(self.params.mass_scale)

    @cached_property
    def t8_dof(self) -> int:
        """Index of T8's anterior translation among the free DOFs."""
        if self.modal_solver is None:
            return self.structure.t8_dof
        return self.modal_solver.t8_dof(self.anthropometry)

    @cached_property
    def rayleigh_coefficients(self) -> tuple[float, float]:
        """(α, β) of C = αM + βK with the mass and stiffness scales applied."""
        dominant = dominant_mode(self.modes, self.t8_dof)
        return rayleigh_damping(self.params.damping_ratio, float(self.modes.omega_rad_s[dominant]))

    @cached_property
    def modal_damping_ratios(self) -> np.ndarray:
        return modal_damping_ratios(*self.rayleigh_coefficients, self.modes.omega_rad_s)

    # --- counts and geometry ----------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.structure.topology.n_nodes

    @property
    def n_dof(self) -> int:
        """Free (unconstrained) degrees of freedom."""
        return len(self.structure.free_dofs)

    @property
    def n_elements(self) -> int:
        return len(self.structure.topology.elements)

    @property
    def n_muscle_elements(self) -> int:
        return int(self.structure.topology.is_muscle.sum())

    @property
    def total_mass_kg(self) -> float:
        """de Leva mass of the modelled segments (trunk, head and neck), kg, unscaled."""
        return float(self.structure.node_mass_kg.sum())

    @property
    def simulated_mass_kg(self) -> float:
        """The mass the dynamics use: ``mass_scale`` × :attr:`total_mass_kg`."""
        return self.total_mass_kg * self.params.mass_scale

    @property
    def modes_hz(self) -> np.ndarray:
        return self.modes.omega_rad_s / (2.0 * math.pi)

    @property
    def node_positions_m(self) -> np.ndarray:
        return self.structure.topology.node_positions_m

    @property
    def elements(self) -> np.ndarray:
        return self.structure.topology.elements

    @property
    def element_group(self) -> tuple[str, ...]:
        return self.structure.topology.element_group

    @property
    def static_t8_stiffness_N_per_m(self) -> float:
        return self.modes.static_t8_stiffness_N_per_m

    # --- dynamics ---------------------------------------------------------------------
    def simulate(self, force_N, dt_s: float = DEFAULT_DT_S, keep_nodes: bool = False) -> HumanResponse:
        force = np.asarray(force_N, dtype=float)
        if force.ndim not in (1, 2) or force.shape[-1] < 2:
            raise InputError(f"force_N: shape {force.shape} must be (n_t,) or (B, n_t) with n_t >= 2")
        if not np.all(np.isfinite(force)):
            raise InputError("force_N: contains NaN or infinite values")
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise InputError(f"dt_s: {dt_s!r} must be positive")
        modes = self.modes
        phi_t8 = modes.shapes[self.t8_dof]
        active = [e for e in self.effects if not e.is_null]
        if active:
            from trunklab.datagen.effects.human import HumanEffectContext

            context = HumanEffectContext(modes.static_t8_stiffness_N_per_m)

            def t8_force(u, v):
                force, d_du, d_dv = active[0].t8_force(u, v, context)
                for effect in active[1:]:
                    f, fu, fv = effect.t8_force(u, v, context)
                    force, d_du, d_dv = force + f, d_du + fu, d_dv + fv
                return force, d_du, d_dv

            q, net = modal_newmark_t8_nonlinear(modes.omega_rad_s, self.modal_damping_ratios, phi_t8,
                                                np.atleast_2d(force), dt_s, t8_force, self.residual_flexibility)
            if force.ndim == 1:
                q, net = q[0], net[0]
        else:
            # Linear: exact modal Newmark as one FFT convolution with cached kernels.
            kernels = self._kernels(dt_s, force.shape[-1])
            net = force
            if keep_nodes:
                q = convolve_modes(kernels, force) * phi_t8[:, None]
                t8 = np.einsum("n,...nt->...t", phi_t8, q) + self.residual_flexibility * net
            else:
                t8 = convolve_modes(kernels, force, phi_t8**2) + self.residual_flexibility * net
            nodes = self._node_translations(q, net) if keep_nodes else None
            return HumanResponse(t_s=np.arange(force.shape[-1]) * dt_s, force_N=force,
                                 t8_displacement_m=t8, node_displacement_m=nodes)
        t8 = np.einsum("n,...nt->...t", phi_t8, q) + self.residual_flexibility * net
        nodes = self._node_translations(q, net) if keep_nodes else None
        t = np.arange(force.shape[-1]) * dt_s
        return HumanResponse(t_s=t, force_N=force, t8_displacement_m=t8, node_displacement_m=nodes)

    def _kernels(self, dt_s: float, n_t: int) -> ModalKernels:
        cache = self.__dict__.setdefault("_kernel_cache", {})
        key = (float(dt_s), int(n_t))
        if key not in cache:
            cache.clear()  # one force length at a time is the common case; keep memory flat
            cache[key] = modal_kernels(self.modes.omega_rad_s, self.modal_damping_ratios, dt_s, n_t)
        return cache[key]

    @cached_property
    def residual_flexibility(self) -> float:
        """T8 flexibility (m/N) of the truncated modes, applied quasi-statically."""
        return self.modes.residual_t8_flexibility(self.t8_dof)

    def _node_translations(self, modal_displacement: np.ndarray, net_force: np.ndarray) -> np.ndarray:
        structure, modes = self.structure, self.modes
        phi_t8 = modes.shapes[structure.t8_dof]
        residual_shape = modes.static_t8_shape - modes.shapes @ (phi_t8 / modes.omega_rad_s**2)
        full = np.zeros((DOF_PER_NODE * self.n_nodes, self.n_modes + 1))
        full[structure.free_dofs, :-1] = modes.shapes
        full[structure.free_dofs, -1] = residual_shape
        translations = full.reshape(self.n_nodes, DOF_PER_NODE, self.n_modes + 1)[:, :3, :]
        generalised = np.concatenate([modal_displacement, net_force[..., None, :]], axis=-2)
        return np.einsum("kdn,...nt->...tkd", translations, generalised)
