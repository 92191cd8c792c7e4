"""Truth backbones for the elephant diagnosis from PyElastica, a simulator that is not trunklab's.

Nothing here imports trunklab. Each reach is a PyElastica Cosserat rod shaped like seed 001's
trunk: 1.85 m long, 100 kg, radius tapering linearly from 0.20 m at the base to 0.05 m at
the tip, Young's modulus 1e6 Pa (shear modulus E/3, incompressible tissue), base clamped,
gravity along -z, hanging straight down at rest, 45 elements, PositionVerlet at the
largest step not above PyElastica's recommended 0.01 dx that divides the 10 ms frame.
The files are written with pandas in the columns the diagnosis reads (``trial,
movement_class, t_s, section, x_m, y_m, z_m``, section 1 at the base, 10 at the tip, the
rod's nodes at arc length k L / 9), and the truth goes to ``<stem>.truth.json`` beside
them, which the diagnosis must never open.

Muscles. The rod is moved by internal muscle couples, never by external loads: an active
bending moment m(x, t) = b(t) sigma_bend pi r(x)^3 / 8 exp(-(x - c)^2 / (2 w^2)) about the
rod's second director (the moment of a longitudinal muscle stress sigma_bend acting on one
eighth of the section at the section's radius, so it bends the trunk towards its dorsal
side, +x) and, for a BE reach, an active axial strain e(x, t) = b(t) eps exp(-(x - c_e)^2 /
(2 w_e^2)) (the elongation that radial contraction gives a muscular hydrostat). Both are
written into the rod's rest curvature and rest strain, scaled by its own stiffness (a
moment m is a rest curvature m / B), which is how an internal active stress enters a
Cosserat rod: the forces and couples on the rod sum to zero. b(t) is a minimum-jerk rise
over the first 80 % of the reach, then a hold. Each reach starts from the rod settled
under gravity (0.6 s with an extra drag of 30 /s on the nodes, then removed).

Damping: PyElastica's ``AnalyticalLinearDamper``, uniform constant 2 /s throughout.

Planted variants (``variant``, ``strength``):

- ``none``: the rod above;
- ``stiffness_gradient`` (s): E(x) = E_base (1 - s x), x = arc fraction, on the bending,
  shear and stretch stiffnesses alike (so E at the tip is (1 - s) E at the base);
- ``tissue_viscosity`` (tau, seconds): a Kelvin-Voigt tissue, internal couple
  B tau dkappa/dt and stress S tau dsigma/dt added to the elastic ones (the rate filtered
  at 10 ms, see ``Muscles._viscous``).

Reaches (``draw_reaches``): 1 in 3 a pure bend (B), the others bend and elongate (BE);
bend stress U(100, 300) kPa, bump centre U(0.35, 0.9), width U(0.15, 0.35); BE
elongation eps U(0.12, 0.2) centred U(0.2, 0.6), width U(0.2, 0.35); duration U(1.0, 1.5)
s unless given. ``movement_class`` is what the noise-free backbone did: BE when some
segment lengthened by more than 0.02 m, otherwise B. Noise: i.i.d. Gaussian, 3 mm per
coordinate, from ``numpy.random.default_rng(seed)`` after the reaches are drawn.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

LENGTH_M = 1.85
MASS_KG = 100.0
BASE_RADIUS_M, TIP_RADIUS_M = 0.20, 0.05
YOUNGS_MODULUS_PA = 1.0e6
N_ELEMENTS = 45  # so that the 10 sections fall on every fifth node
N_SECTIONS = 10
FRAME_HZ = 100.0
GRAVITY_M_S2 = 9.81
DAMPING_PER_S = 2.0
SETTLE_S, SETTLE_DRAG_PER_S = 0.6, 30.0
RISE_FRACTION = 0.8
NOISE_M = 0.003
ELONGATION_THRESHOLD_M = 0.02
VISCOUS_FILTER_S = 0.010
VARIANTS = ("none", "stiffness_gradient", "tissue_viscosity")


@dataclass(frozen=True)
class Reach:
    """One reach's muscle programme (stresses in kPa, positions on the arc fraction)."""

    intended: str  # "B" or "BE"
    duration_s: float
    bend_kPa: float
    centre: float
    width: float
    elongation: float = 0.0  # peak active axial strain (BE only)
    elongation_centre: float = 0.5
    elongation_width: float = 0.3


def draw_reaches(n: int, seed: int, duration_range_s=(1.0, 1.5)) -> list[Reach]:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        intended = "B" if k % 3 == 0 else "BE"
        duration = float(np.round(rng.uniform(*duration_range_s), 2))
        bend, centre, width = rng.uniform(100.0, 300.0), rng.uniform(0.35, 0.9), rng.uniform(0.15, 0.35)
        if intended == "BE":
            out.append(Reach(intended, duration, bend, centre, width, rng.uniform(0.12, 0.2),
                             rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.35)))
        else:
            out.append(Reach(intended, duration, bend, centre, width))
    return out


