"""Rerun recordings of trunklab's models, sweeps, surrogates and diagnoses (a leaf package).

Nothing in the physics imports this package. Every function takes plain numpy arrays and an
open ``rerun.RecordingStream`` (see ``recording.open_recording``); ``readback.read_rrd``
reads a written file back. Importing this package imports rerun.
"""

from trunklab.datagen.viz.diagnosis import log_diagnosis
from trunklab.datagen.viz.readback import read_rrd, scalar_values, summarize_rrd
from trunklab.datagen.viz.recording import close_recording, open_recording, viewer_unavailable_reason

__all__ = [
    "close_recording",
    "log_diagnosis",
    "open_recording",
    "read_rrd",
    "scalar_values",
    "summarize_rrd",
    "viewer_unavailable_reason",
]
