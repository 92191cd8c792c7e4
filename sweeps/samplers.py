"""Seeded points in the unit hypercube: ``sobol``, ``lhs``, ``random`` and ``saltelli``.

``unit_samples(sampler, n, d, seed)`` returns an (n_points, d) array in (0, 1). The same
(sampler, n, d, seed) always gives the same points. Sobol is scrambled (Owen) and drawn with
``random_base2`` so its balance properties hold; when ``n`` is not a power of two the first
``n`` points of the next power-of-two sequence are used. ``saltelli`` is SALib's Sobol'
sensitivity design: ``n`` base samples give ``n * (d + 2)`` points (first and total order),
in the order SALib's ``sobol.analyze`` expects.
"""

from __future__ import annotations

import math

import numpy as np

SAMPLERS = ("sobol", "lhs", "random", "saltelli")


def n_points(sampler: str, n: int, d: int) -> int:
    return n * (d + 2) if sampler == "saltelli" else n


def unit_samples(sampler: str, n: int, d: int, seed: int) -> np.ndarray:
    if d == 0:
        return np.empty((n_points(sampler, n, d), 0))
    from scipy.stats import qmc  # imported here: it pulls in all of scipy.stats

    if sampler == "sobol":
        engine = qmc.Sobol(d, scramble=True, rng=np.random.default_rng(seed))
        return engine.random_base2(max(0, math.ceil(math.log2(n))))[:n]
    if sampler == "lhs":
        return qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(n)
    if sampler == "random":
        return np.random.default_rng(seed).random((n, d))
    if sampler == "saltelli":
        from SALib.sample import sobol as salib_sobol

        problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
        points = salib_sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
        # Scrambled Sobol points can touch 0 exactly; an inverse CDF needs the open interval.
        return np.clip(points, 1e-12, 1.0 - 1e-12)
    raise ValueError(f"unknown sampler {sampler!r}")
