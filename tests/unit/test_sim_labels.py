"""Weak labelling of simulated demonstrations: random co-occurrence and the balanced design."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from weaklfd.schema import DABBING, POURING
from weaklfd.sim import dabbing
from weaklfd.sim.labels import balanced_design, check_cooccurrence


@pytest.mark.parametrize("label", DABBING.labels)
def test_ten_dabbing_demonstrations_cover_every_other_label_five_times_and_every_pair_two_or_three(label):
    rows = balanced_design(DABBING, label, 10, np.random.default_rng(0))
    own = DABBING.group_of(label)
    assert len(rows) == 10 and all(r[own.name] == label for r in rows)
    others = [g for g in DABBING.groups if g is not own]
    for g in others:
        assert Counter(r[g.name] for r in rows) == {l: 5 for l in g.labels}
    for g, h in itertools.combinations(others, 2):
        pairs = Counter((r[g.name], r[h.name]) for r in rows)
        assert set(pairs) == set(itertools.product(g.labels, h.labels))  # every pair shows up
        assert set(pairs.values()) <= {2, 3}


def test_random_draws_leave_a_pair_out_where_the_design_does_not():
    # ten random draws for `fast` often leave hard+short out (the default build's seed 0 does); the design never does
    rng = np.random.default_rng(3)
    gaps = sum(
        ("hard", "short") not in {(r["force"], r["duration"]) for r in (dabbing.sample_factors(rng, "fast")[1] for _ in range(10))}
        for _ in range(50)
    )
    assert gaps > 0
    assert all(
        ("hard", "short") in {(r["force"], r["duration"]) for r in balanced_design(DABBING, "fast", 10, np.random.default_rng(s))}
        for s in range(50)
    )


def test_a_multiple_of_the_factorial_repeats_it_and_fewer_rows_stay_even():
    rows = balanced_design(POURING, "red_cup", 20, np.random.default_rng(1))  # side x amount: 4 rows, 5 times each
    assert Counter((r["side"], r["amount"]) for r in rows) == {k: 5 for k in itertools.product(("behind", "sideways"), ("fully", "partially"))}
    rows = balanced_design(DABBING, "left", 3, np.random.default_rng(1))
    for g in DABBING.groups[1:]:
        counts = Counter(r[g.name] for r in rows)
        assert max(counts.values()) - min(counts.get(l, 0) for l in g.labels) == 1


def test_the_design_is_a_function_of_its_stream():
    first = balanced_design(DABBING, "hard", 10, np.random.default_rng(7))
    assert first == balanced_design(DABBING, "hard", 10, np.random.default_rng(7))
    assert any(balanced_design(DABBING, "hard", 10, np.random.default_rng(s)) != first for s in range(8, 12))


def test_a_given_truth_is_used_and_the_stream_moves_on_as_without_it():
    truth = {"lateral": "right", "depth": "front", "force": "hard", "duration": "short", "speed": "fast"}
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    _, drawn = dabbing.sample_factors(a, "fast", variability="realistic")
    factors, used = dabbing.sample_factors(b, "fast", variability="realistic", truth=truth)
    assert used == truth and factors["offset_lateral_m"] < 0 and factors["offset_depth_m"] < 0  # right, front
    assert a.random() == b.random()  # every later draw (the plan, the noise) comes from the same place


def test_an_unknown_cooccurrence_is_refused_with_the_choices():
    assert check_cooccurrence("balanced") == "balanced"
    with pytest.raises(ValueError, match="random, balanced"):
        check_cooccurrence("even")
