"""Shared fixtures of the diagnosis tests: a short but realistic human protocol.

Tests use 1 s records at 500 Hz and three force levels (60/100/140 N; 100 N held out):
still a push of 0.45 s with overshoot and ringing and a free decay after the release, at a
common acquisition rate for trunk perturbation studies (the trunk's modes of interest lie
below 20 Hz), but an eighth of the samples of the bench's 2 s at 2 kHz. The true
parameters are of the order of those calibrated for subject P1 to Table 2.
"""

from __future__ import annotations

import pytest

from trunklab.datagen.human import TrunkParameters
from trunklab.datagen.measurements.synth_human import HumanProtocol

TEST_PROTOCOL = HumanProtocol(force_levels_N=(60.0, 100.0, 140.0), duration_s=1.0,
                              sample_rate_hz=500.0, onset_s=0.05, rise_s=0.03, release_s=0.5)
TRUE_PARAMETERS = TrunkParameters(stiffness_scale=1.8, mass_scale=0.35, damping_ratio=0.24)


@pytest.fixture
def synth_human(tmp_path):
    from trunklab.datagen.measurements.synthesize import synthesize

    def make(hidden: str, noise: str = "1", seed: int = 0, name: str = "m.parquet"):
        return synthesize("human", hidden, noise, seed, tmp_path / name,
                          protocol=TEST_PROTOCOL, params=TRUE_PARAMETERS)

    return make
