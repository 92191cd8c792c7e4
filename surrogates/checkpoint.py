"""Checkpoints: a directory that holds everything needed to use a trained surrogate.

Layout of ``CKPT_DIR``:

- ``config.json``: the surrogate spec (columns, transforms, network size), the training
  settings, the database's model, schema version and content hash, and the format version;
- ``weights.pt``: a plain dict of tensors (network state, the normalisation statistics and
  the output basis of :mod:`trunklab.surrogates.basis`),
  written by ``torch.save`` and read back only with ``torch.load(weights_only=True)`` so a
  checkpoint can never run code;
- ``metrics.json``: the loss curves, the early-stopping epoch and the held-out metrics of
  training (evaluation never writes into a checkpoint; it is an input).

:func:`save_checkpoint` writes the three files into a hidden sibling folder and renames it
into place. :func:`load_surrogate` refuses, with one :class:`InputError`, a checkpoint whose
format or database schema version this package does not read, and any malformed one:
config.json not UTF-8 or not a JSON object, a missing spec or tensor, tensors whose shapes do
not fit the spec, NaN or infinite weights, a truncated weights.pt.
"""

from __future__ import annotations

import json
import os
import shutil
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
    """Write the checkpoint into a hidden sibling folder and rename it into place whole: a
    failed or killed write leaves the previous checkpoint at ``out_dir`` as it was."""
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = out_dir.with_name(f".{out_dir.name}.{os.getpid()}.tmp")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        _write_checkpoint(staging, surrogate, metrics)
        _swap_into_place(staging, out_dir)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _swap_into_place(staging: Path, out_dir: Path) -> None:
    if not out_dir.exists():
        os.replace(staging, out_dir)
        return
    previous = out_dir.with_name(f".{out_dir.name}.{os.getpid()}.old")
    os.replace(out_dir, previous)
    try:
        os.replace(staging, out_dir)
    except OSError:
        os.replace(previous, out_dir)  # put the old checkpoint back
        raise
    shutil.rmtree(previous, ignore_errors=True)


def _write_checkpoint(out_dir: Path, surrogate: Surrogate, metrics: dict) -> None:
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
    """Read a checkpoint; it is an input, so nothing in it is written or trusted: every
    malformation (encoding, structure, tensor shapes, non-finite weights, truncation) is one
    :class:`InputError` naming the file and what is wrong."""
    root = Path(ckpt_dir)
    config_path, weights_path = root / "config.json", root / "weights.pt"
    if not config_path.is_file() or not weights_path.is_file():
        raise InputError(f"--ckpt {ckpt_dir}: not a checkpoint (config.json or weights.pt missing)")
    config = _read_config(config_path, ckpt_dir)
    spec = _spec_of(config, ckpt_dir)
    try:
        tensors = torch.load(weights_path, map_location="cpu", weights_only=True)
    except Exception as exc:  # unpickling refused or a corrupt file: both are bad input
        raise InputError(f"--ckpt {ckpt_dir}: weights.pt cannot be read safely ({exc.__class__.__name__})") from None
    tensors = _checked_tensors(tensors, spec, ckpt_dir)
    basis = tensors["output_basis"].numpy()
    net = SurrogateNet(spec.n_inputs, basis.shape[0], spec.hidden)
    try:
        net.load_state_dict(tensors["state_dict"])
    except (RuntimeError, KeyError, TypeError) as exc:
        first = str(exc).strip().splitlines()
        detail = first[1].strip() if len(first) > 1 else (first[0] if first else "")
        raise InputError(f"--ckpt {ckpt_dir}: weights.pt does not fit the network of config.json "
                         f"({detail[:160]})") from None
    net.to(device).eval()
    return Surrogate(
        spec=spec,
        net=net,
        input_norm=Normaliser(tensors["input_mean"].numpy(), tensors["input_scale"].numpy()),
        output_norm=Normaliser(tensors["output_mean"].numpy(), tensors["output_scale"].numpy()),
        config=config,
        output_basis=basis,
    )


