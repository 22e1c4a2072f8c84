"""The mixture sampler: each label a mixture over its demonstrations' codes, compositions over tuples that agree."""

from __future__ import annotations

import pytest
import torch

from weaklfd.label_mixtures import LabelMixtures

# three groups on axes 0, 1, 2 of a 4-d code; demonstrations carry one group's label each
CODES = torch.tensor([
    # group 0 (force-like), label 0: codes at -1 on axis 0; label 1 at +1
    [-1.0, 0.9, 0.0, 0.3], [-1.0, -0.9, 0.1, -0.2], [1.0, 1.0, 0.0, 0.1], [1.0, -1.0, 0.0, 0.0],
    # group 1, label 0 (axis 1 at -1): one of them is +1 on axis 0, the other -1; label 1 (axis 1 at +1)
    [1.0, -1.0, 0.0, 0.5], [-1.0, -1.0, 0.0, -0.5], [0.0, 1.0, 0.0, 0.0],
    # group 2, both labels
    [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 1.0, 0.0],
])
LABELS = torch.tensor([[0, -1, -1], [0, -1, -1], [1, -1, -1], [1, -1, -1],
                       [-1, 0, -1], [-1, 0, -1], [-1, 1, -1], [-1, -1, 0], [-1, -1, 1]])


def _mixtures(**kw) -> LabelMixtures:
    return LabelMixtures(CODES, LABELS, (2, 2, 2), (0, 1, 2), **kw)


def _every_tuple(m: LabelMixtures) -> LabelMixtures:
    """``m`` with every demonstration of each asked label in its tuples, as if every one read as the whole composition."""
    m.agreeing_members = lambda spec: [m.members(j, spec[j]) for j in sorted(spec)]
    return m


def test_one_label_is_drawn_around_its_own_demonstrations():
    m = _mixtures()
    draws = m.sample({0: 1}, 4000, torch.Generator().manual_seed(0))
    assert torch.allclose(draws[:, 0], torch.ones(4000), atol=0.1 * 5 * float(m.scale[0]))  # around +1 on axis 0
    near = torch.cdist(draws, CODES[[2, 3]]).amin(1)  # every draw near one of the label's two codes
    assert float(near.max()) < 5 * 0.1 * float(m.scale.max()) * 2
    assert 0.4 < float((draws[:, 1] > 0).float().mean()) < 0.6  # both demonstrations, equally
    centres = m.sample({0: 1}, 10, torch.Generator().manual_seed(0), spread=0.0)
    assert all(any(torch.allclose(c, CODES[k]) for k in (2, 3)) for c in centres)


def test_a_composition_keeps_the_tuples_that_agree_on_the_specified_axes():
    m = _every_tuple(_mixtures(bandwidth=2.0))  # wide kernels: tuples that disagree keep some weight
    weights, centres = m.tuples({0: 1, 1: 0})
    assert len(weights) == 2 * 2 and float(weights.sum()) == pytest.approx(1.0)
    best = centres[weights.argmax()]
    assert float(best[0]) == pytest.approx(1.0) and float(best[1]) == pytest.approx(-1.0)  # tuple (3, 4)


def test_a_composition_draws_on_the_demonstrations_that_read_as_every_asked_label():
    m = _mixtures()
    # label 1 of group 0 (axis 0 at +1) with label 0 of group 1 (axis 1 at -1): of 2 and 3, only 3 is also -1 on
    # axis 1; of 4 and 5, only 4 is also +1 on axis 0
    assert m.reads(0, 1).tolist() == [False, False, True, True, True, False, False, False, False]
    assert [t.tolist() for t in m.agreeing_members({0: 1, 1: 0})] == [[3], [4]]
    weights, centres = m.tuples({0: 1, 1: 0})
    assert len(weights) == 1 and torch.allclose(centres[0], (CODES[3] + CODES[4]) / 2)
    draws = m.sample({0: 1, 1: 0}, 2000, torch.Generator().manual_seed(1))
    assert float((draws[:, 0] > 0.5).float().mean()) > 0.99  # the product of the Gaussians would pull axis 0 to ~0.5
    assert m.effective_tuples({0: 1, 1: 0}) == pytest.approx(1.0)


