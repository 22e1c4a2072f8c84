"""Read a user's specification ("press softly and slowly behind the cube") as one label per group.

The paper conditions generation on a *user specification*: at most one label from each concept
group (Algorithm 2). This module turns a short English phrase into that mapping, and into the
(group index -> label index) form :func:`weaklfd.conditioning.sample_composition` takes. It is a
word lookup, not a language model: every word must be a label, one of its few accepted forms
(:data:`SYNONYMS`), part of an object's name, or a filler word (:data:`FILLERS`); anything else is a
:class:`SpecError` listing the vocabulary.
"""

from __future__ import annotations

import re

from weaklfd.errors import WeakLFDError
from weaklfd.schema import TaskSchema


class SpecError(WeakLFDError, ValueError):
    """A user specification that cannot be read as at most one label per concept group."""


# words that carry no label: articles, prepositions, the task verbs and the objects' nouns.
# "cup" is safe here although "red cup" is a label: multi-word labels are matched before fillers.
FILLERS: frozenset[str] = frozenset(
    {"a", "an", "the", "and", "of", "to", "into", "in", "on", "at", "from", "with", "then", "please"}
    | {"press", "dab", "pour", "cube", "cup"}
)

# accepted forms of a label besides the label word itself (and, for red_cup, "red cup"): its
# adverb, plus the odd everyday synonym.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "soft": ("softly", "gently"),
    "hard": ("firmly",),
    "short": ("briefly",),
    "slow": ("slowly",),
    "fast": ("quickly", "quick"),
    "sideways": ("side", "beside"),  # "pour from the side", "beside the cup"
}

# words refused with a reason rather than guessed: "hardly" means "barely" (soft) in English, while
# the paper's figure captions use it for pressing hard ("from dab hardly to softly")
AMBIGUOUS: dict[str, str] = {
    "hardly": "'hardly' is ambiguous (in English it means barely, the paper's captions use it for hard);"
    " write 'hard' or 'firmly' for a firm press, 'soft' or 'gently' for a light one",
}

MAX_SPEC_CHARS = 1_000  # a specification is a sentence
_WORD = re.compile(r"\w+")  # punctuation and hyphens split words: "red-cup," -> red, cup


def _forms(label: str) -> list[tuple[str, ...]]:
    """Every token sequence that spells ``label``: red_cup -> (red_cup,), (red, cup)."""
    forms = [(label,), tuple(label.split("_"))] + [(word,) for word in SYNONYMS.get(label, ())]
    return list(dict.fromkeys(forms))  # de-duplicated, in order


def _phrases(schema: TaskSchema) -> dict[tuple[str, ...], str | None]:
    """Token sequence -> label word, or None for an object's name that is no label ("red cube")."""
    phrases: dict[tuple[str, ...], str | None] = {}
    for label in schema.labels:
        for form in _forms(label):
            if phrases.setdefault(form, label) != label:  # a synonym table bug, not a user error
                raise RuntimeError(f"{' '.join(form)!r} spells two {schema.task} labels")
    for obj in schema.objects:
        if obj not in schema.labels:
            phrases.setdefault((obj,), None)
            phrases.setdefault(tuple(obj.split("_")), None)
    return phrases


def vocabulary(schema: TaskSchema) -> str:
    """The accepted words of a task, in one line: ``left, right, ..., soft (softly, gently), ...``."""
    words = []
    for label in schema.labels:
        shown = label.replace("_", " ")
        others = ([label] if shown != label else []) + list(SYNONYMS.get(label, ()))
        words.append(f"{shown} ({', '.join(others)})" if others else shown)
    return ", ".join(words)


def _error(message: str, schema: TaskSchema) -> SpecError:
    return SpecError(f"{message}; words: {vocabulary(schema)} (filler words such as 'the', 'and' are ignored)")


def parse_spec(text: str, schema: TaskSchema) -> dict[str, str]:
    """Read a specification as group name -> label word.

    Case and punctuation are ignored; two-word labels may be written apart ("red cup") or joined
    ("red_cup"). Repeating a label ("soft, softly") is allowed; two labels of one group are not.

    Args:
        text: the user's specification, e.g. ``"press softly and slowly behind the cube"``.
        schema: the task whose groups and labels the words name.

    Returns:
        Group name -> label word, in the schema's group order, e.g. ``{"depth": "behind",
        "force": "soft", "speed": "slow"}``.

    Raises:
        SpecError: an unknown word, two labels of one group, or no label at all; the one-line
            message lists the vocabulary.

    Example:
        >>> from weaklfd.schema import DABBING
        >>> parse_spec("Press hard, and slowly, left of the cube.", DABBING)
        {'lateral': 'left', 'force': 'hard', 'speed': 'slow'}
    """
    if not isinstance(text, str):
        raise SpecError(f"a specification is text such as \"press softly behind the cube\", got a {type(text).__name__}")
    if len(text) > MAX_SPEC_CHARS:
        raise SpecError(f"a specification is at most {MAX_SPEC_CHARS} characters, got {len(text)}")
    phrases = _phrases(schema)
    longest = max(len(p) for p in phrases)
    tokens = _WORD.findall(text.lower())
    for token in tokens:
        if token in AMBIGUOUS:
            raise SpecError(AMBIGUOUS[token])
    chosen: dict[str, tuple[str, str]] = {}  # group name -> (label, the words that named it)
    i = 0
    while i < len(tokens):
        # longest match first, so "red cup" is one label before "cup" could be dropped as filler
        for size in range(min(longest, len(tokens) - i), 0, -1):
            phrase = tuple(tokens[i : i + size])
            if phrase in phrases:
                break
        else:
            if tokens[i] not in FILLERS:
                raise _error(f"unknown word {tokens[i]!r} in the specification", schema)
            i += 1
            continue
        i += size
        label = phrases[phrase]
        if label is None:  # an object's name
            continue
        group = schema.group_of(label).name
        previous = chosen.setdefault(group, (label, " ".join(phrase)))
        if previous[0] != label:
            raise SpecError(
                f"{previous[1]!r} and {' '.join(phrase)!r} are both {group} labels; give at most one label per group"
            )
    if not chosen:
        what = "empty specification" if not tokens else f"no label in the specification {text.strip()!r}"
        raise _error(what, schema)
    return {g.name: chosen[g.name][0] for g in schema.groups if g.name in chosen}


def spec_to_indices(spec: dict[str, str], schema: TaskSchema) -> dict[int, int]:
    """Group name -> label word, as group index -> label index within the group.

    Args:
        spec: the output of :func:`parse_spec` (or a hand-written mapping of the same form).
        schema: the task the names belong to.

    Returns:
        The ``spec`` argument of :func:`weaklfd.conditioning.sample_composition`.

    Raises:
        SpecError: an unknown group name, or a label that is not one of its group's.
    """
    out: dict[int, int] = {}
    for name, label in spec.items():
        try:
            j = schema.group_index(name)
        except ValueError as err:
            raise SpecError(str(err)) from None
        labels = schema.groups[j].labels
        if label not in labels:
            raise SpecError(f"{label!r} is not a {name} label; {name} labels are: {', '.join(labels)}")
        out[j] = labels.index(label)
    return out
