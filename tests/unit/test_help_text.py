"""Every option of every verb says what it is, and an option with a default says the default."""

from __future__ import annotations

import argparse

import pytest

from weaklfd.cli import build_parser


def _actions(parser: argparse.ArgumentParser, prefix: str = "weaklfd"):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if sub.add_help:  # the Lightning verbs are listed only; LightningCLI documents their options
                    yield from _actions(sub, f"{prefix} {name}")
        elif not isinstance(action, argparse._HelpAction):
            yield prefix, action


OPTIONS = list(_actions(build_parser()))


def _name(action: argparse.Action) -> str:
    return action.option_strings[-1] if action.option_strings else action.dest


def test_the_walk_finds_the_verbs_options():
    names = {(verb, _name(a)) for verb, a in OPTIONS}
    assert ("weaklfd generate", "--spec") in names and ("weaklfd data build", "--demos-per-label") in names
    assert len(OPTIONS) > 60


@pytest.mark.parametrize("verb, action", OPTIONS, ids=[f"{v} {_name(a)}" for v, a in OPTIONS])
def test_every_option_has_help_that_names_its_default(verb, action):
    assert action.help and len(action.help) > 10, f"{verb} {_name(action)} has no help text"
    default = action.default
    if action.option_strings and default not in (None, False, argparse.SUPPRESS) and not action.required:
        shown = [str(d) for d in default] if isinstance(default, (list, tuple)) else [str(default)]
        said = "%(default)" in action.help or ("default" in action.help and all(v in action.help for v in shown))
        assert said, f"{verb} {_name(action)}: the help does not say its default {default!r}: {action.help!r}"
