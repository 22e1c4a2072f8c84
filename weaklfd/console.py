"""The CLI's rich console: lines are never wrapped, so a printed path can be copied whole."""

from __future__ import annotations

from rich.console import Console


def cli_console(stderr: bool = False) -> Console:
    """A rich Console that soft-wraps (no line breaks inserted into long lines such as output paths)."""
    return Console(stderr=stderr, soft_wrap=True)
