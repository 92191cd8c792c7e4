"""The network every surrogate uses: a residual multilayer perceptron on normalised features.

Inputs and outputs are normalised by the training split's statistics (saved with the model),
so the network sees order-one numbers. Residual blocks with SiLU keep a deep net trainable in a
few hundred epochs on CPU; the last layer is linear so series outputs live in a learned basis.
"""

from __future__ import annotations

import torch
from torch import nn


class ResidualBlock(nn.Module):
    def __init__(self, width: int):
        super().__init__()
        self.linear = nn.Linear(width, width)
        self.activation = nn.SiLU()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.activation(self.linear(x))


class SurrogateNet(nn.Module):
    """(batch, n_inputs) → (batch, n_outputs), all normalised."""

    def __init__(self, n_inputs: int, n_outputs: int, hidden: tuple[int, ...]):
        super().__init__()
        width = hidden[0]
        layers: list[nn.Module] = [nn.Linear(n_inputs, width), nn.SiLU()]
        for w in hidden[1:]:
            if w != width:
                layers += [nn.Linear(width, w), nn.SiLU()]
                width = w
            else:
                layers.append(ResidualBlock(width))
        self.body = nn.Sequential(*layers)
        self.head = nn.Linear(width, n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.body(x))
