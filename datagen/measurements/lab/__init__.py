"""Lab measurement files (C3D, TRC, MATLAB, a lab's CSV) mapped onto our schemas by a TOML map.

Readers return what a file holds in its own labels and units (:mod:`.recording`); the map
(:mod:`.mapping`) says what the channels mean; :mod:`.human` and :mod:`.elephant` turn them
into our human time series or elephant backbone, and :mod:`.convert` checks the result with
the same loaders as our own files. docs/measurements.md walks through it.
"""

from trunklab.datagen.measurements.lab.convert import Converted, convert_lab_file, write_converted
from trunklab.datagen.measurements.lab.mapping import LabMap, load_mapping
from trunklab.datagen.measurements.lab.readers import read_lab_file

__all__ = ["Converted", "LabMap", "convert_lab_file", "load_mapping", "read_lab_file", "write_converted"]