def _read_config(config_path: Path, ckpt_dir) -> dict:
    try:
        config = json.loads(config_path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"--ckpt {ckpt_dir}: config.json is not UTF-8 text") from None
    except (json.JSONDecodeError, RecursionError):
        raise InputError(f"--ckpt {ckpt_dir}: config.json is not valid JSON") from None
    except OSError as exc:
        raise InputError(f"--ckpt {ckpt_dir}: cannot read config.json ({exc.strerror})") from None
    if not isinstance(config, dict):
        raise InputError(f"--ckpt {ckpt_dir}: config.json holds a JSON {type(config).__name__}, "
                         "not an object")
    if config.get("format") != CHECKPOINT_FORMAT:
        raise InputError(
            f"--ckpt {ckpt_dir}: checkpoint format {config.get('format')!r} is not "
            f"{CHECKPOINT_FORMAT}"
        )
    database = config.get("database")
    version = database.get("schema_version") if isinstance(database, dict) else None
    if version not in SUPPORTED_SCHEMA_VERSIONS:
        raise InputError(
            f"--ckpt {ckpt_dir}: trained on database schema_version {version!r}; this "
            f"version reads {', '.join(SUPPORTED_SCHEMA_VERSIONS)}"
        )
    for key, kind in (("split", dict), ("spec", dict)):
        if not isinstance(config.get(key), kind):
            raise InputError(f"--ckpt {ckpt_dir}: config.json has no {key!r} object")
    if not isinstance(database.get("content_sha256"), str):
        raise InputError(f"--ckpt {ckpt_dir}: config.json database.content_sha256 is missing")
    return config


#: Bounds on a network read from a config: a checkpoint must not make us allocate terabytes.
MAX_LAYERS, MAX_WIDTH = 64, 16384


def _spec_of(config: dict, ckpt_dir) -> SurrogateSpec:
    try:
        spec = SurrogateSpec.from_config(config["spec"])
        widths = [int(b.width) for b in (*spec.inputs, *spec.outputs)]
        hidden = [int(h) for h in spec.hidden]
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"--ckpt {ckpt_dir}: config.json spec is malformed "
                         f"({exc.__class__.__name__}: {str(exc)[:120]})") from None
    if not spec.inputs or not spec.outputs or not hidden or len(hidden) > MAX_LAYERS or any(
            not 1 <= w <= MAX_WIDTH for w in hidden) or any(not 1 <= w <= 10**7 for w in widths):
        raise InputError(f"--ckpt {ckpt_dir}: config.json spec has empty or out-of-range "
                         f"blocks or layers (hidden {hidden[:4]}, at most {MAX_LAYERS} layers of "
                         f"{MAX_WIDTH})")
    return spec


def _checked_tensors(tensors, spec: SurrogateSpec, ckpt_dir) -> dict:
    where = f"--ckpt {ckpt_dir}: weights.pt"
    if not isinstance(tensors, dict):
        raise InputError(f"{where} holds a {type(tensors).__name__}, not a dict of tensors")
    names = ("state_dict", "input_mean", "input_scale", "output_mean", "output_scale", "output_basis")
    missing = [n for n in names if n not in tensors]
    if missing:
        raise InputError(f"{where} has no {missing[0]}")
    state = tensors["state_dict"]
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(f"{where}: state_dict is not a dict of tensors")
    arrays = {n: tensors[n] for n in names[1:]}
    if not all(isinstance(v, torch.Tensor) for v in arrays.values()):
        raise InputError(f"{where}: the normalisation statistics and output_basis must be tensors")
    basis = arrays["output_basis"]
    shapes = {"input_mean": (spec.n_inputs,), "input_scale": (spec.n_inputs,),
              "output_mean": (spec.n_outputs,), "output_scale": (spec.n_outputs,)}
    for name, shape in shapes.items():
        if tuple(arrays[name].shape) != shape:
            raise InputError(f"{where}: {name} has shape {tuple(arrays[name].shape)}, the spec "
                             f"needs {shape}")
    if basis.ndim != 2 or basis.shape[1] != spec.n_outputs or not 1 <= basis.shape[0] <= spec.n_outputs:
        raise InputError(f"{where}: output_basis has shape {tuple(basis.shape)}, the spec needs "
                         f"(k, {spec.n_outputs}) with 1 <= k <= {spec.n_outputs}")
    for name, value in (*arrays.items(), *((f"state_dict.{k}", v) for k, v in state.items())):
        if value.is_floating_point() and not bool(torch.isfinite(value).all()):
            raise InputError(f"{where}: {name} holds NaN or infinite values")
    if bool((arrays["input_scale"] == 0).any()) or bool((arrays["output_scale"] == 0).any()):
        raise InputError(f"{where}: a normalisation scale is zero")
    return tensors
