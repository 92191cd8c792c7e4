"""Surrogate specs (one file per surrogate) and the shared network."""

from trunklab.surrogates.models.base import SurrogateSpec, build_spec, surrogate_names

__all__ = ["SurrogateSpec", "build_spec", "surrogate_names"]
