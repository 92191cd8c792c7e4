"""Marginal distributions of swept parameters, as inverse CDFs of a unit-cube coordinate.

Every distribution maps a uniform coordinate ``u`` in (0, 1) to a value with ``ppf(u)``, so
any sampler (Sobol, Latin hypercube, random, Saltelli) and the Gaussian copula of
:mod:`trunklab.sweeps.correlation` compose with any marginal. ``support()`` is the closed interval the
draws can reach: normal and lognormal draws are limited to ±6 standard deviations of the
underlying normal (a probability of 2e-9 outside), which makes the physical-range check of a
definition exact: the support must lie inside the parameter's physical range.

Kinds and their keys (docs/sweeps.md): fixed(value), uniform(lo, hi), normal(mean, std),
truncnormal(mean, std, lo, hi), lognormal(median, sigma), choice(values[, weights]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr, ndtri

from trunklab.sweeps.keys import Table

TAIL_SIGMAS = 6.0
_U_LO, _U_HI = float(ndtr(-TAIL_SIGMAS)), float(ndtr(TAIL_SIGMAS))


@dataclass(frozen=True)
class Fixed:
    value: float
    kind = "fixed"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        return np.full(np.shape(u), self.value)

    def support(self) -> tuple[float, float]:
        return self.value, self.value


@dataclass(frozen=True)
class Uniform:
    lo: float
    hi: float
    kind = "uniform"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        return self.lo + (self.hi - self.lo) * np.asarray(u)

    def support(self) -> tuple[float, float]:
        return self.lo, self.hi


@dataclass(frozen=True)
class Normal:
    mean: float
    std: float
    kind = "normal"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        return self.mean + self.std * ndtri(np.clip(u, _U_LO, _U_HI))

    def support(self) -> tuple[float, float]:
        return self.mean - TAIL_SIGMAS * self.std, self.mean + TAIL_SIGMAS * self.std


@dataclass(frozen=True)
class TruncNormal:
    mean: float
    std: float
    lo: float
    hi: float
    kind = "truncnormal"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        # Inverse CDF of the normal restricted to [lo, hi]: map u into [Φ(a), Φ(b)].
        a, b = ndtr((self.lo - self.mean) / self.std), ndtr((self.hi - self.mean) / self.std)
        z = ndtri(a + np.asarray(u) * (b - a))
        return np.clip(self.mean + self.std * z, self.lo, self.hi)

    def support(self) -> tuple[float, float]:
        return self.lo, self.hi


@dataclass(frozen=True)
class LogNormal:
    median: float
    sigma: float  # standard deviation of ln(value)
    kind = "lognormal"

    def ppf(self, u: np.ndarray) -> np.ndarray:
        return self.median * np.exp(self.sigma * ndtri(np.clip(u, _U_LO, _U_HI)))

    def support(self) -> tuple[float, float]:
        try:
            spread = math.exp(TAIL_SIGMAS * self.sigma)
        except OverflowError:
            spread = math.inf
        return self.median / spread, self.median * spread


@dataclass(frozen=True)
class Choice:
    values: tuple  # numbers, or strings for a label parameter (e.g. a base subject)
    weights: tuple[float, ...]  # normalised to sum 1
    kind = "choice"

    @property
    def is_label(self) -> bool:
        return isinstance(self.values[0], str)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        edges = np.cumsum(self.weights)[:-1]
        values = np.asarray(self.values, dtype=object if self.is_label else float)
        return values[np.searchsorted(edges, np.asarray(u), side="right")]

    def support(self) -> tuple[float, float]:
        if self.is_label:
            raise TypeError("a label choice has no numeric support")
        return min(self.values), max(self.values)


Distribution = Fixed | Uniform | Normal | TruncNormal | LogNormal | Choice
KINDS = ("fixed", "uniform", "normal", "truncnormal", "lognormal", "choice")


def _positive(table: Table, key: str) -> float:
    value = table.take_float(key)
    if value <= 0:
        raise table.error(key, f"must be > 0, got {value}")
    return value


def _ordered(table: Table) -> tuple[float, float]:
    lo, hi = table.take_float("lo"), table.take_float("hi")
    if not lo < hi:
        raise table.error("lo", f"lo must be < hi, got lo={lo} > hi={hi}" if lo > hi
                          else f"lo must be < hi, got lo = hi = {lo} (use dist = \"fixed\")")
    return lo, hi


def parse_distribution(table: Table) -> Distribution:
    """Read one ``[parameters.NAME]`` table; unknown kinds and keys are errors."""
    kind = table.take_str("dist")
    if kind not in KINDS:
        raise table.error("dist", f"unknown distribution {kind!r}; known: {', '.join(KINDS)}")
    if kind == "fixed":
        dist: Distribution = Fixed(table.take_float("value"))
    elif kind == "uniform":
        dist = Uniform(*_ordered(table))
    elif kind == "normal":
        dist = Normal(table.take_float("mean"), _positive(table, "std"))
    elif kind == "truncnormal":
        mean, std = table.take_float("mean"), _positive(table, "std")
        lo, hi = _ordered(table)
        if not lo <= mean <= hi:
            raise table.error("mean", f"mean {mean} outside [lo, hi] = [{lo}, {hi}]")
        dist = TruncNormal(mean, std, lo, hi)
    elif kind == "lognormal":
        dist = LogNormal(_positive(table, "median"), _positive(table, "sigma"))
    else:
        raw = table.take_any("values")
        if isinstance(raw, list) and raw and all(isinstance(v, str) for v in raw):
            values = tuple(raw)
        else:
            values = table.take_floats("values")
        weights = table.take_floats("weights", default=None, length=len(values))
        weights = weights or (1.0,) * len(values)
        if any(w < 0 for w in weights) or sum(weights) <= 0:
            raise table.error("weights", "weights must be >= 0 with a positive sum")
        total = sum(weights)
        dist = Choice(values, tuple(w / total for w in weights))
    table.done()
    _check_finite(table, dist)
    return dist


def _check_finite(table: Table, dist: Distribution) -> None:
    """Draws must be finite numbers: a spread that overflows float64 is refused here, named,
    instead of turning into inf, NaN or an OverflowError later."""
    if getattr(dist, "is_label", False):
        return
    lo, hi = dist.support()
    if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(hi - lo)) or (
            dist.kind == "lognormal" and lo == 0.0):
        key = {"normal": "std", "lognormal": "sigma"}.get(dist.kind, "hi")
        raise table.error(key, f"draws would reach [{lo:g}, {hi:g}], beyond float64's range; "
                          "the spread is too large")


def describe(dist: Distribution) -> dict:
    """A JSON-ready description: the kind and its keys, as in the definition."""
    from dataclasses import asdict

    return {"dist": dist.kind, **{k: (list(v) if isinstance(v, tuple) else v)
                                  for k, v in asdict(dist).items()}}
