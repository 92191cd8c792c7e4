"""A reduced basis for the modes of a whole population: any height, mass and stiffness scale.

Contract: :func:`population_basis` (cached per sex in memory and on disk,
``trunklab.datagen.human.basis_cache``; about 4 CPU-s to build) builds
two mass-orthonormal bases in the homothetic coordinates of
``trunklab.datagen.human.family`` and projects every term of the family on them once:

- a *modal* basis: the POD of the exact lowest modes (``trunk_modes``) and static T8
  deflections at a grid of (height, BMI, stiffness scale) spanning :data:`BOX`;
- a *static* basis: the POD of static T8 deflections on a finer grid (one sparse solve each),
  which gives the T8 static flexibility, and so the truncated modes' quasi-static share, to
  about 1e-7 relative.

:func:`reduced_modes` then returns :class:`~trunklab.datagen.human.structure.Modes` for one subject
from two small dense problems (a projected eigen-solve of ``MODAL_BASIS_SIZE`` and a
``STATIC_BASIS_SIZE`` solve, about 3 ms) instead of a sparse shift-invert Lanczos run (about
30 ms), or ``None`` for a subject outside :data:`BOX`, where the basis is not validated.
Ritz frequencies are upper bounds of the exact ones. Inside the box the tests bound, against
``trunk_modes``, the frequency of every mode that matters at T8 and the T8 step response
itself (``tests/human/test_population_basis.py``). ``HumanTrunk(...,
modal_solver=ReducedBasisModes())`` uses it and falls back to the exact solve on ``None``.

Why a per-subject residual check is not used: the rigid (bone) DOFs are ~10⁴ times stiffer
than the soft tissue, so the residual norms that bound a Ritz eigenvalue's error exceed the
true error by four orders of magnitude here and would reject every subject.
"""

from __future__ import annotations

import contextlib
import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from trunklab.datagen.human import basis_cache
from trunklab.datagen.human.anthropometry import REFERENCE_HEIGHT_M, Anthropometry
from trunklab.datagen.human.family import AnthropometricFamily, anthropometric_family
from trunklab.datagen.human.structure import Modes, trunk_modes

# The grid the modal snapshots are taken on: height (cm), BMI (kg/m²), stiffness scale. Its
# extremes are the box the basis is used in (tested at the box's corners).
GRID = {"height_cm": (147.0, 100.0 * REFERENCE_HEIGHT_M, 205.0), "bmi_kg_per_m2": (17.0, 23.5, 33.0),
        "stiffness_scale": (0.5, 0.9, 1.6, 2.9, 5.2)}
BOX = {name: (values[0], values[-1]) for name, values in GRID.items()}
SNAPSHOT_MODES = 24  # a few modes beyond the 20 a sweep keeps, so mode 20 is well resolved
MAX_MODES = 20
MODAL_BASIS_SIZE = 160
POD_WEIGHT_POWER = 1.0
STATIC_BASIS_SIZE = 20


_ARRAYS = ("modal", "modal_terms", "static", "static_terms")


@dataclass(frozen=True)
class PopulationBasis:
    family: AnthropometricFamily
    modal: np.ndarray  # (n_free, n_modal), M_w-orthonormal
    modal_terms: np.ndarray  # (n_terms, n_modal, n_modal): Vᵀ K_j V
    static: np.ndarray  # (n_free, n_static)
    static_terms: np.ndarray


def _person(height_cm: float, bmi: float, sex: str) -> Anthropometry:
    return Anthropometry(30.0, bmi * (height_cm / 100.0) ** 2, height_cm, sex)


def _pod(columns: list[np.ndarray], root_mass: np.ndarray, size: int, weights=None) -> np.ndarray:
    """The ``size`` leading M_w-orthonormal POD vectors of the snapshots, each scaled to
    M_w-norm ``weights`` (1 when not given)."""
    weighted = root_mass[:, None] * np.column_stack(columns)
    weighted /= np.linalg.norm(weighted, axis=0)
    if weights is not None:
        weighted *= np.concatenate(weights)
    left, _, _ = np.linalg.svd(weighted, full_matrices=False)
    return left[:, :size] / root_mass[:, None]


def _project(family: AnthropometricFamily, basis: np.ndarray) -> np.ndarray:
    terms = []
    for data in family.term_data:
        matrix = family.pattern.copy()
        matrix.data = data
        terms.append(basis.T @ (matrix @ basis))
    return np.array(terms)


def _static_deflection(family, person, stiffness_scale) -> np.ndarray:
    unit = np.zeros(len(family.free_dofs))
    unit[family.t8_dof] = 1.0
    return spla.spsolve(family.stiffness(person, stiffness_scale).tocsc(), unit)


