"""Disentanglement scores on synthetic codes whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from weaklfd.metrics.disentanglement import (
    axis_purity,
    dci,
    dci_from_importance,
    disentanglement_scores,
    histogram_discretize,
    mig,
    sap,
)

N = 3000


@pytest.fixture
def factors():
    """Three independent binary factors (a concept group's true label each)."""
    return np.random.default_rng(0).integers(0, 2, size=(N, 3)).astype(float)


def _aligned(f, noise=0.3, extra=2, seed=1):
    """Code axis k carries factor k (plus noise); ``extra`` nuisance axes."""
    rng = np.random.default_rng(seed)
    return np.c_[2 * f - 1 + noise * rng.normal(size=f.shape), rng.normal(size=(len(f), extra))]


def _rotated(f, seed=1):
    """The aligned code mixed by an orthogonal map (the Householder reflection I - 2/3 11^T): every
    axis carries every factor, and each factor is in two axes equally."""
    code = _aligned(f, seed=seed)[:, :3]
    q = np.eye(3) - 2.0 / 3.0
    return np.c_[code @ q, np.random.default_rng(seed + 1).normal(size=(len(f), 2))]


def test_histogram_discretize_is_20_equal_bins():
    x = np.linspace(0, 1, 101)[:, None]
    d = histogram_discretize(x)
    assert d.min() == 1 and d.max() == 20  # np.digitize against the left edges, as disentanglement_lib
    assert np.all(np.diff(d[:, 0]) >= 0)


def test_mig_high_for_aligned_low_for_rotated(factors):
    assert mig(_aligned(factors), factors) > 0.8
    assert mig(_rotated(factors), factors) < 0.25


def test_mig_zero_when_two_axes_copy_a_factor(factors):
    code = _aligned(factors, noise=0.0)
    code = np.c_[code[:, :1], code]  # factor 0 in two axes: no gap for it
    per = mig(code, factors[:, :1])
    assert per == pytest.approx(0.0, abs=1e-9)


def test_sap_discrete_and_continuous(factors):
    half = N // 2
    aligned, rotated = _aligned(factors), _rotated(factors)
    assert sap(aligned[:half], factors[:half], aligned[half:], factors[half:], continuous=False) > 0.4
    assert sap(rotated[:half], factors[:half], rotated[half:], factors[half:], continuous=False) < 0.2
    cont = np.random.default_rng(3).normal(size=(N, 2))
    assert sap(np.c_[cont, np.random.default_rng(4).normal(size=N)], cont) > 0.95


def test_dci_aligned_vs_rotated(factors):
    half = N // 2
    a = dci(_aligned(factors)[:half], factors[:half], _aligned(factors)[half:], factors[half:])
    r = dci(_rotated(factors)[:half], factors[:half], _rotated(factors)[half:], factors[half:])
    assert a["disentanglement"] > 0.85 and a["completeness"] > 0.85 and a["informativeness"] > 0.95
    assert r["disentanglement"] < 0.6 and r["completeness"] < 0.6
    assert r["informativeness"] > 0.9  # the rotated code still predicts the factors


def test_dci_from_importance_extremes():
    assert dci_from_importance(np.eye(3)) == pytest.approx((1.0, 1.0), abs=1e-6)
    d, c = dci_from_importance(np.ones((3, 3)))
    assert d == pytest.approx(0.0, abs=1e-6) and c == pytest.approx(0.0, abs=1e-6)


def test_axis_purity(factors):
    assert np.all(axis_purity(_aligned(factors), factors, [0, 1, 2]) > 0.9)
    mixed = axis_purity(_rotated(factors), factors, [0, 1, 2])
    assert np.all(mixed < 0.8)
    # axes that carry nothing: NaN, not a number that looks meaningful
    constant = np.c_[np.zeros(N), np.zeros(N), np.zeros(N)]
    assert np.isnan(axis_purity(constant, factors, [0, 1, 2])).all()
    with pytest.raises(ValueError):
        axis_purity(_aligned(factors), factors, [0, 9, 2])


def test_disentanglement_scores_keys_and_ranges(factors):
    code = _aligned(factors)
    s = disentanglement_scores(code[:500], factors[:500], code[500:], factors[500:], [0, 1, 2])
    assert set(s) == {"mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness", "axis_purity"}
    assert all(0.0 <= s[k] <= 1.0 for k in s if k != "axis_purity")
    assert s["mig"] > 0.7 and s["dci_disentanglement"] > 0.8


def test_bad_inputs():
    with pytest.raises(ValueError):
        mig(np.zeros((5, 2)), np.zeros((4, 1)))
    with pytest.raises(ValueError):
        mig(np.full((5, 2), np.nan), np.zeros((5, 1)))


def test_axis_purity_is_corrected_for_chance_on_few_demonstrations():
    """A perfectly aligned code on 50 demonstrations and five binary factors: the plug-in MI's
    upward bias made every axis look half about the other factors; the chance correction does not."""
    rng = np.random.default_rng(0)
    f = rng.integers(0, 2, size=(50, 5)).astype(float)
    aligned = np.c_[f + 0.3 * rng.standard_normal((50, 5)), rng.standard_normal((50, 3))]
    assert axis_purity(aligned, f, [0, 1, 2, 3, 4], permutations=0).max() < 0.5
    corrected = axis_purity(aligned, f, [0, 1, 2, 3, 4])
    assert corrected.mean() > 0.85 and corrected.min() > 0.6
    mixed = np.c_[f + f[:, [1, 2, 3, 4, 0]] + 0.3 * rng.standard_normal((50, 5)), rng.standard_normal((50, 3))]
    assert 0.25 < axis_purity(mixed, f, [0, 1, 2, 3, 4]).mean() < 0.65  # two factors per axis: about 1/2