def test_a_label_none_of_whose_demonstrations_agrees_keeps_them_all():
    codes = torch.tensor([[-1.0, 1.0], [-1.2, 1.1], [1.0, -1.05], [1.2, -1.0],  # group 0 on axis 0
                          [-1.1, -1.0], [-1.0, -1.1], [-1.1, 1.0], [-1.0, 1.2]])  # group 1 on axis 1, all at -1 on axis 0
    labels = torch.tensor([[0, -1], [0, -1], [1, -1], [1, -1], [-1, 0], [-1, 0], [-1, 1], [-1, 1]])
    m = LabelMixtures(codes, labels, (2, 2), (0, 1))
    assert [t.tolist() for t in m.agreeing_members({0: 1, 1: 0})] == [[2, 3], [4, 5]]  # 2, 3 agree; 4, 5 read as label 0 of group 0
    assert [t.tolist() for t in m.agreeing_members({0: 0, 1: 0})] == [[0, 1], [4, 5]]  # 0, 1 read as label 1 of group 1


def test_emphasis_shifts_the_specified_axes_and_the_draws_are_reproducible():
    m = _mixtures()
    base = m.sample({0: 1}, 50, torch.Generator().manual_seed(2), spread=0.0)
    pushed = m.sample({0: 1}, 50, torch.Generator().manual_seed(2), spread=0.0, emphasis=1.5)
    assert torch.allclose(pushed - base, torch.tensor([0.5, 0.0, 0.0, 0.0]).expand(50, 4))  # half the way to the midpoint, further out
    again = m.sample({0: 1}, 50, torch.Generator().manual_seed(2), spread=0.0)
    assert torch.equal(base, again)


@pytest.mark.parametrize("spec, match", [({5: 0}, "unknown label"), ({0: 2}, "unknown label"), ({}, "at least one label")])
def test_bad_specifications_are_refused(spec, match):
    with pytest.raises(ValueError, match=match):
        _mixtures().sample(spec, 3)


def test_a_label_without_demonstrations_and_malformed_inputs_are_refused():
    labels = LABELS.clone()
    labels[labels[:, 2] == 1, 2] = -1
    with pytest.raises(ValueError, match="no demonstration is labelled 1 in group 2"):
        LabelMixtures(CODES, labels, (2, 2, 2), (0, 1, 2)).sample({2: 1}, 3)
    with pytest.raises(ValueError, match="should be"):
        LabelMixtures(CODES, LABELS[:, :2], (2, 2, 2), (0, 1, 2))
    with pytest.raises(ValueError, match="bandwidth"):
        _mixtures(bandwidth=0.0)


def test_the_module_keeps_the_codes_in_its_state_and_loads_states_saved_without_them():
    from weaklfd.errors import WeakLFDError
    from weaklfd.module import WeakLabelModule

    module = WeakLabelModule().net
    module.gauss_counts.fill_(1.0)  # as if fitted, to reach the sampler
    assert not module.has_demo_codes
    with pytest.raises(WeakLFDError, match="keeps no demonstration codes"):  # one line from the CLI
        module.generate(torch.rand(3, 128, 128), {2: 1, 3: 0}, n=2, sampler="mixture")
    codes, labels = torch.randn(7, 8), torch.full((7, 5), -1, dtype=torch.long)
    labels[torch.arange(7), torch.arange(7) % 5] = torch.arange(7) % 2
    module.set_demo_codes(codes, labels)
    state = module.state_dict()
    fresh = WeakLabelModule().net
    fresh.load_state_dict(state)  # the buffers take the stored size
    assert torch.equal(fresh.demo_codes, codes) and torch.equal(fresh.demo_labels, labels)
    old = {k: v for k, v in state.items() if k not in ("demo_codes", "demo_labels")}
    older = WeakLabelModule().net
    older.load_state_dict(old)  # strict, yet a state from before the codes loads
    assert not older.has_demo_codes


