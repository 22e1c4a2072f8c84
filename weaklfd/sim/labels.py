"""Weak labelling of a simulated demonstration: its one label fixes one group, the rest are drawn.

How the other groups are drawn is the build's ``cooccurrence``:

- ``random`` (the default, as demonstrators would): each other group's label uniformly at random, so
  with 10 demonstrations per label the labels co-occur unevenly (seed 0: of the 10 ``short``
  demonstrations 2 are hard; no ``fast`` one is both hard and short);
- ``balanced`` (an experiment, off by default): the demonstrations of each weak label take the other
  groups' labels from a balanced design, so each other label appears equally often (n/k) and each
  pair of other labels as evenly as n rows allow. A composition of labels then always has labelled
  demonstrations that show it. It is what a data collector who plans the sessions would record.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from weaklfd.schema import COOCCURRENCES, TaskSchema

MAX_SUBSETS = 20_000  # subsets of the factorial scored exactly up to this many; sampled above it


def check_cooccurrence(cooccurrence: str) -> str:
    """``cooccurrence`` if it is known; ValueError listing the choices otherwise."""
    if cooccurrence not in COOCCURRENCES:
        raise ValueError(f"unknown cooccurrence {cooccurrence!r}; choices are: {', '.join(COOCCURRENCES)}")
    return cooccurrence


def true_labels(schema: TaskSchema, label: str, rng: np.random.Generator) -> dict[str, str]:
    """The ground-truth label of every group: ``label`` for its own group, uniform for the others."""
    labelled = schema.group_of(label)
    return {g.name: (label if g is labelled else g.labels[rng.integers(len(g.labels))]) for g in schema.groups}


def balanced_design(schema: TaskSchema, label: str, n: int, rng: np.random.Generator) -> list[dict[str, str]]:
    """Ground-truth labels of ``n`` demonstrations of ``label``, the other groups balanced.

    Rows come from the full factorial of the other groups: every row ``n // F`` times (F its size),
    then the ``n % F`` rows whose marginal and pairwise label counts are closest to even (squared
    deviation from n/k and n/(k k'), marginals weighted 100x); ties and the row order are random.
    """
    labelled = schema.group_of(label)
    others = [g for g in schema.groups if g is not labelled]
    factorial = list(itertools.product(*(range(len(g.labels)) for g in others)))  # F rows of label indices
    rows = factorial * (n // len(factorial))
    remainder = n % len(factorial)
    if remainder:
        rows += [factorial[i] for i in _most_even_subset(others, factorial, remainder, n, rows, rng)]
    rows = [rows[i] for i in rng.permutation(len(rows))]
    return [{**{g.name: g.labels[r[j]] for j, g in enumerate(others)}, labelled.name: label} for r in rows]


def _most_even_subset(others, factorial, size: int, n: int, fixed: list, rng: np.random.Generator) -> tuple:
    """Indices of ``size`` factorial rows which, added to ``fixed``, leave the label counts most even."""
    # one indicator column per (group, label) and per (group pair, label pair), with its target count
    columns, targets, weights = [], [], []
    for j, g in enumerate(others):
        for a in range(len(g.labels)):
            columns.append([r[j] == a for r in factorial])
            targets.append(n / len(g.labels))
            weights.append(100.0)
    for (j, g), (k, h) in itertools.combinations(enumerate(others), 2):
        for a, b in itertools.product(range(len(g.labels)), range(len(h.labels))):
            columns.append([r[j] == a and r[k] == b for r in factorial])
            targets.append(n / (len(g.labels) * len(h.labels)))
            weights.append(1.0)
    indicators = np.array(columns, dtype=float).T  # (F, C)
    base = np.zeros(indicators.shape[1])
    for row in fixed:
        base += indicators[factorial.index(row)]
    if math.comb(len(factorial), size) <= MAX_SUBSETS:
        subsets = np.array(list(itertools.combinations(range(len(factorial)), size)))
    else:
        subsets = np.array([np.sort(rng.choice(len(factorial), size, replace=False)) for _ in range(MAX_SUBSETS)])
    counts = base + indicators[subsets].sum(axis=1)  # (S, C)
    scores = ((counts - np.array(targets)) ** 2 * np.array(weights)).sum(axis=1)
    best = np.flatnonzero(np.isclose(scores, scores.min()))
    return tuple(subsets[rng.choice(best)])
