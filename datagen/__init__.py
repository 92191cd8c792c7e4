"""trunklab physics core: human-trunk beam FE and elephant-trunk rod models.

Nothing in ``datagen`` (outside ``datagen.viz`` and the CLI) imports torch or rerun.
"""

__version__ = "0.1.0"