def test_the_label_gaussian_callback_stores_each_demonstration_s_code_and_labels():
    from datamodules.demos import DemoDataset
    from weaklfd.callbacks import LabelGaussianCallback
    from weaklfd.module import WeakLabelModule

    torch.manual_seed(0)
    module = WeakLabelModule()
    n = 10
    labels = torch.full((n, 5), -1, dtype=torch.long)
    labels[torch.arange(n), torch.arange(n) // 2] = torch.arange(n) % 2  # every label of every group once
    demos = DemoDataset(torch.randint(0, 255, (n, 3, 128, 128), dtype=torch.uint8), torch.rand(n, 240, 14) * 2 - 1, labels,
                        torch.full((n,), 240), torch.arange(n))
    LabelGaussianCallback(samples=4).fit(module, demos)
    assert module.net.demo_codes.shape == (n, 8) and torch.equal(module.net.demo_labels, labels)
    with torch.no_grad():  # each code is the posterior's centre (its mean, for the VAE), not a mean of the 4 draws
        _, mean, _ = module.net.eval().encode(demos.images.float() / 255.0, demos.trajectories)
    assert torch.allclose(module.net.demo_codes, mean, atol=1e-5)
    out = module.net.generate(torch.rand(3, 128, 128), {2: 1, 3: 0}, n=5, sampler="mixture")
    assert out["c"].shape == (5, 8) and out["positions"].shape == (5, 240, 7)


def test_a_study_pools_the_mixture_only_where_every_run_has_it():
    from weaklfd.study import DIS_KEYS, pool_runs

    def run(with_mixture: bool) -> dict:
        acc = {"acc_mean": 0.5, "acc_std": 0.0, "acc_per_scene": [0.5, 0.5], "mae": None}
        samplers = ("paper", "conditional", "product") + (("mixture",) if with_mixture else ())
        return {
            "single": {"soft": acc}, "composition": {"soft short slow": acc},
            "composition_by_sampler": {s: {"soft short slow": acc} for s in samplers},
            "single_by_sampler": {"mixture": {"soft": acc}} if with_mixture else {},
            "disentanglement": {**{k: 0.1 for k in DIS_KEYS}, "axis_purity": {"force": 0.5}}, "reconstruction_mse": 0.03,
        }

    both = pool_runs([run(True), run(True)])
    assert set(both["composition_by_sampler"]) == {"paper", "conditional", "product", "mixture"}
    assert both["single_by_sampler"]["mixture"]["soft"]["n"] == 4
    mixed = pool_runs([run(True), run(False)])  # a run evaluated before the mixture sampler
    assert set(mixed["composition_by_sampler"]) == {"paper", "conditional", "product"} and mixed["single_by_sampler"] == {}


def test_a_wider_other_bandwidth_lets_each_label_decide_its_own_axis():
    wide = _every_tuple(_mixtures(other_bandwidth=100.0))
    weights, centres = wide.tuples({0: 1, 1: 0})
    assert wide.effective_tuples({0: 1, 1: 0}) > 3.9  # every tuple agrees well enough now
    for centre in centres:  # axis 0 from the group-0 demonstration (+1), axis 1 from the group-1 one (-1)
        assert float(centre[0]) == pytest.approx(1.0, abs=1e-3) and float(centre[1]) == pytest.approx(-1.0, abs=1e-3)


def test_pouring_draws_with_the_mixture_unless_the_model_keeps_no_codes():
    """Pouring's default sampler is the mixture (one Gaussian per label averages the two sideways motions); a model
    without demonstration codes falls back to `marginal`, and dabbing keeps `marginal`."""
    from weaklfd.module import WeakLabelModule

    net = WeakLabelModule(task="pouring", group_sizes=[2, 2, 2], group_axes=[0, 1, 2]).net
    net.gauss_counts.fill_(1.0)  # as if fitted, to reach the sampler
    image, spec = torch.rand(3, 128, 128), {0: 1, 1: 1, 2: 0}
    assert net.default_sampler == "marginal"  # no codes yet
    torch.testing.assert_close(net.generate(image, spec, n=3)["c"], net.generate(image, spec, n=3, sampler="marginal")["c"])
    codes, labels = torch.randn(8, 8), torch.stack([torch.arange(8) % 2, (torch.arange(8) // 2) % 2, (torch.arange(8) // 4) % 2], 1)
    net.set_demo_codes(codes, labels)
    assert net.default_sampler == "mixture"
    drawn = net.generate(image, spec, n=3)["c"]
    torch.testing.assert_close(drawn, net.generate(image, spec, n=3, sampler="mixture")["c"])
    assert not torch.allclose(drawn, net.generate(image, spec, n=3, sampler="marginal")["c"])
    assert WeakLabelModule().net.default_sampler == "marginal"
