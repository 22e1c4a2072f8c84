"""The composition samplers beside Algorithm 2: the aggregate-posterior conditional and the product."""

from __future__ import annotations

import pytest
import torch

from weaklfd.conditioning import (
    LabelGaussians, aggregate_gaussian, sample_conditional, sample_marginal_product, sample_product, sample_single,
)


def _gaussians(seed: int = 0) -> LabelGaussians:
    gen = torch.Generator().manual_seed(seed)
    means = torch.randn(3, 2, 4, generator=gen, dtype=torch.float64)
    a = torch.randn(3, 2, 4, 4, generator=gen, dtype=torch.float64)
    covs = a @ a.transpose(-1, -2) / 4 + 0.1 * torch.eye(4, dtype=torch.float64)
    return LabelGaussians(means, covs, torch.tensor([[10.0, 30.0], [20.0, 20.0], [5.0, 35.0]], dtype=torch.float64), (2, 2, 2), (0, 1, 2))


def test_aggregate_gaussian_is_the_moment_match_of_the_weighted_mixture():
    g = _gaussians()
    mean, cov = aggregate_gaussian(g)
    gen = torch.Generator().manual_seed(1)
    draws = []
    for j in range(3):
        for l in range(2):  # a draw count proportional to each label's weight
            draws.append(sample_single(g, j, l, int(g.counts[j, l]) * 400, gen))
    x = torch.cat(draws)
    assert torch.allclose(mean, x.mean(0), atol=0.03)
    assert torch.allclose(cov, torch.cov(x.T), atol=0.06)


def test_conditional_keeps_the_specified_marginals_and_conditions_the_rest():
    g = _gaussians()
    spec = {0: 1, 2: 0}
    c = sample_conditional(g, spec, 40000, torch.Generator().manual_seed(0))
    for j, l in spec.items():
        a = g.group_axes[j]
        assert float(c[:, a].mean()) == pytest.approx(float(g.means[j, l, a]), abs=0.03)
        assert float(c[:, a].var()) == pytest.approx(float(g.covariances[j, l, a, a]), rel=0.05)
    # the free axes follow the aggregate's regression on the specified ones
    mean, cov = aggregate_gaussian(g)
    s, r = [0, 2], [1, 3]
    gain = torch.linalg.solve(cov[s][:, s], cov[s][:, r]).T  # (R, S)
    pred = mean[r] + (c[:, s] - mean[s]) @ gain.T
    assert torch.allclose((c[:, r] - pred).mean(0), torch.zeros(2, dtype=torch.float64), atol=0.03)


def test_product_of_gaussians_matches_the_closed_form_and_one_label_is_algorithm_1():
    g = _gaussians()
    c = sample_product(g, {0: 0, 1: 1}, 60000, torch.Generator().manual_seed(0))
    p0, p1 = torch.linalg.inv(g.covariances[0, 0]), torch.linalg.inv(g.covariances[1, 1])
    cov = torch.linalg.inv(p0 + p1)
    mean = cov @ (p0 @ g.means[0, 0] + p1 @ g.means[1, 1])
    assert torch.allclose(c.mean(0), mean, atol=0.03)
    assert torch.allclose(torch.cov(c.T), cov, atol=0.03)
    one = sample_product(g, {2: 1}, 60000, torch.Generator().manual_seed(0))
    assert torch.allclose(one.mean(0), g.means[2, 1], atol=0.03)


def test_the_marginal_product_lets_each_label_alone_speak_for_its_own_axis():
    # axis 0: group 0, axis 1: group 1, axis 2: free. The group-0 label's demonstrations happened to sit sharply
    # at -5 on group 1's axis; the group-1 label asks for +2 there, broadly.
    means = torch.tensor([[[1.0, -5.0, 0.5], [0.0, 0.0, 0.0]], [[0.0, 2.0, -0.5], [0.0, 0.0, 0.0]]], dtype=torch.float64)
    covs = torch.stack([torch.diag(torch.tensor(d, dtype=torch.float64)) for d in
                        ([0.2, 0.01, 1.0], [1.0, 1.0, 1.0], [1.0, 0.5, 1.0], [1.0, 1.0, 1.0])]).reshape(2, 2, 3, 3)
    g = LabelGaussians(means, covs, torch.full((2, 2), 10.0, dtype=torch.float64), (2, 2), (0, 1))
    spec = {0: 0, 1: 0}
    product = sample_product(g, spec, 40000, torch.Generator().manual_seed(0))
    assert float(product[:, 1].mean()) < -4.5  # the product: group 0's label overrules group 1's on its own axis
    c = sample_marginal_product(g, spec, 40000, torch.Generator().manual_seed(0))
    assert float(c[:, 0].mean()) == pytest.approx(1.0, abs=0.02) and float(c[:, 0].var()) == pytest.approx(0.2, rel=0.05)
    assert float(c[:, 1].mean()) == pytest.approx(2.0, abs=0.02) and float(c[:, 1].var()) == pytest.approx(0.5, rel=0.05)
    assert float(c[:, 2].mean()) == pytest.approx(0.0, abs=0.02)  # the free axis: both labels' precisions (1 and 1)
    assert float(c[:, 2].var()) == pytest.approx(0.5, rel=0.05)
    one = sample_marginal_product(_gaussians(), {2: 1}, 60000, torch.Generator().manual_seed(0))
    assert torch.allclose(one.mean(0), _gaussians().means[2, 1], atol=0.03)  # one label: Algorithm 1


