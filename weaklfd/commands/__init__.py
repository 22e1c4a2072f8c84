"""CLI verbs of ``weaklfd``: each module registers one top-level verb and only parses and reports."""

LIGHTNING_VERBS = ("fit", "validate", "test", "predict")  # handed to LightningCLI (weaklfd.commands.train)