def minimum_jerk(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u * u)


def recommended_time_step_s() -> float:
    """The largest step not above PyElastica's 0.01 dx that divides one frame."""
    dx = LENGTH_M / N_ELEMENTS
    return (1.0 / FRAME_HZ) / math.ceil((1.0 / FRAME_HZ) / (0.01 * dx))


def build_rod(variant: str = "none", strength: float = 0.0, n_elements: int = N_ELEMENTS):
    """The trunk as a PyElastica ``CosseratRod`` (hanging along -z, dorsal side +x)."""
    import elastica as ea

    edges = np.linspace(0.0, 1.0, n_elements + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    radius = BASE_RADIUS_M + (TIP_RADIUS_M - BASE_RADIUS_M) * mid
    volume = float(np.sum(np.pi * radius**2 * LENGTH_M / n_elements))
    rod = ea.CosseratRod.straight_rod(
        n_elements, np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]),
        LENGTH_M, radius, MASS_KG / volume, youngs_modulus=YOUNGS_MODULUS_PA,
        shear_modulus=YOUNGS_MODULUS_PA / 3.0)
    if variant == "stiffness_gradient":
        voronoi = edges[1:-1]
        rod.shear_matrix[...] *= (1.0 - strength * mid)[None, None, :]
        rod.bend_matrix[...] *= (1.0 - strength * voronoi)[None, None, :]
    return rod


def _bump(x, centre, width):
    return np.exp(-0.5 * ((x - centre) / width) ** 2)


def make_muscles(n_elements: int = N_ELEMENTS):
    """The forcing class of the internal muscle couples (and the viscous tissue term)."""
    import elastica as ea

    class Muscles(ea.NoForces):
        """Active moment and strain written as rest curvature and rest strain each step;
        a settling drag before the reach starts."""

        def __init__(self, reach: Reach, viscosity_s: float, t_start_s: float):
            super().__init__()
            self.reach, self.viscosity_s, self.t_start_s = reach, viscosity_s, t_start_s
            edges = np.linspace(0.0, 1.0, n_elements + 1)
            self.x_voronoi, self.x_element = edges[1:-1], 0.5 * (edges[1:] + edges[:-1])
            radius = BASE_RADIUS_M + (TIP_RADIUS_M - BASE_RADIUS_M) * self.x_voronoi
            self.moment_per_kPa = 1e3 * np.pi * radius**3 / 8.0 * _bump(self.x_voronoi, reach.centre, reach.width)
            self.strain = reach.elongation * _bump(self.x_element, reach.elongation_centre, reach.elongation_width)
            self.previous = None

        def apply_forces(self, system, time=0.0):
            t = float(time)
            if t < self.t_start_s:
                system.external_forces[...] -= SETTLE_DRAG_PER_S * system.mass[None, :] * system.velocity_collection
            blend = minimum_jerk((t - self.t_start_s) / (RISE_FRACTION * self.reach.duration_s))
            system.rest_kappa[1] = blend * self.reach.bend_kPa * self.moment_per_kPa / system.bend_matrix[1, 1]
            system.rest_kappa[0] = system.rest_kappa[2] = 0.0
            system.rest_sigma[2] = blend * self.strain
            system.rest_sigma[0] = system.rest_sigma[1] = 0.0
            if self.viscosity_s > 0:
                self._viscous(system, t)

        def _viscous(self, system, t):
            """Kelvin-Voigt tissue: the viscous couple tau B dkappa/dt and stress
            tau S dsigma/dt, added to the rod's node forces and element torques by the same
            difference operators as its elastic ones, from the strains of this very step
            (a rest-curvature term would act one step late, and that delay pumps energy
            into the fastest modes). The rate is the strain minus its exponential average
            over VISCOUS_FILTER_S, divided by that time: the true rate at the reaches'
            frequencies (below 16 Hz), bounded at the rod's fastest modes, where a plain
            explicit rate term would need a step several times shorter than PyElastica's."""
            if self.previous is None:
                self.previous = (t, system.kappa.copy(), system.sigma.copy())
                return
            t0, kappa_avg, sigma_avg = self.previous
            w = min((t - t0) / VISCOUS_FILTER_S, 1.0)
            kappa_avg += w * (system.kappa - kappa_avg)
            sigma_avg += w * (system.sigma - sigma_avg)
            self.previous = (t, kappa_avg, sigma_avg)
            rate = self.viscosity_s / VISCOUS_FILTER_S
            couple = rate * np.einsum("ijk,jk->ik", system.bend_matrix, system.kappa - kappa_avg)
            couple /= system.voronoi_dilatation**3
            stress = rate * np.einsum("ijk,jk->ik", system.shear_matrix, system.sigma - sigma_avg)
            stress = np.einsum("jik,jk->ik", system.director_collection, stress) / system.dilatation
            system.external_forces[:, :-1] += stress
            system.external_forces[:, 1:] -= stress
            system.external_torques[:, :-1] += couple
            system.external_torques[:, 1:] -= couple

    return Muscles