@pytest.mark.parametrize("sampler", [sample_conditional, sample_product, sample_marginal_product])
def test_samplers_refuse_unknown_labels_and_are_reproducible(sampler):
    g = _gaussians()
    with pytest.raises(ValueError, match="label index 2 out of range"):
        sampler(g, {0: 2}, 3)
    a = sampler(g, {0: 1, 1: 0}, 5, torch.Generator().manual_seed(3))
    b = sampler(g, {1: 0, 0: 1}, 5, torch.Generator().manual_seed(3))
    assert torch.equal(a, b)  # dict order does not change the stream


def _every_sampler(g: LabelGaussians, spec: dict[int, int], n: int, seed: int, spread: float) -> dict[str, torch.Tensor]:
    from weaklfd.conditioning import sample_composition, standard_normal_prior

    gen = lambda: torch.Generator().manual_seed(seed)  # noqa: E731
    return {
        "single": sample_single(g, 0, 1, n, gen(), spread),
        "paper": sample_composition(g, spec, n, standard_normal_prior(g.latent_dim), gen(), spread),
        "conditional": sample_conditional(g, spec, n, gen(), spread),
        "product": sample_product(g, spec, n, gen(), spread),
        "marginal": sample_marginal_product(g, spec, n, gen(), spread),
    }


def test_spread_scales_every_draw_about_its_mean_and_one_is_the_default():
    g = _gaussians()
    spec = {0: 1, 1: 0}
    full = _every_sampler(g, spec, 4000, 3, 1.0)
    half = _every_sampler(g, spec, 4000, 3, 0.5)
    none = _every_sampler(g, spec, 5, 3, 0.0)
    assert torch.equal(full["single"], sample_single(g, 0, 1, 4000, torch.Generator().manual_seed(3)))  # 1: unchanged
    assert torch.allclose(none["single"], g.means[0, 1].expand(5, -1))  # 0: the label's mean, every draw
    for name in ("single", "paper", "conditional", "product", "marginal"):  # the same noise, half the deviation from the mean
        mean = none[name][:1]
        if name == "paper":
            assert torch.allclose(half[name][:, :2] - mean[:, :2], 0.5 * (full[name][:, :2] - mean[:, :2])), name
            continue
        assert torch.allclose(none[name], mean.expand(5, -1)), name
        assert torch.allclose(half[name] - mean, 0.5 * (full[name] - mean)), name
    specified = [g.group_axes[j] for j in spec]
    others = [a for a in range(g.latent_dim) if a not in specified]
    assert torch.allclose(none["paper"][:, specified], torch.stack([g.means[j, l, g.group_axes[j]] for j, l in spec.items()]).expand(5, -1))
    assert none["paper"][:, others].std(0).min() > 0.1  # Algorithm 2's prior draws are not scaled


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), "soft", True])
def test_a_bad_spread_is_refused_in_one_line(bad):
    from weaklfd.conditioning import SamplerError, check_spread

    with pytest.raises(SamplerError, match="--spread must be a"):
        check_spread(bad, "--spread")


def test_emphasis_shifts_only_the_specified_axes_away_from_the_group_midpoint():
    from weaklfd.conditioning import sample_composition, standard_normal_prior

    g = _gaussians()
    spec = {0: 1, 2: 0}
    gen = lambda: torch.Generator().manual_seed(5)  # noqa: E731
    shift = torch.zeros(g.latent_dim, dtype=torch.float64)
    for j, l in spec.items():  # half the label's distance from its group's midpoint, on the group's axis
        a = g.group_axes[j]
        shift[a] = 0.5 * (g.means[j, l, a] - g.means[j, :2, a].mean())
    assert torch.allclose(g.emphasis_shift(spec, 1.5), shift) and shift.count_nonzero() == 2
    prior = standard_normal_prior(g.latent_dim)
    single_shift = torch.zeros_like(shift)
    single_shift[0] = shift[0]  # one label: only its own axis
    for name, draw, expected in (
        ("product", lambda e: sample_product(g, spec, 50, gen(), emphasis=e), shift),
        ("marginal", lambda e: sample_marginal_product(g, spec, 50, gen(), emphasis=e), shift),
        ("paper", lambda e: sample_composition(g, spec, 50, prior, gen(), emphasis=e), shift),
        ("single", lambda e: sample_single(g, 0, 1, 50, gen(), emphasis=e), single_shift),
    ):
        moved = draw(1.5) - draw(1.0)  # the same noise, so the whole difference is the shift
        assert torch.allclose(moved, expected.expand(50, -1)), name
    # the conditional moves the specified values and lets the free axes follow them
    base, moved = (sample_conditional(g, spec, 50, gen(), emphasis=e) for e in (1.0, 1.5))
    mean, cov = aggregate_gaussian(g)
    s, r = [0, 2], [1, 3]
    gain = torch.linalg.solve(cov[s][:, s], cov[s][:, r]).T
    assert torch.allclose((moved - base)[:, s], shift[s].expand(50, -1))
    assert torch.allclose((moved - base)[:, r], (shift[s] @ gain.T).expand(50, -1))