@lru_cache(maxsize=2)
def population_basis(sex: str = "male") -> PopulationBasis:
    family = anthropometric_family(sex)
    arrays = basis_cache.load(sex)
    if arrays is None or set(arrays) != set(_ARRAYS):
        # One BLAS thread, whoever calls: a threaded SVD or product sums in another order,
        # and the basis (so every subject's modes) must be the same bits in every process.
        with _single_threaded_blas():
            arrays = _build(family, sex)
        basis_cache.store(sex, arrays)
    return PopulationBasis(family, **{name: arrays[name] for name in _ARRAYS})


def _single_threaded_blas():
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a declared dependency
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def _build(family: AnthropometricFamily, sex: str) -> dict[str, np.ndarray]:
    modal, static, importance = [], [], []
    for height, bmi, scale in itertools.product(*GRID.values()):
        person = _person(height, bmi, sex)
        modes = trunk_modes(person, scale, SNAPSHOT_MODES)
        d = family.dof_scale(person)
        modal.append(modes.shapes / d[:, None])
        # Lower modes weigh more: they carry the T8 response, and an error in a low
        # frequency shifts the response more than the same error in a high one.
        importance.append((modes.omega_rad_s[0] / modes.omega_rad_s) ** POD_WEIGHT_POWER)
        static.append(modes.static_t8_shape / d)
    fine = itertools.product(np.linspace(*BOX["height_cm"], 5), np.linspace(*BOX["bmi_kg_per_m2"], 4),
                             np.geomspace(*BOX["stiffness_scale"], 6))
    static_fine = [_static_deflection(family, _person(h, b, sex), s) for h, b, s in fine]
    root_mass = np.sqrt(family.mass_per_kg)
    modal_basis = _pod(modal + static, root_mass, MODAL_BASIS_SIZE,
                       importance + [np.ones(1)] * len(static))
    static_basis = _pod(static + static_fine, root_mass, STATIC_BASIS_SIZE)
    return {"modal": modal_basis, "modal_terms": _project(family, modal_basis),
            "static": static_basis, "static_terms": _project(family, static_basis)}


def in_box(anthropometry: Anthropometry, stiffness_scale: float) -> bool:
    values = (anthropometry.height_cm, anthropometry.bmi, stiffness_scale)
    return all(lo <= v <= hi for v, (lo, hi) in zip(values, BOX.values()))


def ritz_population_modes(anthropometry: Anthropometry, stiffness_scale: float, n_modes: int) -> Modes:
    """Ritz modes of one subject from :func:`population_basis` (no range check)."""
    basis = population_basis(anthropometry.sex)
    family = basis.family
    coefficients = family.coefficients(anthropometry, stiffness_scale)
    h = anthropometry.height_scale / family.reference_height_scale
    # M̃ = h² m M_w and the basis is M_w-orthonormal: the reduced pencil is (Σ c_j Vᵀ K_j V, h² m I).
    mass_factor = h * h * anthropometry.mass_kg
    reduced = np.tensordot(coefficients, basis.modal_terms, 1)
    eigenvalues, vectors = sla.eigh(reduced, subset_by_index=[0, n_modes - 1], driver="evr",
                                    check_finite=False)
    d = family.dof_scale(anthropometry)
    shapes = (d / np.sqrt(mass_factor))[:, None] * (basis.modal @ vectors)
    sign = np.where(shapes[family.t8_dof] < 0, -1.0, 1.0)
    # Static T8 deflection K⁻¹ e_T8 = D K̃⁻¹ D e_T8, Galerkin on the static basis.
    static_reduced = np.tensordot(coefficients, basis.static_terms, 1)
    static_t8 = basis.static[family.t8_dof]
    static_shape = d * (basis.static @ np.linalg.solve(static_reduced, h * static_t8))
    return Modes(np.sqrt(eigenvalues / mass_factor), shapes * sign, 1.0 / static_shape[family.t8_dof],
                 static_shape)


def reduced_modes(anthropometry: Anthropometry, stiffness_scale: float, n_modes: int) -> Modes | None:
    """Modes from the population basis, or ``None`` outside :data:`BOX` or beyond :data:`MAX_MODES`."""
    if n_modes > MAX_MODES or not in_box(anthropometry, stiffness_scale):
        return None
    return ritz_population_modes(anthropometry, stiffness_scale, n_modes)


@dataclass(frozen=True)
class ReducedBasisModes:
    """Modal solver for ``HumanTrunk``: the population basis where it passes, else exact."""

    def modes(self, anthropometry: Anthropometry, stiffness_scale: float, n_modes: int) -> Modes:
        reduced = reduced_modes(anthropometry, stiffness_scale, n_modes)
        return reduced if reduced is not None else trunk_modes(anthropometry, stiffness_scale, n_modes)

    def t8_dof(self, anthropometry: Anthropometry) -> int:
        return anthropometric_family(anthropometry.sex).t8_dof

    def warm(self, sex: str) -> None:
        """Build the basis now (e.g. before worker processes fork, so they share it)."""
        population_basis(sex)
