"""The network apart from its training: configuration, module, and the mapping from older files."""

from weaklfd.model.config import Architecture, ModelConfig
from weaklfd.model.network import WeakLabelNet

__all__ = ["Architecture", "ModelConfig", "WeakLabelNet"]
