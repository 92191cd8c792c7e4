"""Diagnosis: compare a model with measurements, localise the misfit, find the missing effect."""

from datagen.diagnosis.run import diagnose

__all__ = ["diagnose"]
