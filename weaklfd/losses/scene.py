"""Terms that tie the scene to the image code i and keep it out of c (neither is in the paper)."""

from __future__ import annotations

import torch
from torch import nn

from weaklfd.losses.base import LossTerm, Step
from weaklfd.nn.losses import scene_loss
from weaklfd.schema import LANDMARKS


class SceneLandmarks(LossTerm):
    """weight * S: a linear head on the image code i predicts the objects' segmented pixel positions (the
    scenes' landmarks, as the heuristics find them); S is its squared error. With the paper's loss alone the
    image code was constant across scenes, and the decoder never learnt where the cube is.

    Args:
        weight: the term's weight.
    """

    name = "scene"
    summary = "scene-position loss on i"

    def setup(self, net) -> None:
        super().setup(net)
        self.head = nn.Linear(net.config.image_code_dim, 2 * len(net.schema.objects))

    def forward(self, step: Step):
        scene = scene_loss(self.head(step.out["i"]), step.batch[LANDMARKS])
        return [self.weight * scene], {self.name: scene}


class PositionAdversary(LossTerm):
    """An adversary predicts the objects' positions from c and learns its own error; the encoder is trained
    to defeat it (as in domain-adversarial training, Ganin & Lempitsky 2015), so c cannot carry what the image
    shows and the decoder must read the scene from i. The encoder's term is minus the adversary's error, capped
    at the error of always predicting the mean, so c stops at carrying no position (uncapped, a fit diverged).

    Args:
        weight: the encoder's term's weight (the adversary's own error is added with weight 1).
    """

    name = "position_from_c"
    summary = "position adversary on c"

    def setup(self, net) -> None:
        super().setup(net)
        objects = len(net.schema.objects)
        self.adversary = nn.Sequential(nn.Linear(net.config.latent_dim, 64), nn.ReLU(), nn.Linear(64, 2 * objects))

    def forward(self, step: Step):
        c, landmarks = step.out["c"], step.batch[LANDMARKS]
        adversary_error = scene_loss(self.adversary(c.detach()), landmarks)
        frozen = torch.func.functional_call(self.adversary, {k: v.detach() for k, v in self.adversary.named_parameters()}, (c,))
        target = landmarks.reshape(len(landmarks), -1)
        # chance: always predicting the mean of the positions that were found (an unseen object is NaN)
        chance = scene_loss(torch.nan_to_num(target.nanmean(0, keepdim=True)).expand_as(target), landmarks).detach()
        encoder_term = -torch.minimum(scene_loss(frozen, landmarks), chance)
        return [adversary_error, self.weight * encoder_term], {self.name: adversary_error}
