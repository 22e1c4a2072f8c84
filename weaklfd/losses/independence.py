"""The concept axes' independence (not in the paper).

The Gaussian KL does not change under a rotation of the code, and a head only asks its axis to separate its
labelled demonstrations, so an encoder may mix force and duration on both axes and still satisfy both heads.
The demonstrators' intents are drawn independently and each is two-valued, so only unmixed axes are
independent: penalising the axes' dependence picks the rotation the labels name.
"""

from __future__ import annotations

import torch

from weaklfd.losses.base import LossTerm, Step
from weaklfd.nn.independence import mean_dependence
from weaklfd.schema import DEMO_ID


class Independence(LossTerm):
    """weight * D: the normalised HSIC of every pair of concept axes, averaged
    (:func:`~weaklfd.nn.independence.mean_dependence`), over the batch's posterior means and the latest
    detached mean of every other training demonstration (a bank: a batch of 8 is too few to tell dependence
    from chance). The bank is not in checkpoints; a resumed fit refills it.

    Args:
        weight: the term's weight.
    """

    name = "dependence"
    summary = "concept-axis dependence (HSIC)"

    def setup(self, net) -> None:
        super().setup(net)
        self._axes = list(net.config.group_axes)
        self._bank: dict[int, torch.Tensor] = {}  # demo id -> its latest detached posterior mean (Z,)

    def forward(self, step: Step):
        mean, demo_id = step.out["mean"], step.batch[DEMO_ID]
        in_batch = set(demo_id.tolist())
        bank = [v for d, v in self._bank.items() if d not in in_batch]
        codes = mean if not bank else torch.cat([mean, torch.stack(bank).to(mean)])
        if step.learning:  # one row per demonstration: its augmented copies share it
            for d, m in zip(demo_id.tolist(), mean.detach()):
                self._bank[d] = m
        dependence = mean_dependence(codes[:, self._axes]) if len(codes) > 2 else mean.sum() * 0.0
        return [self.weight * dependence], {self.name: dependence}
