"""Error measures against their closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from trunklab.surrogates.features import Block, RunningMoments
from trunklab.surrogates.metrics import heldout_errors, region_errors


def test_a_scaled_series_has_the_scale_error_as_its_relative_l2():
    rng = np.random.default_rng(0)
    truth = rng.normal(size=(50, 30))
    block = Block("t8_displacement_mm", width=30, shared_scale=True)
    errors = heldout_errors((block,), {block.column: 1.03 * truth}, {block.column: truth})
    assert errors["t8_series_rel_l2"] == pytest.approx(0.03, rel=1e-12)


def test_scalar_relative_error_and_per_segment_mae():
    truth = {"d0_mm": np.array([10.0, 20.0]), "curvature_deg_per_m": np.array([[1.0, -2.0], [3.0, 4.0]])}
    pred = {"d0_mm": np.array([11.0, 19.0]), "curvature_deg_per_m": np.array([[1.5, -2.0], [3.0, 3.0]])}
    blocks = (Block("d0_mm"), Block("curvature_deg_per_m", width=2))
    errors = heldout_errors(blocks, pred, truth)
    assert errors["d0_rel"] == pytest.approx((0.1 + 0.05) / 2)
    assert errors["curvature_deg_per_m_mae_per_segment"] == pytest.approx([0.25, 0.5])
    assert errors["curvature_deg_per_m_rel"] == pytest.approx(np.mean([0.25, 0.5]) / 2.5)


def test_the_weakest_region_is_where_the_error_is():
    x = np.linspace(0.0, 1.0, 90)
    headline = np.where(x > 0.7, 0.5, 0.01)
    regions = region_errors((Block("stiffness_scale"),), {"stiffness_scale": x}, headline)
    assert regions["weakest"]["input"] == "stiffness_scale"
    weakest = regions["weakest"]
    assert weakest["lo"] == pytest.approx(2 / 3) and weakest["hi"] == 1.0
    assert weakest["error"] == pytest.approx(headline[x >= weakest["lo"]].mean())
    assert [b["n"] for b in regions["by_input"]["stiffness_scale"]] == [30, 30, 30]


def test_running_moments_of_a_large_offset_column_do_not_cancel():
    rng = np.random.default_rng(1)
    x = 1e6 + rng.normal(size=(1000, 1))  # a modulus in Pa, before any log
    moments = RunningMoments(1)
    for part in np.array_split(x, 7):
        moments.update(part)
    norm = moments.normaliser((Block("youngs_modulus_base_Pa"),))
    assert norm.scale[0] == pytest.approx(x.std(), rel=1e-9)
    assert norm.mean[0] == pytest.approx(x.mean(), rel=1e-14)
