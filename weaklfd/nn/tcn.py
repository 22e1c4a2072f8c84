"""The decoder p(x | c, i): a temporal convolutional network over the tiled [c; i; t] sequence.

Temporal blocks as in Bai, Kolter & Koltun (2018): two dilated causal convolutions with weight
normalisation, ReLU and dropout, and a residual connection (1x1 convolution where widths differ).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn.utils.parametrizations import weight_norm


class TemporalBlock(nn.Module):
    """One residual block of two dilated causal convolutions.

    Args:
        in_channels: input channels.
        out_channels: output channels.
        kernel_size: convolution kernel (paper: 5).
        dilation: dilation of both convolutions.
        dropout: dropout after each convolution.
        final_activation: ReLU after the residual sum (Bai et al.); off for the output block, whose
            values are the normalised trajectory in [-1, 1] and must be able to go negative.
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        kernel_size: int = 5,
        dilation: int = 1,
        dropout: float = 0.0,
        final_activation: bool = True,
    ):
        super().__init__()
        self.pad = (kernel_size - 1) * dilation  # left padding keeps the convolution causal
        self.conv1 = weight_norm(nn.Conv1d(in_channels, out_channels, kernel_size, dilation=dilation))
        self.conv2 = weight_norm(nn.Conv1d(out_channels, out_channels, kernel_size, dilation=dilation))
        self.dropout = nn.Dropout(dropout)
        self.residual = nn.Conv1d(in_channels, out_channels, 1) if in_channels != out_channels else nn.Identity()
        self.final_activation = final_activation

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, C_in, T) -> (B, C_out, T)."""
        h = self.dropout(torch.relu(self.conv1(nn.functional.pad(x, (self.pad, 0)))))
        h = self.dropout(torch.relu(self.conv2(nn.functional.pad(h, (self.pad, 0)))))
        out = h + self.residual(x)
        return torch.relu(out) if self.final_activation else out


class TCNDecoder(nn.Module):
    """[c; i] (B, Z + I) -> (B, T, C) normalised trajectory.

    The code is tiled T times and a time channel t_i = i / T is appended, giving (B, Z + I + 1, T),
    then three temporal blocks (dilations 1, 2, 4; 20, 20, 14 channels; kernel 5).

    Args:
        in_dim: size of [c; i] (paper: 8 + 4 = 12).
        steps: trajectory length T.
        channels: output channels of the blocks; the last is the trajectory's channel count.
        dilations: dilation of each block.
        kernel_size: kernel of every convolution.
        dropout: dropout inside the blocks.
        time_features: pairs sin(2^k pi t), cos(2^k pi t), k < time_features, appended to the time
            channel (Fourier features, Tancik et al. 2020): a press that starts, holds and ends at
            code-dependent steps is then a simple function of the input, not one the small
            convolutions must build from a ramp. 0 (the paper) adds none.
    """

    def __init__(
        self,
        in_dim: int = 12,
        steps: int = 240,
        channels: tuple[int, ...] = (20, 20, 14),
        dilations: tuple[int, ...] = (1, 2, 4),
        kernel_size: int = 5,
        dropout: float = 0.0,
        time_features: int = 0,
    ):
        super().__init__()
        if len(channels) != len(dilations):
            raise ValueError(f"{len(channels)} block widths but {len(dilations)} dilations")
        blocks, c_in = [], in_dim + 1 + 2 * time_features
        for k, (c_out, d) in enumerate(zip(channels, dilations)):
            last = k == len(channels) - 1
            blocks.append(TemporalBlock(c_in, c_out, kernel_size, d, dropout, final_activation=not last))
            c_in = c_out
        self.blocks = nn.Sequential(*blocks)
        self.steps = steps
        t = torch.arange(1, steps + 1, dtype=torch.float32) / steps  # (T,)
        angles = torch.pi * 2.0 ** torch.arange(time_features, dtype=torch.float32)[:, None] * t  # (F, T)
        time = torch.cat([t[None], angles.sin(), angles.cos()])  # (1 + 2F, T)
        self.register_buffer("time", time, persistent=False)

    def forward(self, code: torch.Tensor) -> torch.Tensor:
        """(B, Z + I) -> (B, T, C)."""
        tiled = code[:, :, None].expand(-1, -1, self.steps)  # (B, Z + I, T)
        time = self.time.to(code.dtype)[None].expand(code.shape[0], -1, -1)  # (B, 1 + 2F, T)
        return self.blocks(torch.cat([tiled, time], dim=1)).transpose(1, 2)  # (B, T, C)
