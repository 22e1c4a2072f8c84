"""Loss terms, each chosen by ``class_path`` in a recipe's ``model.losses`` (the paper's three first)."""

from weaklfd.losses.base import LossTerm, Step, build_terms
from weaklfd.losses.independence import Independence
from weaklfd.losses.paper import LatentRegularization, Reconstruction, WeakLabels
from weaklfd.losses.scene import PositionAdversary, SceneLandmarks
from weaklfd.losses.shape import Extremes, Timing
from weaklfd.losses.transport import PourTransport, PressTransport, Transport

# the registry: a class path names one of these, and nothing else is built
TERMS = {cls.__name__: cls for cls in (
    Reconstruction, LatentRegularization, WeakLabels, SceneLandmarks, PositionAdversary, Extremes, Timing, Independence,
    Transport, PressTransport, PourTransport,
)}
# the paper's loss with its dabbing weights (alpha 1, beta 0.1, gamma 10): what a module given no losses trains
PAPER_LOSSES = [
    {"class_path": "weaklfd.losses.Reconstruction", "init_args": {"weight": 1.0}},
    {"class_path": "weaklfd.losses.LatentRegularization", "init_args": {"weight": 0.1}},
    {"class_path": "weaklfd.losses.WeakLabels", "init_args": {"weight": 10.0}},
]


def loss_terms(specs: list | None = None) -> list[LossTerm]:
    """The terms of a ``losses`` list (None: :data:`PAPER_LOSSES`); one ConfigError line for an unknown one."""
    return build_terms(specs, TERMS, PAPER_LOSSES)


__all__ = ["TERMS", "PAPER_LOSSES", "LossTerm", "Step", "loss_terms", *TERMS]
