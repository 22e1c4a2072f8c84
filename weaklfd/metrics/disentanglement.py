"""Disentanglement of a latent code against known factors: MIG, SAP, DCI, and axis purity.

The paper could not measure disentanglement on real demonstrations; the simulated data records the
ground truth in its ``sim_*`` columns. The scores follow google-research/disentanglement_lib
(``evaluation/metrics/{mig,sap_score,dci,utils}.py``), with the array layout changed to this
project's: codes are (N, Z) and factors (N, K), one row per demonstration.

- MIG (Chen et al. 2018): codes discretised into 20 equal-width bins per axis; for each factor the
  gap between the two largest mutual informations with a code axis, over the factor's entropy.
- SAP (Kumar et al. 2018): per (axis, factor) a score; for each factor the gap between the two best
  axes. Continuous factors: the squared correlation (disentanglement_lib's ``continuous_factors``);
  discrete ones: the held-out accuracy of a one-feature linear SVM.
- DCI (Eastwood & Williams 2018): importances of every axis for predicting every factor with
  gradient-boosted trees (scikit-learn); disentanglement = 1 - entropy of each axis' importances
  over the factors, completeness = 1 - entropy of each factor's importances over the axes,
  informativeness = held-out accuracy.
- ``axis_purity`` (ours): for the axis tied to a factor, the share of its mutual information with
  all factors that is about its own factor, each mutual information corrected for chance (minus its
  mean under shuffled factors): the plug-in estimate on 20 bins is biased upwards by about
  (bins - 1)(classes - 1) / 2N nats, so on 50 demonstrations a perfectly aligned axis read 0.34-0.47
  against five binary factors, and it now reads 0.7-1.0.
"""

from __future__ import annotations

import numpy as np
import scipy.stats
from sklearn import ensemble, svm
from sklearn.metrics import mutual_info_score

NUM_BINS = 20  # disentanglement_lib's default histogram discretisation


