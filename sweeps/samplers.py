"""Seeded points in the unit hypercube: ``sobol``, ``lhs``, ``random`` and ``saltelli``.

``unit_samples(sampler, n, d, seed)`` returns an (n_points, d) array in (0, 1). The same
(sampler, n, d, seed) always gives the same points. Sobol is scrambled (Owen) and drawn with
``random_base2`` so its balance properties hold; when ``n`` is not a power of two the first
``n`` points of the next power-of-two sequence are used. ``saltelli`` is SALib's Sobol'
sensitivity design: ``n`` base samples give ``n * (d + 2)`` points (first and total order),
in the order SALib's ``sobol.analyze`` expects.

``first`` asks for only the first points of the design, the same values the whole design
starts with, drawn without memory per sample (``sweep show`` of a huge definition):
``sobol`` and ``random`` sequences do not depend on ``n``; a ``saltelli`` row block depends
only on its own base point, the matching point of SALib's Sobol' sequence, so the first
``ceil(first / (d + 2))`` base points give the first rows. An ``lhs`` design is one
permutation of all ``n`` strata per dimension, so no prefix exists without it:
:func:`draws_prefix` says when ``first`` would have to draw it whole (more than
:data:`MAX_WHOLE_DRAW_VALUES` values) and ``unit_samples`` then refuses (``ValueError``).
"""

from __future__ import annotations

import math

import numpy as np

SAMPLERS = ("sobol", "lhs", "random", "saltelli")
# The largest lhs design (points x dimensions, 2 MB of float64) that ``first`` draws whole.
MAX_WHOLE_DRAW_VALUES = 1 << 18


def n_points(sampler: str, n: int, d: int) -> int:
    return n * (d + 2) if sampler == "saltelli" else n


def draws_prefix(sampler: str, n: int, d: int) -> bool:
    """Whether ``unit_samples(..., first=k)`` can give the first points in bounded memory."""
    return sampler != "lhs" or n * d <= MAX_WHOLE_DRAW_VALUES


def unit_samples(sampler: str, n: int, d: int, seed: int, first: int | None = None) -> np.ndarray:
    total = n_points(sampler, n, d)
    k = total if first is None else min(first, total)
    if d == 0 or k == 0:
        return np.empty((k, d))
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
    if first is not None and sampler == "saltelli":
        return _saltelli_rows(-(-k // (d + 2)), d, seed)[:k]
    if first is not None and not draws_prefix(sampler, n, d):
        raise ValueError(f"the first points of an {sampler} design of {n} points in {d} "
                         "dimensions exist only with the whole design")
    return _whole_design(sampler, n, d, seed)[:k]


def _saltelli_rows(m: int, d: int, seed: int) -> np.ndarray:
    """The first ``m`` row blocks (A, AB_1..AB_d, B; first order) of SALib's design, from
    the first ``m`` points of the same scrambled 2d-dimensional Sobol' sequence it draws."""
    import warnings

    from scipy.stats import qmc

    with warnings.catch_warnings():  # balance is a property of the whole design
        warnings.simplefilter("ignore")
        base = qmc.Sobol(d=2 * d, scramble=True, seed=seed).random(m) if m else np.empty((0, 2 * d))
    a, b = base[:, :d], base[:, d:]
    blocks = np.repeat(a[:, None, :], d + 2, axis=1)  # (m, d + 2, d)
    for j in range(d):
        blocks[:, 1 + j, j] = b[:, j]  # AB_j: A with column j taken from B
    blocks[:, d + 1, :] = b
    return np.clip(blocks.reshape(m * (d + 2), d), 1e-12, 1.0 - 1e-12)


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
