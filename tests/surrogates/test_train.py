"""Training: deterministic, weights-only checkpoints, and better than a mean predictor."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from trunklab.datagen.errors import InputError
from trunklab.surrogates import train_surrogate
from trunklab.surrogates.checkpoint import load_surrogate
from trunklab.surrogates.data import SampleSplit, load_split
from trunklab.surrogates.database import open_database
from trunklab.surrogates.metrics import heldout_errors
from trunklab.surrogates.train import TrainConfig


def _weights(ckpt):
    return torch.load(ckpt / "weights.pt", weights_only=True)["state_dict"]


def test_same_seed_same_weights_other_seed_other_weights(elephant_db, tmp_path):
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        train_surrogate(elephant_db, "elephant-inverse", tmp_path / name, epochs=5, seed=seed, progress=False)
    a, b, c = (_weights(tmp_path / n) for n in "abc")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_checkpoint_carries_its_contract_and_round_trips(human_forward_ckpt, human_db):
    config = json.loads((human_forward_ckpt / "config.json").read_text())
    assert config["database"]["schema_version"] == "2"
    assert config["database"]["content_sha256"] == "human-fixture-240"
    assert config["spec"]["name"] == "human-forward"
    metrics = json.loads((human_forward_ckpt / "metrics.json").read_text())
    assert metrics["best_epoch"] >= 1 and len(metrics["history"]["val_loss"]) == metrics["epochs_run"]
    tensors = torch.load(human_forward_ckpt / "weights.pt", weights_only=True)
    assert {"input_mean", "input_scale", "output_mean", "output_scale"} <= set(tensors)

    surrogate = load_surrogate(human_forward_ckpt)
    db = open_database(human_db)
    _, _, raw = load_split(db, surrogate.spec, "test", SampleSplit(**surrogate.config["split"]))
    again = heldout_errors(surrogate.spec.outputs, surrogate.predict(raw), raw)
    assert again["t8_series_rel_l2"] == pytest.approx(metrics["heldout"]["t8_series_rel_l2"], rel=1e-6)


def test_a_checkpoint_that_needs_pickle_is_refused(human_forward_ckpt, tmp_path):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(human_forward_ckpt, bad)
    torch.save({"state_dict": {}, "payload": InputError("arbitrary object")}, bad / "weights.pt")
    with pytest.raises(InputError, match="cannot be read safely"):
        load_surrogate(bad)


def _mean_predictor_errors(surrogate, db_dir):
    """Predict the training split's mean physical output for every held-out row."""
    db = open_database(db_dir)
    spec, split = surrogate.spec, SampleSplit(**surrogate.config["split"])
    _, _, train = load_split(db, spec, "train", split)
    _, _, test = load_split(db, spec, "test", split)
    n = len(test["_group"])
    guess = {b.column: np.repeat(np.mean(train[b.column], axis=0, keepdims=True), n, axis=0)
             for b in spec.outputs}
    return heldout_errors(spec.outputs, guess, test)


def test_human_forward_beats_the_mean_predictor(human_forward_ckpt, human_db):
    surrogate = load_surrogate(human_forward_ckpt)
    learned = json.loads((human_forward_ckpt / "metrics.json").read_text())["heldout"]
    baseline = _mean_predictor_errors(surrogate, human_db)
    for key in ("t8_series_rel_l2", "d0_rel", "wn_rel"):
        assert learned[key] < 0.3 * baseline[key], key


def test_elephant_forward_beats_the_mean_predictor_when_streamed(elephant_db, tmp_path):
    # cache_limit_bytes=0: every epoch streams the shards through the shuffle buffer
    metrics = train_surrogate(elephant_db, "elephant-forward", tmp_path / "ef", epochs=60,
                              progress=False, config=TrainConfig(cache_limit_bytes=0))
    assert metrics["cached_in_memory"] is False
    baseline = _mean_predictor_errors(load_surrogate(tmp_path / "ef"), elephant_db)
    for key in ("curvature_signed_deg_per_m_rel", "segment_length_m_rel"):
        assert metrics["heldout"][key] < 0.5 * baseline[key], key


def test_human_inverse_recovers_parameters_better_than_the_mean(human_db, tmp_path):
    metrics = train_surrogate(human_db, "human-inverse", tmp_path / "hi", epochs=150, progress=False)
    baseline = _mean_predictor_errors(load_surrogate(tmp_path / "hi"), human_db)
    for key in ("stiffness_scale_rel", "mass_scale_rel", "damping_ratio_rel"):
        assert metrics["heldout"][key] < 0.5 * baseline[key], key


def test_early_stopping_stops_and_keeps_the_best_epoch(elephant_db, tmp_path):
    cfg = TrainConfig(patience=3, learning_rate=5e-2)  # a rate that overshoots: val stalls
    metrics = train_surrogate(elephant_db, "elephant-inverse", tmp_path / "es", epochs=200,
                              progress=False, config=cfg)
    assert metrics["epochs_run"] < 200
    assert metrics["epochs_run"] - metrics["best_epoch"] == 3
    assert metrics["best_val_loss"] == min(metrics["history"]["val_loss"])


def test_on_epoch_receives_the_loss_curves(elephant_db, tmp_path):
    seen = []
    train_surrogate(elephant_db, "elephant-inverse", tmp_path / "cb", epochs=4, progress=False,
                    on_epoch=lambda e, tr, va: seen.append((e, tr, va)))
    assert [e for e, _, _ in seen] == [1, 2, 3, 4]
    assert all(np.isfinite(tr) and np.isfinite(va) for _, tr, va in seen)
