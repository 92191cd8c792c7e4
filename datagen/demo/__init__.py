"""``trunklab demo``: the whole kit end to end (sweeps, surrogates, validation, diagnosis).

``run_demo`` lives in :mod:`trunklab.datagen.demo.pipeline`; each step is one module. Importing this
package is cheap: the heavy libraries load inside the steps.
"""

from trunklab.datagen.demo.pipeline import run_demo

__all__ = ["run_demo"]
