"""A scene encoder that reads object positions: convolutions, then a spatial softmax (keypoints).

Deviation from the paper's image encoder (five stride-2 convolutions and two dense layers): that
encoder's code was constant across scenes after training (std < 1e-5 over the 100 training images,
issue 8), so the decoder never learnt where the cube is. A spatial softmax (Levine et al. 2016,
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

    def log_attention(self, features: torch.Tensor) -> torch.Tensor:
        """(B, K, H, W) -> (B, K, H * W) log of each map's softmax over its cells."""
        return (features.flatten(2) / self.log_temperature.exp()).log_softmax(-1)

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
    """

    def __init__(self, code_dim: int = 4, keypoints: int = 16, hidden: int = 64, temperature: float = 0.1):
        super().__init__()
        self.convs = nn.Sequential(
            nn.Conv2d(3, 16, kernel_size=5, padding=2, stride=2), nn.ReLU(),
            nn.Conv2d(16, 32, kernel_size=3, padding=1, stride=2), nn.ReLU(),
            nn.Conv2d(32, keypoints, kernel_size=3, padding=1),
        )
        self.keypoints = SpatialSoftmax(temperature)
        self.fc = nn.Sequential(nn.Linear(2 * keypoints, hidden), nn.ReLU(), nn.Linear(hidden, code_dim))
        self.code_dim = code_dim

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) in [0, 1] -> (B, code_dim)."""
        return self.fc(self.keypoints(self.convs(image)))

    def forward_with_attention(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, 3, H, W) -> the code (B, code_dim), as :meth:`forward`, and every map's log-softmax
        (B, keypoints, h, w) over its cells (32 x 32 for 128 x 128 images)."""
        features = self.convs(image)
        b, k, h, w = features.shape
        return self.fc(self.keypoints(features)), self.keypoints.log_attention(features).view(b, k, h, w)


def keypoint_loss(log_attention: torch.Tensor, landmarks: torch.Tensor, sigma_cells: float = 1.5) -> torch.Tensor:
    """Cross-entropy of keypoint map o's attention (the first O of (B, K, h, w) log-softmax maps)
    against a Gaussian of ``sigma_cells`` cells around object o's segmented position ((B, O, 2) (u, v)
    in [-1, 1], NaN where not found), averaged over the objects found (0 if none).

    Unlike the error of the expected position, which moves an attention that sits elsewhere only
    through the few cells it covers, this term raises the map's value at the object's cell from the
    first step."""
    b, k, h, w = log_attention.shape
    objects = landmarks.shape[1]
    if objects > k:
        raise ValueError(f"{objects} objects need at least as many keypoint maps, got {k}")
    u = torch.linspace(-1.0, 1.0, w, device=landmarks.device, dtype=log_attention.dtype)
    v = torch.linspace(-1.0, 1.0, h, device=landmarks.device, dtype=log_attention.dtype)
    found = torch.isfinite(landmarks).all(-1)  # (B, O)
    target = torch.nan_to_num(landmarks).to(log_attention.dtype)
    cell_u, cell_v = 2.0 / (w - 1), 2.0 / (h - 1)
    d2 = ((u[None, None, None, :] - target[..., 0, None, None]) / cell_u) ** 2 + ((v[None, None, :, None] - target[..., 1, None, None]) / cell_v) ** 2
    weights = torch.softmax(-(d2 / (2 * sigma_cells**2)).flatten(2), dim=-1)  # (B, O, h * w)
    ce = -(weights * log_attention[:, :objects].flatten(2)).sum(-1)  # (B, O)
    return (ce * found).sum() / found.sum().clamp(min=1)
