"""Measurement files: schemas, validated loaders, synthetic measurements with hidden effects."""

from trunklab.datagen.measurements.elephant_backbone import load_elephant_backbone
from trunklab.datagen.measurements.human_series import load_human_series
from trunklab.datagen.measurements.human_table import load_human_table
from trunklab.datagen.measurements.synthesize import synthesize

__all__ = ["load_elephant_backbone", "load_human_series", "load_human_table", "synthesize"]
