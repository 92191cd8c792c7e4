"""trunklab physics core: human-trunk beam FE and elephant-trunk rod models.

Nothing in ``trunklab.datagen`` (outside ``trunklab.datagen.viz`` and the CLI) imports torch
or rerun. The package version is ``trunklab.__version__``, read from the installed metadata.
"""
