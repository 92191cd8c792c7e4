"""Checkpoints: a directory that holds everything needed to use a trained surrogate.

Layout of ``CKPT_DIR``:

- ``config.json``: the surrogate spec (columns, transforms, network size), the training
  settings, the database's model, schema version and content hash, and the format version;
- ``weights.pt``: a plain dict of tensors (network state, the normalisation statistics and
  the output basis of :mod:`trunklab.surrogates.basis`),
  written by ``torch.save`` and read back only with ``torch.load(weights_only=True)`` so a
  checkpoint can never run code;
- ``metrics.json``: the loss curves, the early-stopping epoch and the held-out metrics.

:func:`load_surrogate` refuses a checkpoint whose format or database schema version this
package does not read, with an :class:`InputError`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from trunklab.datagen.errors import InputError
from trunklab.surrogates.database import SUPPORTED_SCHEMA_VERSIONS
from trunklab.surrogates.features import Columns, Normaliser, encode_blocks
from trunklab.surrogates.models.base import SurrogateSpec
from trunklab.surrogates.models.network import SurrogateNet

CHECKPOINT_FORMAT = 2  # 2: the network predicts reduced outputs through ``output_basis``


@dataclass
class Surrogate:
    """A trained network with the spec, statistics and output basis that give its numbers a
    meaning. Prediction runs under ``torch.inference_mode``: the float32 network, then the
    expansion of its reduced outputs (:class:`trunklab.surrogates.basis.Expansion`)."""

    spec: SurrogateSpec
    net: SurrogateNet
    input_norm: Normaliser
    output_norm: Normaliser
    config: dict
    output_basis: np.ndarray  # (n_reduced, n_outputs), orthonormal rows

    def __post_init__(self):
        self._expansion = None

    def _reduced(self, x: np.ndarray):
        device = next(self.net.parameters()).device
        z = torch.as_tensor(self.input_norm.apply(x), dtype=torch.float32, device=device)
        return self.net(z)

    def predict_features(self, x: np.ndarray) -> np.ndarray:
        """Encoded inputs → encoded outputs (both un-normalised), float64: the plain path
        (expand, un-normalise, then :func:`~trunklab.surrogates.features.decode_blocks`) that
        :meth:`predict` folds into fewer, faster steps."""
        with torch.inference_mode():
            reduced = self._reduced(x).double().cpu().numpy()
        return self.output_norm.undo(reduced @ self.output_basis)

    def predict(self, columns: Columns) -> Columns:
        """Physical input columns → physical output columns (SI, the database's units).

        A series in a basis comes back as float32 (as the databases store series), made by
        one matmul (:class:`trunklab.surrogates.basis.Expansion`); other outputs as float64."""
        from trunklab.surrogates.basis import Expansion

        x = encode_blocks(self.spec.inputs, columns)
        device = next(self.net.parameters()).device
        if self._expansion is None or self._expansion[0] != device:
            self._expansion = (device, Expansion(self.output_basis, self.output_norm,
                                                 self.spec.outputs, device))
        with torch.inference_mode():
            return self._expansion[1].decode(self._reduced(x), columns)


def save_checkpoint(out_dir: Path, surrogate: Surrogate, metrics: dict) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu() for k, v in surrogate.net.state_dict().items()}
    tensors = {
        "state_dict": state,
        "input_mean": torch.from_numpy(surrogate.input_norm.mean),
        "input_scale": torch.from_numpy(surrogate.input_norm.scale),
        "output_mean": torch.from_numpy(surrogate.output_norm.mean),
        "output_scale": torch.from_numpy(surrogate.output_norm.scale),
        "output_basis": torch.from_numpy(np.ascontiguousarray(surrogate.output_basis)),
    }
    _atomic(out_dir / "weights.pt", lambda p: torch.save(tensors, p))
    config = {**surrogate.config, "format": CHECKPOINT_FORMAT, "spec": surrogate.spec.to_config()}
    _atomic(out_dir / "config.json", lambda p: Path(p).write_text(json.dumps(config, indent=2)))
    write_metrics(out_dir, metrics)


def write_metrics(out_dir: Path, metrics: dict) -> None:
    _atomic(out_dir / "metrics.json", lambda p: Path(p).write_text(json.dumps(metrics, indent=2)))


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def load_surrogate(ckpt_dir: str | Path, device: str = "cpu") -> Surrogate:
    root = Path(ckpt_dir)
    config_path, weights_path = root / "config.json", root / "weights.pt"
    if not config_path.is_file() or not weights_path.is_file():
        raise InputError(f"--ckpt {ckpt_dir}: not a checkpoint (config.json or weights.pt missing)")
    try:
        config = json.loads(config_path.read_text())
    except json.JSONDecodeError:
        raise InputError(f"--ckpt {ckpt_dir}: config.json is not valid JSON") from None
    if config.get("format") != CHECKPOINT_FORMAT:
        raise InputError(
            f"--ckpt {ckpt_dir}: checkpoint format {config.get('format')!r} is not "
            f"{CHECKPOINT_FORMAT}"
        )
    version = config.get("database", {}).get("schema_version")
    if version not in SUPPORTED_SCHEMA_VERSIONS:
        raise InputError(
            f"--ckpt {ckpt_dir}: trained on database schema_version {version!r}; this "
            f"version reads {', '.join(SUPPORTED_SCHEMA_VERSIONS)}"
        )
    spec = SurrogateSpec.from_config(config["spec"])
    try:
        tensors = torch.load(weights_path, map_location="cpu", weights_only=True)
    except Exception as exc:  # unpickling refused or a corrupt file: both are bad input
        raise InputError(f"--ckpt {ckpt_dir}: weights.pt cannot be read safely ({exc.__class__.__name__})") from None
    if not isinstance(tensors, dict) or "output_basis" not in tensors:
        raise InputError(f"--ckpt {ckpt_dir}: weights.pt has no output_basis")
    basis = tensors["output_basis"].numpy()
    net = SurrogateNet(spec.n_inputs, basis.shape[0], spec.hidden)
    net.load_state_dict(tensors["state_dict"])
    net.to(device).eval()
    return Surrogate(
        spec=spec,
        net=net,
        input_norm=Normaliser(tensors["input_mean"].numpy(), tensors["input_scale"].numpy()),
        output_norm=Normaliser(tensors["output_mean"].numpy(), tensors["output_scale"].numpy()),
        config=config,
        output_basis=basis,
    )
