"""parse_spec / spec_to_indices: a user's phrase -> one label per group, or one SpecError line."""

from __future__ import annotations

import pytest

from weaklfd.errors import WeakLFDError
from weaklfd.schema import DABBING, POURING
from weaklfd.spec import SYNONYMS, SpecError, parse_spec, spec_to_indices, vocabulary


@pytest.mark.parametrize(
    "text, expected",
    [
        ("press hard and slowly left of the cube", {"force": "hard", "speed": "slow", "lateral": "left"}),
        ("press softly and slowly behind the cube", {"force": "soft", "speed": "slow", "depth": "behind"}),
        ("hard long fast", {"force": "hard", "duration": "long", "speed": "fast"}),
        ("dab in front of the red cube, briefly", {"depth": "front", "duration": "short"}),
        ("right", {"lateral": "right"}),
    ],
)
def test_dabbing_examples(text, expected):
    assert parse_spec(text, DABBING) == expected


@pytest.mark.parametrize(
    "text, expected",
    [
        ("pour partially into the blue cup from behind", {"amount": "partially", "cup": "blue_cup", "side": "behind"}),
        ("red cup", {"cup": "red_cup"}),
        ("red_cup sideways fully", {"cup": "red_cup", "side": "sideways", "amount": "fully"}),
        ("pour fully into the blue cup from the side", {"cup": "blue_cup", "side": "sideways", "amount": "fully"}),
        ("pour partially beside the red cup", {"cup": "red_cup", "side": "sideways", "amount": "partially"}),
        ("Pour into the Blue-Cup.", {"cup": "blue_cup"}),
        ("pour fully into the cup", {"amount": "fully"}),  # a bare "cup" is filler
    ],
)
def test_pouring_examples(text, expected):
    assert parse_spec(text, POURING) == expected


@pytest.mark.parametrize("label, forms", sorted(SYNONYMS.items()))
def test_every_accepted_form_names_its_label(label, forms):
    schema = DABBING if label in DABBING.labels else POURING
    group = schema.group_of(label).name
    for word in (label, *forms):
        assert parse_spec(f"{'press' if schema is DABBING else 'pour'} {word}", schema) == {group: label}


def test_case_punctuation_and_repeats():
    spec = parse_spec("  PRESS Softly, SLOWLY... left!  ", DABBING)
    assert spec == {"force": "soft", "speed": "slow", "lateral": "left"}
    assert parse_spec("soft, softly and gently", DABBING) == {"force": "soft"}  # one label, said thrice


def test_result_is_in_group_order_and_indexable():
    spec = parse_spec("fast hard left", DABBING)
    assert list(spec) == ["lateral", "force", "speed"]
    assert spec_to_indices(spec, DABBING) == {0: 0, 2: 1, 4: 1}
    pouring = parse_spec("pour partially into the blue cup from behind", POURING)
    assert spec_to_indices(pouring, POURING) == {0: 1, 1: 0, 2: 1}


def _one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert "\n" not in message
    assert isinstance(err.value, WeakLFDError) and isinstance(err.value, ValueError)
    return message


def test_unknown_word_lists_the_vocabulary():
    with pytest.raises(SpecError) as err:
        parse_spec("press wobbly left of the cube", DABBING)
    message = _one_line(err)
    assert message.startswith("unknown word 'wobbly' in the specification; words: ")
    for label in DABBING.labels:
        assert label in message
    assert "soft (softly, gently)" in message and "fast (quickly, quick)" in message
    assert "filler words such as 'the', 'and' are ignored" in message


def test_pouring_vocabulary_shows_both_spellings():
    assert vocabulary(POURING).startswith("red cup (red_cup), blue cup (blue_cup), behind, sideways")
    with pytest.raises(SpecError, match="unknown word 'red' .* red cup \\(red_cup\\)"):
        parse_spec("pour into the red", POURING)


def test_a_label_of_another_task_is_unknown():
    with pytest.raises(SpecError, match="unknown word 'softly'"):
        parse_spec("pour softly", POURING)


@pytest.mark.parametrize(
    "text, schema, match",
    [
        ("soft and hard", DABBING, "'soft' and 'hard' are both force labels; give at most one label per group"),
        ("press gently, firmly", DABBING, "'gently' and 'firmly' are both force labels"),
        ("left right", DABBING, "both lateral labels"),
        ("red cup then blue_cup", POURING, "'red cup' and 'blue_cup' are both cup labels"),
    ],
)
def test_two_labels_of_one_group(text, schema, match):
    with pytest.raises(SpecError, match=match) as err:
        parse_spec(text, schema)
    _one_line(err)


@pytest.mark.parametrize(
    "text, start",
    [
        ("", "empty specification"),
        (" ,. ", "empty specification"),
        ("press the cube", "no label in the specification 'press the cube'"),
    ],
)
def test_no_label(text, start):
    with pytest.raises(SpecError) as err:
        parse_spec(text, DABBING)
    assert _one_line(err).startswith(start + "; words: left, right")


def test_spec_to_indices_rejects_unknown_names():
    with pytest.raises(SpecError, match="unknown dabbing group 'colour'"):
        spec_to_indices({"colour": "red"}, DABBING)
    with pytest.raises(SpecError, match="'fast' is not a force label; force labels are: soft, hard"):
        spec_to_indices({"force": "fast"}, DABBING)


@pytest.mark.parametrize("text", ["press hardly", "dab HARDLY and slowly", "hardly left"])
def test_hardly_is_refused_not_read_as_hard(text):
    # "press hardly" means "barely press" in English; it must never become the hard label
    with pytest.raises(SpecError, match="'hardly' is ambiguous.*'soft' or 'gently'"):
        parse_spec(text, DABBING)
    assert parse_spec("press firmly", DABBING) == {"force": "hard"}
    assert parse_spec("press gently", DABBING) == {"force": "soft"}


@pytest.mark.parametrize("bad, match", [(5, "got a int"), (None, "got a NoneType"), (["press", "hard"], "got a list"),
                                        ("press hard " * 100, "at most 1000 characters")])
def test_a_specification_that_is_not_a_sentence_is_one_error(bad, match):
    from weaklfd.api import parse_spec as api_parse_spec

    with pytest.raises(SpecError, match=match):
        api_parse_spec(bad)