def test_an_emphasis_per_group_pushes_only_the_groups_it_names():
    g = _gaussians()
    spec = {0: 1, 1: 0}
    both = g.emphasis_shift(spec, 1.5)
    only_one = g.emphasis_shift(spec, {1: 1.5})
    a0, a1 = g.group_axes[0], g.group_axes[1]
    assert float(only_one[a0]) == 0.0 and torch.allclose(only_one[a1], both[a1]) and float(both[a0]) != 0.0
    gen = lambda: torch.Generator().manual_seed(4)  # noqa: E731
    assert torch.equal(sample_marginal_product(g, spec, 5, gen(), emphasis={}), sample_marginal_product(g, spec, 5, gen()))


def test_the_default_emphasis_pushes_the_how_groups_of_both_tasks_and_never_where():
    from weaklfd.conditioning import drawn_emphasis, group_emphasis
    from weaklfd.schema import task_schema

    dabbing, pouring = task_schema("dabbing").groups, task_schema("pouring").groups
    assert group_emphasis(dabbing, {0: 1, 1: 0, 2: 1, 3: 0, 4: 1}, 1.25) == {2: 1.25, 3: 1.25, 4: 1.25}  # not left / front
    assert group_emphasis(pouring, {0: 1, 1: 1, 2: 0}, 1.25) == {2: 1.25}  # the amount: never the cup, nor the side (two motions on one axis)
    assert group_emphasis(pouring, {1: 1}, 1.5) == {}
    assert group_emphasis(pouring, {0: 0}, 1.25) == {}
    assert drawn_emphasis(pouring, 1.25) == drawn_emphasis(dabbing, 1.25) == 1.25


def test_emphasis_one_is_the_paper_and_zero_is_the_midpoint():
    g = _gaussians()
    assert torch.equal(sample_product(g, {0: 1, 1: 0}, 7, torch.Generator().manual_seed(2), emphasis=1.0),
                       sample_product(g, {0: 1, 1: 0}, 7, torch.Generator().manual_seed(2)))
    c = sample_single(g, 1, 0, 3, torch.Generator().manual_seed(2), spread=0.0, emphasis=0.0)
    assert torch.allclose(c[:, 1], g.means[1, :2, 1].mean().expand(3))  # the label's axis at its group's midpoint


@pytest.mark.parametrize("bad", [-1, float("nan"), "loud"])
def test_a_bad_emphasis_is_refused_in_one_line(bad):
    from weaklfd.conditioning import SamplerError, check_emphasis

    with pytest.raises(SamplerError, match="--emphasis must be a"):
        check_emphasis(bad, "--emphasis")


def test_changed_draws_names_only_the_settings_that_are_not_the_paper_s():
    from weaklfd.conditioning import PAPER_DRAWS, changed_draws

    assert changed_draws({}) == {} and changed_draws(dict(PAPER_DRAWS)) == {}  # missing counts as the paper's
    assert changed_draws({"num": 200, "emphasis": 1.5, "spread": 1.0}) == {"emphasis": 1.5}
    assert list(changed_draws({"emphasis": 2.0, "spread": 0.5})) == ["spread", "emphasis"]  # PAPER_DRAWS' order


def test_pouring_draws_at_its_own_default_emphasis():
    """Pouring's default emphasis (1.5, its amount only) is what its model draws at unless told; dabbing's stays 1.25."""
    from weaklfd.conditioning import DEFAULT_EMPHASIS, default_emphasis
    from weaklfd.module import WeakLabelModule

    assert default_emphasis("pouring") == 1.5 and default_emphasis("dabbing") == DEFAULT_EMPHASIS == 1.25
    net = WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2]).net
    net.gauss_counts.fill_(1.0)  # as if fitted, to reach the sampler
    net.gauss_means.copy_(torch.randn(net.gauss_means.shape, generator=torch.Generator().manual_seed(0)))
    image, spec = torch.rand(3, 128, 128), {0: 1, 1: 1, 2: 0}
    draw = lambda **kw: net.generate(image, spec, n=4, seed=3, sampler="product", **kw)["c"]  # noqa: E731
    torch.testing.assert_close(draw(), draw(emphasis=1.5))
    assert not torch.allclose(draw(), draw(emphasis=1.25))
