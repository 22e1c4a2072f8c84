"""A scene encoder that reads object positions: convolutions, then a spatial softmax (keypoints).

Deviation from the paper's image encoder (five stride-2 convolutions and two dense layers): that
encoder's code was constant across scenes after training (std < 1e-5 over the 100 training
images), so the decoder never learnt where the cube is. A spatial softmax (Levine et al. 2016,
"End-to-End Training of Deep Visuomotor Policies"; Finn et al. 2016, "Deep Spatial Autoencoders")
turns every feature map into the expected (u, v) of its activation: a red-cube detector in the
first layers gives the cube's image position directly, linear in the scene, which is what the
decoder needs to put the dab beside the cube in a scene it has not seen.
"""

from __future__ import annotations

import torch
from torch import nn


class SpatialSoftmax(nn.Module):
    """(B, K, H, W) feature maps -> (B, 2K) expected (u, v) in [-1, 1] of each map's softmax.

    Args:
        temperature: initial softmax temperature (learnt; lower is sharper).
    """

    def __init__(self, temperature: float = 1.0):
        super().__init__()
        self.log_temperature = nn.Parameter(torch.tensor(float(temperature)).log())

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        b, k, h, w = features.shape
        attention = (features.flatten(2) / self.log_temperature.exp()).softmax(-1).view(b, k, h, w)  # (B, K, H, W)
        u = torch.linspace(-1.0, 1.0, w, device=features.device, dtype=features.dtype)
        v = torch.linspace(-1.0, 1.0, h, device=features.device, dtype=features.dtype)
        expected_u = (attention.sum(2) * u).sum(-1)  # (B, K): marginal over rows, then E[u]
        expected_v = (attention.sum(3) * v).sum(-1)  # (B, K)
        return torch.cat([expected_u, expected_v], dim=-1)  # (B, 2K)


class KeypointImageEncoder(nn.Module):
    """128x128 RGB scene -> i through image keypoints.

    Convolutions 3->16 (5x5, stride 2), 16->32 (3x3, stride 2), 32->``keypoints`` (3x3), a spatial
    softmax over the 32x32 maps, then FC ``hidden`` and FC ``code_dim``.

    Args:
        code_dim: size of i (paper: 4).
        keypoints: feature maps turned into (u, v) keypoints.
        hidden: width of the fully connected layer.
        temperature: initial softmax temperature. At 1 the softmax over the small initial feature
            values is near uniform and the keypoints barely move with the scene: regressing the
            cube's position from the image, 500 Adam steps (batch 8) left the error at the
            positions' variance (0.044); from 0.1 or 0.02 it fell below 1e-4 within 300 steps.
        norm: a GroupNorm (4 groups) after each of the first two convolutions. Without it, regressing the
            two cups' positions alone from the pouring scenes (three epochs of the augmented training set)
            stayed at chance from 2 of 6 initialisations (no cup's u was learnt at all); with it each of 6
            left chance within three epochs (0.002-0.012).
        pool: the scene is average-pooled by this factor first (1: none).
    """

    def __init__(self, code_dim: int = 4, keypoints: int = 16, hidden: int = 64, temperature: float = 0.1, norm: bool = False,
                 pool: int = 1):
        super().__init__()
        self.pool = nn.AvgPool2d(pool) if pool > 1 else nn.Identity()
        groups = (lambda c: [nn.GroupNorm(4, c)]) if norm else (lambda c: [])
        self.convs = nn.Sequential(
            nn.Conv2d(3, 16, kernel_size=5, padding=2, stride=2), *groups(16), nn.ReLU(),
            nn.Conv2d(16, 32, kernel_size=3, padding=1, stride=2), *groups(32), nn.ReLU(),
            nn.Conv2d(32, keypoints, kernel_size=3, padding=1),
        )
        self.keypoints = SpatialSoftmax(temperature)
        self.fc = nn.Sequential(nn.Linear(2 * keypoints, hidden), nn.ReLU(), nn.Linear(hidden, code_dim))
        self.code_dim = code_dim

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) in [0, 1] -> (B, code_dim)."""
        return self.fc(self.keypoints(self.convs(self.pool(image))))
