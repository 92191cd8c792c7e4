"""What the human diagnosis loop needs from a model fitted by least squares.

Contract: an adapter holds validated measurements and answers, for any subset of its
measurement units (whole trials / force levels), the measured signal vector and the model's
batched prediction of it for baseline parameters ``X (B, p)`` and one candidate effect at
strengths ``theta (B,)``. :mod:`trunklab.datagen.diagnosis.loop` fits, screens, refits and
predicts the held-out units from these two calls only; the human model
(:class:`~trunklab.datagen.diagnosis.human_model.HumanDiagnosisModel`) implements it.

The elephant diagnosis does not: its nuisances are a force programme per reach, refitted on
every held-out reach and fitted by forward simulation, which no fixed parameter vector ``X``
describes (:mod:`trunklab.datagen.diagnosis.elephant_loop`). What the two diagnoses share,
the decision, the ranking, the choice of the missing effect and the report, is
:mod:`trunklab.datagen.diagnosis.core`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class DiagnosisModel(Protocol):
    model: str  # "human"
    base_names: tuple[str, ...]
    base_x0: np.ndarray
    base_lower: np.ndarray
    base_upper: np.ndarray
    base_step: np.ndarray
    candidates: tuple[str, ...]  # effects.base.diagnosis_candidates(model) unless narrowed
    sigma: float  # measurement noise of one sample of the signal, SI
    unit_labels: tuple[str, ...]

    def split(self) -> tuple[list[int], list[int]]:
        """Indices of the fitting units and of the held-out units."""

    def data(self, units: list[int]) -> np.ndarray:
        """The measured signal of ``units`` concatenated, SI, shape (n,)."""

    def predict(
        self, units: list[int], base_x: np.ndarray, effect: str | None, strengths: np.ndarray
    ) -> np.ndarray:
        """Model predictions of ``data(units)``, shape (B, n)."""

    def predict_many(self, units: list[int], requests: list[tuple]) -> list[np.ndarray]:
        """``predict`` for several ``(effect, base_x, strengths)`` requests, batched if it can."""

    def localise(self, units: list[int], residual: np.ndarray) -> dict:
        """Residual summaries by unit / level / segment / time, with trends."""

    def curves(self, units: list[int], prediction: np.ndarray) -> list[dict]:
        """Per-unit measured and model curves for plots and recordings."""
