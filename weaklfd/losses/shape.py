"""Terms on the shape of a reconstruction over time: its extremes and when they happen (not in the paper).

The summed MSE weighs a press's peak as one step of 240, so reconstructions flatten it, and the force label
is the peak's height; the speed label is when the press peaks.
"""

from __future__ import annotations

from weaklfd.errors import ConfigError
from weaklfd.losses.base import LossTerm, Step
from weaklfd.nn.losses import extremes_loss, timing_loss
from weaklfd.schema import TRAJECTORY


class Extremes(LossTerm):
    """weight * P: the squared error of every channel's maximum and minimum over time
    (:func:`~weaklfd.nn.losses.extremes_loss`).

    Args:
        weight: the term's weight.
    """

    name = "peak"
    summary = "channel peak error"

    def forward(self, step: Step):
        peak = extremes_loss(step.out["recon"], step.batch[TRAJECTORY])
        return [self.weight * peak], {self.name: peak}


class Timing(LossTerm):
    """weight * W: the squared error of when each channel peaks and dips, as fractions of T (a softmax over
    time, :func:`~weaklfd.nn.losses.timing_loss`).

    Args:
        weight: the term's weight.
        temperature: the softmax's temperature, in normalised units (the data span [-1, 1]).
    """

    name = "timing"
    summary = "peak-timing error"

    def __init__(self, weight: float = 1.0, temperature: float = 0.02):
        super().__init__(weight)
        if not float(temperature) > 0:
            raise ConfigError(f"Timing: temperature must be > 0, got {temperature}")
        self.temperature = float(temperature)

    def init_args(self) -> dict:
        return {"weight": self.weight, "temperature": self.temperature}

    def forward(self, step: Step):
        timing = timing_loss(step.out["recon"], step.batch[TRAJECTORY], self.temperature)
        return [self.weight * timing], {self.name: timing}