def _as_2d(x: np.ndarray, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or len(x) < 2:
        raise ValueError(f"{name} must be (N, D) with N >= 2, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} holds NaN or inf")
    return x


def histogram_discretize(x: np.ndarray, num_bins: int = NUM_BINS) -> np.ndarray:
    """(N, D) values -> (N, D) int bin index per column: ``num_bins`` equal-width bins over its range.

    As ``disentanglement_lib.evaluation.metrics.utils._histogram_discretize``.
    """
    x = _as_2d(x, "values")
    out = np.zeros(x.shape, dtype=np.int64)
    for d in range(x.shape[1]):
        edges = np.histogram(x[:, d], num_bins)[1][:-1]
        out[:, d] = np.digitize(x[:, d], edges)
    return out


def discrete_factors(factors: np.ndarray, num_bins: int = NUM_BINS, max_classes: int = NUM_BINS) -> np.ndarray:
    """(N, K) factors -> (N, K) int classes: a column with at most ``max_classes`` distinct values keeps
    them (as class ids), any other column is discretised into ``num_bins`` bins."""
    factors = _as_2d(factors, "factors")
    out = np.zeros(factors.shape, dtype=np.int64)
    for k in range(factors.shape[1]):
        values, classes = np.unique(factors[:, k], return_inverse=True)
        out[:, k] = classes if len(values) <= max_classes else histogram_discretize(factors[:, k : k + 1], num_bins)[:, 0]
    return out


def mutual_information(codes_discrete: np.ndarray, factors_discrete: np.ndarray) -> np.ndarray:
    """(N, Z) and (N, K) int -> (Z, K) mutual information (nats) of every axis with every factor."""
    z, k = codes_discrete.shape[1], factors_discrete.shape[1]
    return np.array([[mutual_info_score(factors_discrete[:, j], codes_discrete[:, i]) for j in range(k)] for i in range(z)])


def discrete_entropy(factors_discrete: np.ndarray) -> np.ndarray:
    """(N, K) int -> (K,) entropy (nats) of each factor."""
    return np.array([mutual_info_score(f, f) for f in factors_discrete.T])


def mig(codes: np.ndarray, factors: np.ndarray, num_bins: int = NUM_BINS) -> float:
    """Mutual information gap, in [0, 1] (1: every factor is in one axis alone).

    Args:
        codes: (N, Z) latent codes (e.g. the encoder's posterior means).
        factors: (N, K) ground-truth factors; discrete ones are used as they are, continuous ones
            discretised like the codes.
        num_bins: histogram bins per code axis.

    Returns:
        The mean over factors of (largest - second largest MI with an axis) / H(factor); factors with
        zero entropy (constant) are skipped, NaN if all are.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> f = rng.uniform(size=(2000, 2))
        >>> round(mig(np.c_[f, rng.normal(size=2000)], f), 2) > 0.9
        True
    """
    codes_d = histogram_discretize(_as_2d(codes, "codes"), num_bins)
    factors_d = discrete_factors(factors, num_bins)
    if len(codes_d) != len(factors_d):
        raise ValueError(f"codes and factors differ in rows: {len(codes_d)} vs {len(factors_d)}")
    if codes_d.shape[1] < 2:
        raise ValueError("MIG needs at least two code axes")
    m = mutual_information(codes_d, factors_d)  # (Z, K)
    entropy = discrete_entropy(factors_d)  # (K,)
    top = np.sort(m, axis=0)[::-1]  # (Z, K), largest first
    keep = entropy > 0
    if not keep.any():
        return float("nan")
    return float(np.mean((top[0, keep] - top[1, keep]) / entropy[keep]))


def sap(
    codes: np.ndarray,
    factors: np.ndarray,
    codes_test: np.ndarray | None = None,
    factors_test: np.ndarray | None = None,
    continuous: bool = True,
) -> float:
    """Separated attribute predictability, in [0, 1].

    Args:
        codes: (N, Z) latent codes.
        factors: (N, K) ground-truth factors.
        codes_test: (M, Z) held-out codes for the discrete variant (the SVMs are scored on them).
        factors_test: (M, K) held-out factors.
        continuous: score (axis, factor) by the squared correlation (True) or by the held-out
            accuracy of a linear SVM on that axis alone (False, discrete factors).

    Returns:
        The mean over factors of the gap between the best and second best axis.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> f = rng.normal(size=(500, 2))
        >>> round(sap(np.c_[f, rng.normal(size=500)], f), 2)
        1.0
    """
    codes, factors = _as_2d(codes, "codes"), _as_2d(factors, "factors")
    if len(codes) != len(factors):
        raise ValueError(f"codes and factors differ in rows: {len(codes)} vs {len(factors)}")
    z, k = codes.shape[1], factors.shape[1]
    score = np.zeros((z, k))
    if continuous:
        for i in range(z):
            for j in range(k):
                cov = np.cov(codes[:, i], factors[:, j], ddof=1)
                if cov[0, 0] > 1e-12 and cov[1, 1] > 1e-12:
                    score[i, j] = cov[0, 1] ** 2 / (cov[0, 0] * cov[1, 1])
    else:
        if codes_test is None or factors_test is None:
            raise ValueError("discrete SAP needs held-out codes_test and factors_test")
        codes_test, factors_test = _as_2d(codes_test, "codes_test"), _as_2d(factors_test, "factors_test")
        for j in range(k):
            if len(np.unique(factors[:, j])) < 2:
                continue  # a constant factor: no classifier, every axis scores 0
            for i in range(z):
                clf = svm.LinearSVC(C=0.01, class_weight="balanced")
                clf.fit(codes[:, i : i + 1], factors[:, j])
                score[i, j] = np.mean(clf.predict(codes_test[:, i : i + 1]) == factors_test[:, j])
    if z < 2:
        raise ValueError("SAP needs at least two code axes")
    top = np.sort(score, axis=0)
    return float(np.mean(top[-1] - top[-2]))


def dci_importance(
    codes: np.ndarray, factors: np.ndarray, codes_test: np.ndarray, factors_test: np.ndarray, seed: int = 0
) -> tuple[np.ndarray, float, float]:
    """(Z, K) gradient-boosted importances of every axis for every discrete factor, and the mean train
    and held-out accuracy (``disentanglement_lib``'s ``compute_importance_gbt``).

    Args:
        codes: (N, Z) codes to fit on.
        factors: (N, K) discrete factors to fit on.
        codes_test: (M, Z) held-out codes.
        factors_test: (M, K) held-out factors.
        seed: random state of the trees (scikit-learn draws feature permutations).
    """
    codes, codes_test = _as_2d(codes, "codes"), _as_2d(codes_test, "codes_test")
    factors, factors_test = _as_2d(factors, "factors"), _as_2d(factors_test, "factors_test")
    z, k = codes.shape[1], factors.shape[1]
    importance = np.zeros((z, k))
    train_acc, test_acc = [], []
    for j in range(k):
        y, y_test = factors[:, j], factors_test[:, j]
        if len(np.unique(y)) < 2:  # nothing to predict: no importance, trivially right
            train_acc.append(1.0)
            test_acc.append(float(np.mean(y_test == y[0])))
            continue
        model = ensemble.GradientBoostingClassifier(random_state=seed)
        model.fit(codes, y)
        importance[:, j] = np.abs(model.feature_importances_)
        train_acc.append(float(np.mean(model.predict(codes) == y)))
        test_acc.append(float(np.mean(model.predict(codes_test) == y_test)))
    return importance, float(np.mean(train_acc)), float(np.mean(test_acc))


def dci_from_importance(importance: np.ndarray) -> tuple[float, float]:
    """(Z, K) importances -> (disentanglement, completeness), as disentanglement_lib's ``dci.py``."""
    importance = np.asarray(importance, dtype=np.float64)
    z, k = importance.shape
    per_code = 1.0 - scipy.stats.entropy(importance.T + 1e-11, base=k) if k > 1 else np.ones(z)
    per_factor = 1.0 - scipy.stats.entropy(importance + 1e-11, base=z) if z > 1 else np.ones(k)
    weights = importance if importance.sum() > 0 else np.ones_like(importance)
    code_weight = weights.sum(axis=1) / weights.sum()
    factor_weight = weights.sum(axis=0) / weights.sum()
    return float(np.sum(per_code * code_weight)), float(np.sum(per_factor * factor_weight))


def dci(
    codes: np.ndarray, factors: np.ndarray, codes_test: np.ndarray, factors_test: np.ndarray, seed: int = 0
) -> dict[str, float]:
    """DCI disentanglement, completeness and informativeness (held-out accuracy), each in [0, 1].

    Args:
        codes: (N, Z) codes to fit the trees on.
        factors: (N, K) discrete factors (continuous ones: discretise first, see ``discrete_factors``).
        codes_test: (M, Z) held-out codes.
        factors_test: (M, K) held-out factors.
        seed: random state of the trees.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> f = rng.integers(0, 2, size=(400, 2))
        >>> c = np.c_[f + 0.1 * rng.normal(size=(400, 2)), rng.normal(size=400)]
        >>> {k: round(v, 1) for k, v in dci(c[:300], f[:300], c[300:], f[300:]).items()}
        {'disentanglement': 1.0, 'completeness': 1.0, 'informativeness': 1.0}
    """
    importance, _, test_acc = dci_importance(codes, factors, codes_test, factors_test, seed)
    d, c = dci_from_importance(importance)
    return {"disentanglement": d, "completeness": c, "informativeness": test_acc}


def aligned_information(
    codes: np.ndarray, factors: np.ndarray, axes: list[int], num_bins: int = NUM_BINS, permutations: int = 100, seed: int = 0
) -> np.ndarray:
    """(K, K) MI*(c_a; v_j) of the axis tied to factor k (a = ``axes[k]``) with every factor j, where
    MI* is the mutual information minus its mean over ``permutations`` shuffles of the factor (its
    value by chance), floored at 0 (``permutations`` 0: the plug-in estimate, uncorrected).

    Example:
        >>> rng = np.random.default_rng(0)
        >>> f = rng.integers(0, 2, size=(1000, 2)).astype(float)
        >>> (aligned_information(np.c_[f[:, 0], f[:, 1]], f, [0, 1]) > 0.5).astype(int)
        array([[1, 0],
               [0, 1]])
    """
    codes_d = histogram_discretize(_as_2d(codes, "codes"), num_bins)
    factors_d = discrete_factors(factors, num_bins)
    if len(axes) != factors_d.shape[1] or any(not 0 <= a < codes_d.shape[1] for a in axes):
        raise ValueError(f"axes {list(axes)} must name one code axis (of {codes_d.shape[1]}) per factor ({factors_d.shape[1]})")
    codes_d = codes_d[:, list(axes)]  # (N, K): only the aligned axes are needed
    m = mutual_information(codes_d, factors_d)  # (K, K): aligned axis of factor k x factor j
    if permutations > 0:
        rng = np.random.default_rng(seed)
        chance = np.mean([mutual_information(codes_d, factors_d[rng.permutation(len(factors_d))]) for _ in range(permutations)], axis=0)
        m = np.clip(m - chance, 0.0, None)
    return m


def axis_purity(
    codes: np.ndarray, factors: np.ndarray, axes: list[int], num_bins: int = NUM_BINS, permutations: int = 100, seed: int = 0
) -> np.ndarray:
    """(K,) for factor k, MI*(c_a; v_k) / sum_j MI*(c_a; v_j) with a = ``axes[k]``, the axis tied to it,
    where MI* is the mutual information minus its mean over ``permutations`` shuffles of the factor
    (its value by chance), floored at 0 (:func:`aligned_information`).

    1 means the aligned axis carries information about its own factor only; 1/K that it is as
    informative about every factor. NaN where the axis carries no information beyond chance.

    Args:
        codes: (N, Z) latent codes.
        factors: (N, K) ground-truth factors (discretised as in :func:`mig`).
        axes: the code axis tied to each factor (a task schema's group axes).
        num_bins: histogram bins per code axis.
        permutations: shuffles that estimate the chance level (0: the plug-in estimate, uncorrected).
        seed: seed of the shuffles.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> f = rng.integers(0, 2, size=(1000, 2)).astype(float)
        >>> axis_purity(np.c_[f[:, 0], f[:, 0] + f[:, 1]], f, [0, 1]).round(2)
        array([1. , 0.5])
    """
    m = aligned_information(codes, factors, axes, num_bins, permutations, seed)
    out = np.full(len(axes), np.nan)
    for k in range(len(axes)):
        total = m[k].sum()
        if total > 1e-12:
            out[k] = m[k, k] / total
    return out


def disentanglement_scores(
    codes: np.ndarray, factors: np.ndarray, codes_fit: np.ndarray, factors_fit: np.ndarray, axes: list[int], seed: int = 0
) -> dict:
    """Every score of this module for one model, for discrete factors (e.g. the true label of every
    concept group): MIG on the held-out codes; axis purity on all of them (held-out and fit: a
    property of the encoder, and 50 held-out demonstrations alone leave it noisy); SAP (one-axis
    linear SVMs) and DCI (gradient-boosted trees) fitted on ``codes_fit`` and scored on the held-out codes.

    Args:
        codes: (N, Z) held-out codes.
        factors: (N, K) their ground-truth discrete factors.
        codes_fit: (M, Z) codes the DCI trees are fitted on (e.g. the train demonstrations).
        factors_fit: (M, K) their factors.
        axes: the axis tied to each factor.
        seed: random state of the trees.

    Returns:
        ``{"mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness",
        "axis_purity": (K,) array}``.
    """
    both = discrete_factors(np.concatenate([factors_fit, factors]))  # one discretisation for both sets
    fit_d, test_d = both[: len(factors_fit)], both[len(factors_fit) :]
    scores = dci(codes_fit, fit_d, codes, test_d, seed)
    return {
        "mig": mig(codes, factors),
        "sap": sap(codes_fit, fit_d, codes, test_d, continuous=False),
        "dci_disentanglement": scores["disentanglement"],
        "dci_completeness": scores["completeness"],
        "dci_informativeness": scores["informativeness"],
        "axis_purity": axis_purity(np.concatenate([codes_fit, codes]), np.concatenate([factors_fit, factors]), axes, seed=seed),
    }
