"""The recognition network q(c | x, i): image encoder, trajectory encoder, and the MLP over both.

Sizes follow the paper's appendix table "Network architectures".
"""

from __future__ import annotations

import torch
from torch import nn


class ImageEncoder(nn.Module):
    """128x128 RGB scene -> i, a small image code.

    Five 3x3 convolutions (padding 1) with 32, 32, 64, 64, 64 channels, then FC 256 and FC ``code_dim``.
    The table gives no strides: each convolution has stride 2, halving 128 down to 4.

    Args:
        code_dim: size of i (paper: 4).
        channels: output channels of the five convolutions.
        hidden: width of the fully connected layer.
        image_size: side of the square input image.

    The convolutions run in channels-last memory format (weights and input): the same values, and on
    this project's 2-core CPU a training step is faster (``weaklfd bench speedups``). Set
    ``memory_format`` to ``torch.contiguous_format`` (and move the weights) for the reference layout.
    """

    memory_format = torch.channels_last

    def __init__(
        self,
        code_dim: int = 4,
        channels: tuple[int, ...] = (32, 32, 64, 64, 64),
        hidden: int = 256,
        image_size: int = 128,
    ):
        super().__init__()
        layers, c_in = [], 3
        for c_out in channels:
            layers += [nn.Conv2d(c_in, c_out, kernel_size=3, padding=1, stride=2), nn.ReLU()]
            c_in = c_out
        self.convs = nn.Sequential(*layers).to(memory_format=self.memory_format)
        side = image_size // 2 ** len(channels)
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(c_in * side * side, hidden), nn.ReLU(), nn.Linear(hidden, code_dim))
        self.code_dim = code_dim

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) in [0, 1] -> (B, code_dim)."""
        return self.fc(self.convs(image.contiguous(memory_format=self.memory_format)))


class TrajectoryEncoder(nn.Module):
    """(B, T, C) normalised trajectory -> tau.

    1D convolutions with kernels 7, 5, 3 (padding 3, 2, 1, so T is kept) and 20 channels, then FC
    256 and FC ``code_dim``.

    Args:
        in_channels: trajectory channels (7 positions + 7 efforts).
        steps: trajectory length T.
        code_dim: size of tau (paper: 32).
        channels: channels of each convolution.
        hidden: width of the fully connected layer.
    """

    def __init__(self, in_channels: int = 14, steps: int = 240, code_dim: int = 32, channels: int = 20, hidden: int = 256):
        super().__init__()
        self.convs = nn.Sequential(
            nn.Conv1d(in_channels, channels, kernel_size=7, padding=3),
            nn.ReLU(),
            nn.Conv1d(channels, channels, kernel_size=5, padding=2),
            nn.ReLU(),
            nn.Conv1d(channels, channels, kernel_size=3, padding=1),
            nn.ReLU(),
        )
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(channels * steps, hidden), nn.ReLU(), nn.Linear(hidden, code_dim))
        self.code_dim = code_dim

    def forward(self, trajectory: torch.Tensor) -> torch.Tensor:
        """(B, T, C) -> (B, code_dim)."""
        return self.fc(self.convs(trajectory.transpose(1, 2)))  # convolve over time: (B, C, T)


class PosteriorMLP(nn.Module):
    """[i; tau] -> the parameters of q(c | x, i): mean and log-variance, each (B, Z).

    Args:
        in_dim: size of [i; tau] (paper: 4 + 32 = 36).
        latent_dim: |c| (paper: 8).
        hidden: widths of the hidden layers (paper: 32, 32).
    """

    def __init__(self, in_dim: int = 36, latent_dim: int = 8, hidden: tuple[int, ...] = (32, 32)):
        super().__init__()
        layers, d = [], in_dim
        for h in hidden:
            layers += [nn.Linear(d, h), nn.ReLU()]
            d = h
        layers.append(nn.Linear(d, 2 * latent_dim))
        self.net = nn.Sequential(*layers)
        self.latent_dim = latent_dim

    def forward(self, code: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, in_dim) -> mean (B, Z), log-variance (B, Z)."""
        mean, logvar = self.net(code).chunk(2, dim=-1)
        return mean, logvar
