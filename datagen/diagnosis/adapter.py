"""What the diagnosis loop needs from a model: the interface both model adapters implement.

An adapter holds validated measurements and answers, for any subset of its measurement
units (whole trials / force levels), the measured signal vector and the model's batched
prediction of it for baseline parameters ``X (B, p)`` and one candidate effect at
strengths ``theta (B,)``. Everything the loop decides is built from these two calls, so
the same compare -> screen -> refit -> held-out code serves the human and elephant models.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class DiagnosisModel(Protocol):
    model: str  # "human" | "elephant"
    base_names: tuple[str, ...]
    base_x0: np.ndarray
    base_lower: np.ndarray
    base_upper: np.ndarray
    base_step: np.ndarray
    candidates: tuple[str, ...]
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
