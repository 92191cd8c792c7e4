"""Diagnosis: compare a model with measurements, localise the misfit, find the missing effect."""

from trunklab.datagen.diagnosis.run import diagnose

__all__ = ["diagnose"]
