"""Torch surrogates of the trunk models, trained on sweep databases.

``train_surrogate(db_dir, model_name, out_dir, ...)`` trains one of ``human-forward``,
``human-inverse``, ``elephant-forward`` or ``elephant-inverse`` and writes a checkpoint
directory; ``evaluate_surrogate(ckpt_dir, db_dir)`` returns its held-out metrics and its speed
against the physics. Torch is imported only when one of them is called.
"""

from __future__ import annotations


def train_surrogate(*args, **kwargs) -> dict:
    from trunklab.surrogates.train import train_surrogate as _train

    return _train(*args, **kwargs)


def evaluate_surrogate(*args, **kwargs) -> dict:
    from trunklab.surrogates.evaluate import evaluate_surrogate as _evaluate

    return _evaluate(*args, **kwargs)


__all__ = ["evaluate_surrogate", "train_surrogate"]
