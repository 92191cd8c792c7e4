"""Benchmarks of the human trunk model (figures, not tests): medians over repeats.

Contract: :func:`run` returns a JSON-ready dict with

- ``build_20_modes_ms``: assembling one subject from scratch (topology, 335 element matrices,
  sparse assembly) plus its first 20 modes by shift-invert Lanczos; target ≤ 50 ms;
- ``modes_cached_topology_ms``: 20 modes at a new stiffness scale with the topology cached,
  and ``ritz_modes_ms`` the same from the calibration's Ritz basis;
- ``modal_response_2s_ms``: one 2 s, 2 kHz T8 response in modal coordinates with the
  kernels cached (``_cold_ms``: including the kernel build); target ≤ 1 ms;
- ``full_space_2s_ms`` and ``speedup_modal_vs_full``: full-space sparse Newmark over the same
  2 s, measured side by side, with the accuracy of the modal result against it
  (relative RMS and max error at T8) reported alongside; target ≥ 50×.

The demo's ``trunklab bench`` calls :func:`run`.
"""

from __future__ import annotations


import numpy as np

from trunklab.bench.timing import median_wall_and_cpu

from trunklab.datagen.human.anthropometry import SUBJECTS
from trunklab.datagen.human.excitation import step_force
from trunklab.datagen.human.model import HumanTrunk
from trunklab.datagen.human.newmark import full_space_newmark
from trunklab.datagen.human.parameters import TrunkParameters
from trunklab.datagen.human.reduced import ritz_modes, stiffness_family_basis
from trunklab.datagen.human.structure import trunk_modes, trunk_structure

_PARAMS = TrunkParameters(stiffness_scale=1.9, mass_scale=0.3, damping_ratio=0.25)


_CPU_MS: dict[str, float] = {}


def _median_ms(fn, repeats: int, label: str | None = None) -> float:
    """Median wall time (ms); with ``label``, the median process CPU time is kept as well.

    On a shared machine the CPU time is the better estimate of the uncontended wall time of
    single-threaded work, so both are reported.
    """
    wall, cpu = median_wall_and_cpu(fn, repeats)
    if label:
        _CPU_MS[label] = 1e3 * cpu
    return 1e3 * wall


def run(quick: bool = False) -> dict:
    repeats = 3 if quick else 15
    subject = SUBJECTS["P1"]

    def build_and_modes():
        trunk_structure.cache_clear()
        trunk_modes.cache_clear()
        trunk_modes(subject, _PARAMS.stiffness_scale, 20)

    build_ms = _median_ms(build_and_modes, repeats, "build_20_modes_ms")
    scales = iter(np.linspace(1.5, 2.5, 10 * repeats))
    trunk_structure(subject)
    modes_ms = _median_ms(lambda: trunk_modes.__wrapped__(subject, float(next(scales)), 20), repeats,
                          "modes_cached_topology_ms")
    stiffness_family_basis(subject)
    ritz_ms = _median_ms(lambda: ritz_modes(subject, float(next(scales)), 20), repeats)

    t, force = step_force(100.0, duration_s=2.0)
    trunk = HumanTrunk(subject, _PARAMS, n_modes=20)
    modal = trunk.simulate(force).t8_displacement_m  # builds the kernels
    warm_ms = _median_ms(lambda: trunk.simulate(force), 10 * repeats, "modal_response_2s_ms")
    cold_ms = _median_ms(lambda: HumanTrunk(subject, _PARAMS, n_modes=20).simulate(force), repeats)

    structure = trunk.structure
    alpha, beta = trunk.rayleigh_coefficients
    K, M = structure.stiffness(_PARAMS.stiffness_scale), structure.mass(_PARAMS.mass_scale)
    C = alpha * M + beta * K
    full_repeats = 1 if quick else 3
    result = {}

    def full():
        result["u"] = full_space_newmark(K, C, M, structure.t8_dof, force, t[1] - t[0])[:, structure.t8_dof]

    full_ms = _median_ms(full, full_repeats, "full_space_2s_ms")
    reference = result["u"]
    error = modal - reference
    return {
        "subject": "P1",
        "repeats": repeats,
        "n_dof": trunk.n_dof,
        "build_20_modes_ms": build_ms,
        "modes_cached_topology_ms": modes_ms,
        "ritz_modes_ms": ritz_ms,
        "modal_response_2s_ms": warm_ms,
        "modal_response_2s_cold_ms": cold_ms,
        "full_space_2s_ms": full_ms,
        "speedup_modal_vs_full": full_ms / warm_ms,
        "speedup_modal_cold_vs_full": full_ms / cold_ms,
        "modal_vs_full_rel_rms_error": float(np.sqrt(np.mean(error**2) / np.mean(reference**2))),
        "modal_vs_full_rel_max_error": float(np.max(np.abs(error)) / np.max(np.abs(reference))),
        "cpu_ms": dict(_CPU_MS),
        "load_average_1min": _load_average(),
        "targets": {"build_20_modes_ms": 50.0, "modal_response_2s_ms": 1.0, "speedup_modal_vs_full": 50.0},
    }


def _load_average() -> float | None:
    try:
        import os

        return float(os.getloadavg()[0])
    except (OSError, AttributeError):
        return None


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
