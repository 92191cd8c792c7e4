"""The low-rank output basis: exact on a family of known rank, orthonormal, and a loss in
reduced coordinates that differs from the full one by a constant only."""

import json

import numpy as np
import pytest
import torch

from trunklab.surrogates.basis import _principal_components, reduced_weights
from trunklab.surrogates.checkpoint import load_surrogate


def test_a_family_of_rank_three_needs_three_components():
    t = np.linspace(0.0, 2.0, 400)
    rng = np.random.default_rng(0)
    shapes = np.stack([1 - np.exp(-3 * t), np.exp(-t) * np.sin(9 * t), t**2])
    x = rng.uniform(0.5, 2.0, (300, 3)) @ shapes
    mean, scale = x.mean(axis=0), x.std()
    vt, rank, residual = _principal_components((x - mean) / scale, x, np.full(400, scale), 10, 1e-6)
    assert rank == 3 and residual < 1e-6
    np.testing.assert_allclose(vt[:3] @ vt[:3].T, np.eye(3), atol=1e-12)


def test_reduced_loss_is_the_full_loss_less_a_constant():
    rng = np.random.default_rng(1)
    width, k = 50, 6
    q, _ = np.linalg.qr(rng.normal(size=(width, k)))
    basis = np.zeros((k + 2, width + 2))  # a series block of 50 columns and two scalars
    basis[:k, :width] = q.T
    basis[k, width], basis[k + 1, width + 1] = 1.0, 1.0
    weights = np.r_[np.full(width, 2.0 / width), 0.7, 0.3]
    y = rng.normal(size=(20, width + 2))
    wr = reduced_weights(basis, weights)

    def full(r):
        return np.sum((y - r @ basis) ** 2 * weights)

    def reduced(r):
        return np.sum((y @ basis.T - r) ** 2 * wr)

    r1, r2 = rng.normal(size=(20, k + 2)), rng.normal(size=(20, k + 2))
    assert full(r1) - reduced(r1) == pytest.approx(full(r2) - reduced(r2), rel=1e-10)


def test_human_forward_checkpoint_predicts_series_through_its_basis(human_forward_ckpt):
    metrics = json.loads((human_forward_ckpt / "metrics.json").read_text())
    report = metrics["output_basis"]["t8_displacement_mm"]
    surrogate = load_surrogate(human_forward_ckpt)
    assert 1 <= report["rank"] <= surrogate.spec.series_rank
    assert report["train_projection_rel_l2"] <= surrogate.spec.series_tolerance
    w = surrogate.output_basis
    np.testing.assert_allclose(w @ w.T, np.eye(len(w)), atol=1e-10)
    assert len(w) == report["rank"] + surrogate.spec.n_outputs - report["width"]
    tensors = torch.load(human_forward_ckpt / "weights.pt", weights_only=True)
    assert tensors["state_dict"]["head.weight"].shape[0] == len(w)


def test_folded_prediction_matches_the_plain_decoding(human_forward_ckpt, human_db):
    from trunklab.surrogates.data import SampleSplit, load_split
    from trunklab.surrogates.database import open_database
    from trunklab.surrogates.features import decode_blocks, encode_blocks

    surrogate = load_surrogate(human_forward_ckpt)
    split = SampleSplit(**surrogate.config["split"])
    _, _, rows = load_split(open_database(human_db), surrogate.spec, "test", split)
    fast = surrogate.predict(rows)
    plain = decode_blocks(surrogate.spec.outputs,
                          surrogate.predict_features(encode_blocks(surrogate.spec.inputs, rows)), rows)
    for name, value in plain.items():
        scale = np.abs(value).max()
        np.testing.assert_allclose(fast[name], value, atol=1e-5 * scale, err_msg=name)
