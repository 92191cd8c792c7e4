"""Seeded points in the unit hypercube: ``sobol``, ``lhs``, ``random`` and ``saltelli``.

``unit_samples(sampler, n, d, seed)`` returns an (n_points, d) array in (0, 1). The same
(sampler, n, d, seed) always gives the same points. Sobol is scrambled (Owen) and drawn with
``random_base2`` so its balance properties hold; when ``n`` is not a power of two the first
``n`` points of the next power-of-two sequence are used. ``saltelli`` is SALib's Sobol'
sensitivity design: ``n`` base samples give ``n * (d + 2)`` points (first and total order),
in the order SALib's ``sobol.analyze`` expects.

``first`` asks for only the first points of the design: ``sobol`` and ``random`` draw just
those (their sequences do not depend on ``n``), so ``sweep show`` of a huge definition
allocates nothing per sample; ``lhs`` and ``saltelli`` designs depend on ``n`` as a whole
and are drawn whole, then cut (the definition's limits bound their size).
"""

from __future__ import annotations

import math

import numpy as np

SAMPLERS = ("sobol", "lhs", "random", "saltelli")


def n_points(sampler: str, n: int, d: int) -> int:
    return n * (d + 2) if sampler == "saltelli" else n


def unit_samples(sampler: str, n: int, d: int, seed: int, first: int | None = None) -> np.ndarray:
    total = n_points(sampler, n, d)
    k = total if first is None else min(first, total)
    if d == 0:
        return np.empty((k, 0))
    from scipy.stats import qmc  # imported here: it pulls in all of scipy.stats

    if sampler == "sobol":
        engine = qmc.Sobol(d, scramble=True, rng=np.random.default_rng(seed))
        if first is not None:  # the sequence's first k points, as random_base2 would give them
            import warnings

            with warnings.catch_warnings():  # balance is a property of the whole design
                warnings.simplefilter("ignore", UserWarning)
                return engine.random(k) if k else np.empty((0, d))
        return engine.random_base2(max(0, math.ceil(math.log2(n))))[:n]
    if sampler == "random":
        return np.random.default_rng(seed).random((k, d))
    return _whole_design(sampler, n, d, seed)[:k]


def _whole_design(sampler: str, n: int, d: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    if sampler == "lhs":
        return qmc.LatinHypercube(d, rng=np.random.default_rng(seed)).random(n)
    if sampler == "saltelli":
        from SALib.sample import sobol as salib_sobol

        problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
        points = salib_sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
        # Scrambled Sobol points can touch 0 exactly; an inverse CDF needs the open interval.
        return np.clip(points, 1e-12, 1.0 - 1e-12)
    raise ValueError(f"unknown sampler {sampler!r}")
