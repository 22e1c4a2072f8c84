"""What a loss term is, what one step hands it, and the registry a recipe names terms from.

A recipe lists its terms under ``model.losses``, each as ``{class_path, init_args}``; the class path is
looked up by name among :data:`TERMS` (nothing is imported because a recipe or a checkpoint names it).
The LightningModule adds their contributions in the listed order and logs each term as ``stage/<name>``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import torch
from torch import nn

from weaklfd.errors import ConfigError
from weaklfd.schema import TASKS

PACKAGE = "weaklfd.losses"


@dataclass
class Step:
    """One step's inputs and the network's outputs, as every term sees them.

    Args:
        net: the :class:`~weaklfd.model.network.WeakLabelNet`.
        batch: the DataModule's batch (typed keys of :mod:`weaklfd.schema`).
        out: ``net(image, trajectory, ...)``'s outputs.
        stage: ``train``, ``val`` or ``test``; the terms' banks learn in ``train`` only.
        noise: ``noise(name)`` is the generator of this step's stream ``<stage>_<name>`` (a pure function of
            the seed, stage, step and batch), so a resumed fit draws the same numbers.
        cache: values two terms share within the step (the transported decode).
    """

    net: nn.Module
    batch: dict
    out: dict
    stage: str
    noise: Callable[[str], torch.Generator]
    cache: dict = field(default_factory=dict)

    @property
    def learning(self) -> bool:
        return self.stage == "train"


class LossTerm(nn.Module):
    """A weighted term of the training loss.

    Args:
        weight: the term's weight (>= 0).
    """

    name: ClassVar[str] = ""  # logged as stage/<name>; a recipe lists each term once
    summary: ClassVar[str] = ""  # how a model card names the term
    tasks: ClassVar[tuple[str, ...]] = tuple(TASKS)

    def __init__(self, weight: float = 1.0):
        super().__init__()
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight) or weight < 0:
            raise ConfigError(f"{type(self).__name__}: weight must be a finite number >= 0, got {weight!r}")
        self.weight = float(weight)

    def setup(self, net: nn.Module) -> None:
        """Build what the term owns (heads, adversaries) for the network; check it fits the task."""
        if net.config.task not in self.tasks:
            raise ConfigError(f"{type(self).__name__} is for {' and '.join(self.tasks)}, not {net.config.task}")

    def forward(self, step: Step) -> tuple[list[torch.Tensor], dict[str, torch.Tensor]]:
        """The tensors to add to the loss, in order, and the values to log (by name)."""
        raise NotImplementedError

    def init_args(self) -> dict:
        return {"weight": self.weight}

    def spec(self) -> dict:
        """``{class_path, init_args}`` that rebuilds this term (what a checkpoint stores)."""
        return {"class_path": f"{PACKAGE}.{type(self).__name__}", "init_args": self.init_args()}

    def epoch_logs(self, stage: str) -> dict[str, torch.Tensor]:
        """Values to log at the end of a ``stage`` epoch (and reset)."""
        return {}


def build_terms(specs: list | None, registry: dict[str, type[LossTerm]], default: list[dict]) -> list[LossTerm]:
    """The terms of a recipe's ``losses`` list (``{class_path, init_args}`` mappings, or built terms)."""
    specs = default if specs is None else specs
    if not isinstance(specs, (list, tuple)):
        raise ConfigError(f"losses must be a list of {{class_path, init_args}}, got {type(specs).__name__}")
    terms, names = [], set()
    for spec in specs:
        term = spec if isinstance(spec, LossTerm) else _build(spec, registry)
        if term.name in names:
            raise ConfigError(f"the loss term {type(term).__name__} is listed twice")
        names.add(term.name)
        terms.append(term)
    return terms


def _build(spec, registry: dict[str, type[LossTerm]]) -> LossTerm:
    if isinstance(spec, str):
        spec = {"class_path": spec}
    if not isinstance(spec, dict) or not isinstance(spec.get("class_path"), str):
        raise ConfigError(f"a loss term must be {{class_path, init_args}}, got {spec!r}"[:200])
    path = spec["class_path"]
    name = path[len(PACKAGE) + 1:] if path.startswith(PACKAGE + ".") else path
    if name not in registry:
        raise ConfigError(f"unknown loss term {path!r}; terms: {', '.join(f'{PACKAGE}.{n}' for n in registry)}")
    init_args = spec.get("init_args") or {}
    if not isinstance(init_args, dict):
        raise ConfigError(f"{path}: init_args must be a mapping, got {type(init_args).__name__}")
    try:
        return registry[name](**init_args)
    except TypeError as err:
        raise ConfigError(f"{path}: {err}") from None
