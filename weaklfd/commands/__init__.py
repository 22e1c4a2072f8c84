"""CLI verbs of ``weaklfd``: each module registers one top-level verb and only parses and reports."""

import argparse

LIGHTNING_VERBS = ("fit", "validate", "test", "predict")  # handed to LightningCLI (weaklfd.commands.train)


def bounded_int(minimum: int, maximum: int):
    """An argparse type: an integer from ``minimum`` to ``maximum``, else a usage error naming the range."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer from {minimum} to {maximum}, got {text!r} (not an integer)") from None
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be an integer from {minimum} to {maximum}, got {value}")
        return value

    parse.__name__ = "integer"
    return parse
