"""Benchmarks, kept out of the test suite: each module's ``run(quick: bool) -> dict`` times a
fast path against its reference in the same process (medians over repeats, ratios side by
side) and records the accuracy check beside each ratio. ``trunklab bench`` runs them all;
``python -m trunklab.bench.NAME`` runs one where it has a ``__main__`` block.

- :mod:`~trunklab.bench.human`: modal projection against full-space sparse Newmark;
- :mod:`~trunklab.bench.elephant`: the compiled rod batch against ``solve_ivp``, and the
  force estimation's built-once cvxpy problem against one rebuilt every step;
- :mod:`~trunklab.bench.diagnosis`: whole diagnoses of both models;
- :mod:`~trunklab.bench.sweeps`: sweep throughput and scaling on the pool and Dask engines;
- :mod:`~trunklab.bench.surrogates`: surrogates against the physics on the same rows;
- :mod:`~trunklab.bench.timing`: the median wall and CPU time helper they share.
"""