def simulate_reach(reach: Reach, variant: str = "none", strength: float = 0.0,
                   dt_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(t_s (n_t,), section centres (n_t, 10, 3)) of one reach at FRAME_HZ, t = 0 at its start."""
    import elastica as ea

    class Trunk(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    dt = recommended_time_step_s() if dt_s is None else dt_s
    sim = Trunk()
    rod = build_rod(variant, strength)
    sim.append(rod)
    sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.add_forcing_to(rod).using(ea.GravityForces, acc_gravity=np.array([0.0, 0.0, -GRAVITY_M_S2]))
    sim.add_forcing_to(rod).using(make_muscles(), reach=reach,
                                  viscosity_s=strength if variant == "tissue_viscosity" else 0.0,
                                  t_start_s=SETTLE_S)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=DAMPING_PER_S, time_step=dt)
    sim.finalize()
    stepper = ea.PositionVerlet()
    per_frame = int(round(1.0 / (FRAME_HZ * dt)))
    n_settle = int(round(SETTLE_S * FRAME_HZ))
    n_frames = int(round(reach.duration_s * FRAME_HZ)) + 1
    sections = np.arange(N_SECTIONS) * (N_ELEMENTS // (N_SECTIONS - 1))
    time, frames = 0.0, []
    for frame in range(n_settle + n_frames):
        if frame >= n_settle:
            frames.append(rod.position_collection[:, sections].T.copy())
        for _ in range(per_frame):
            time = stepper.step(sim, time, dt)
    centres = np.array(frames)
    if not np.all(np.isfinite(centres)):
        raise RuntimeError(f"PyElastica run went unstable ({variant}={strength})")
    return np.arange(n_frames) / FRAME_HZ, centres


def movement_class(centres_m: np.ndarray) -> str:
    lengths = np.linalg.norm(np.diff(centres_m, axis=1), axis=-1)
    return "BE" if np.any(lengths - lengths[0] > ELONGATION_THRESHOLD_M) else "B"


def generate(variant: str, strength: float, seed: int, n_reaches: int = 8,
             duration_range_s=(1.0, 1.5), noise_m: float = NOISE_M) -> tuple[pd.DataFrame, dict]:
    """(backbone frame in the diagnosis's schema, truth dict)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    reaches = draw_reaches(n_reaches, seed, duration_range_s)
    rng = np.random.default_rng([seed, 1])
    frames, classes = [], []
    for k, reach in enumerate(reaches):
        t, centres = simulate_reach(reach, variant, strength)
        label = movement_class(centres)
        classes.append(label)
        noisy = centres + rng.normal(0.0, noise_m, centres.shape)
        frames.append(pd.DataFrame({
            "trial": f"T{k + 1:02d}", "movement_class": label,
            "t_s": np.repeat(t, N_SECTIONS), "section": np.tile(np.arange(1, N_SECTIONS + 1), t.size),
            "x_m": noisy[..., 0].ravel(), "y_m": noisy[..., 1].ravel(), "z_m": noisy[..., 2].ravel()}))
    truth = {"simulator": "pyelastica", "variant": variant,
             "effect": None if variant == "none" else variant,
             "strength": float(strength) if variant != "none" else 0.0, "seed": seed,
             "noise_m": noise_m, "time_step_s": recommended_time_step_s(), "n_elements": N_ELEMENTS,
             "movement_class": classes, "reaches": [asdict(r) for r in reaches]}
    return pd.concat(frames, ignore_index=True), truth


def write(path: str | Path, variant: str, strength: float, seed: int, **options) -> Path:
    """Writes the backbone file and ``<stem>.truth.json`` beside it (atomically); the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frame, truth = generate(variant, strength, seed, **options)
    tmp = path.with_name(path.name + ".tmp")
    frame.to_csv(tmp, index=False)
    tmp.replace(path)
    path.with_name(path.stem + ".truth.json").write_text(json.dumps(truth, indent=2))
    return path


def cached(folder: str | Path, variant: str, strength: float, seed: int, n_reaches: int = 8,
           duration_range_s=(1.0, 1.5)) -> Path:
    """The file of these settings under ``folder``, generated the first time only."""
    lo, hi = duration_range_s
    path = Path(folder) / f"elastica_{variant}_{strength:g}_s{seed}_n{n_reaches}_{lo:g}-{hi:g}.csv"
    if not path.exists():
        write(path, variant, strength, seed, n_reaches=n_reaches, duration_range_s=duration_range_s)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", choices=VARIANTS, default="none")
    parser.add_argument("--strength", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reaches", type=int, default=8)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    print(write(args.out, args.variant, args.strength, args.seed, n_reaches=args.reaches))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
