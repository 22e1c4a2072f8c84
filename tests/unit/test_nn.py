"""Network components and loss terms against analytic cases."""

from __future__ import annotations

import math

import pytest
import torch

from weaklfd.nn import AdversarialUniform, GaussianKL, GumbelSoftmaxGroups, ImageEncoder, LabelHeads, PosteriorMLP, TCNDecoder, TrajectoryEncoder
from weaklfd.nn.heads import masked_cross_entropy
from weaklfd.nn.regularizers import gaussian_kl

SIZES, AXES = [2, 2, 2, 2, 2], [0, 1, 2, 3, 4]


def test_shapes_follow_the_architecture_table():
    assert ImageEncoder()(torch.rand(3, 3, 128, 128)).shape == (3, 4)
    assert TrajectoryEncoder()(torch.rand(3, 240, 14)).shape == (3, 32)
    mean, logvar = PosteriorMLP()(torch.rand(3, 36))
    assert mean.shape == logvar.shape == (3, 8)
    assert TCNDecoder()(torch.rand(3, 12)).shape == (3, 240, 14)


def test_tcn_is_causal_in_time():
    """Changing the code only changes outputs through the tiled input, and the time channel makes
    the output differ along time even for a constant code."""
    dec = TCNDecoder().eval()
    out = dec(torch.zeros(1, 12))
    assert not torch.allclose(out[0, 0], out[0, -1])
    # causality: a block's output at step t depends on inputs <= t only
    block = dec.blocks[0]
    x = torch.randn(1, 13, 50)
    y = x.clone()
    y[..., 30:] += 1.0
    assert torch.allclose(block(x)[..., :30], block(y)[..., :30])


def test_kl_of_the_prior_to_itself_is_zero_and_positive_otherwise():
    assert torch.allclose(gaussian_kl(torch.zeros(4, 8), torch.zeros(4, 8)), torch.zeros(4, 8))
    # KL(N(1, 1) || N(0, 1)) = 0.5 per dimension
    assert torch.allclose(gaussian_kl(torch.ones(1, 8), torch.zeros(1, 8)).sum(), torch.tensor(4.0))
    reg = GaussianKL()
    reg.build(8, SIZES, AXES)
    assert float(reg.penalty(torch.zeros(5, 8), torch.zeros(5, 8), {})) == pytest.approx(0.0, abs=1e-7)


def test_masked_cross_entropy_ignores_missing_labels():
    logits = [torch.tensor([[2.0, 0.0], [0.0, 2.0]]), torch.tensor([[0.0, 0.0], [5.0, -5.0]])]
    labels = torch.tensor([[0, -1], [-1, 1]])
    ce_a = -torch.log_softmax(logits[0][0], -1)[0]
    ce_b = -torch.log_softmax(logits[1][1], -1)[1]
    assert torch.allclose(masked_cross_entropy(logits, labels), (ce_a + ce_b) / 2)
    # changing the logits of unlabelled entries changes nothing
    moved = [logits[0].clone(), logits[1].clone()]
    moved[0][1] = torch.tensor([-9.0, 9.0])
    moved[1][0] = torch.tensor([9.0, -9.0])
    assert torch.allclose(masked_cross_entropy(moved, labels), masked_cross_entropy(logits, labels))
    assert float(masked_cross_entropy(logits, torch.full((2, 2), -1))) == 0.0


def test_label_heads_read_only_their_axis():
    heads = LabelHeads(SIZES, AXES)
    c = torch.randn(4, 8)
    out = heads(c)
    c2 = c.clone()
    c2[:, 1:] = 0.0
    assert torch.allclose(heads(c2)[0], out[0])  # group 0 reads c_0 only


def test_aae_codes_stay_inside_the_prior_support_and_discriminator_learns():
    from weaklfd.losses import LatentRegularization
    from weaklfd.module import WeakLabelModule

    reg = AdversarialUniform()
    reg.build(8, SIZES, AXES)
    c, _ = reg.sample(torch.randn(64, 8) * 5, torch.zeros(64, 8), 0)
    assert c.abs().max() <= 1.0  # tanh may saturate to the support's edge in float32
    prior = reg.prior(1000, torch.Generator().manual_seed(0))
    assert prior.min() >= -1 and prior.max() <= 1 and prior.std() == pytest.approx(2 / math.sqrt(12), abs=0.03)
    term = WeakLabelModule(network={"regularizer": "weaklfd.nn.AdversarialUniform"}).losses["latent_regularization"]
    assert isinstance(term, LatentRegularization)
    opt = torch.optim.Adam(term.discriminator.parameters(), 1e-2)
    fake = torch.full((64, 8), 0.9)  # far from uniform: easy to tell apart
    for _ in range(100):
        loss, acc = term.discriminator_loss(fake)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert acc > 0.9


def test_gumbel_temperature_is_a_pure_annealed_function_of_the_step():
    reg = GumbelSoftmaxGroups(tau_start=1.0, tau_min=0.5, anneal_rate=1e-3)
    reg.build(8, SIZES, AXES)
    assert reg.temperature(0) == 1.0
    assert reg.temperature(500) == pytest.approx(math.exp(-0.5))
    assert reg.temperature(10**6) == 0.5
    assert reg.temperature(500) == reg.temperature(500)


def test_gumbel_axes_carry_group_codes_and_kl_is_zero_for_uniform_logits():
    reg = GumbelSoftmaxGroups(hard=True)
    reg.build(8, SIZES, AXES)
    torch.nn.init.zeros_(reg.to_logits.weight)
    torch.nn.init.zeros_(reg.to_logits.bias)
    c, extra = reg.sample(torch.zeros(16, 8), torch.zeros(16, 8), 0)
    kl = reg.penalty(torch.zeros(16, 8), torch.zeros(16, 8), extra)
    assert torch.allclose(c[:, :5].abs(), torch.ones(16, 5))  # hard one-hot embedded as -1 / +1
    assert float(kl) == pytest.approx(0.0, abs=1e-6)  # Gaussian part at the prior, uniform categorical
    assert extra["tau"] == 1.0
    prior = reg.prior(100, torch.Generator().manual_seed(0))
    assert set(prior[:, :5].flatten().tolist()) <= {-1.0, 1.0}


def test_gumbel_group_axes_logvar_cannot_overflow_the_kl():
    """The categorical axes' logvar only feeds the logits; past exp's float32 range (a GS-weak fit
    reached it at epoch 54) inf x 0 made the masked KL, and every gradient, NaN."""
    reg = GumbelSoftmaxGroups()
    reg.build(8, SIZES, AXES)
    mean = torch.zeros(4, 8, requires_grad=True)
    logvar = torch.zeros(4, 8)
    logvar[:, :5] = 200.0  # exp(200) overflows float32
    logvar.requires_grad_(True)
    c, extra = reg.sample(mean, logvar, 0, torch.Generator().manual_seed(0))
    kl = reg.penalty(mean, logvar, extra)
    assert torch.isfinite(c).all() and torch.isfinite(kl)
    (kl + c.sum()).backward()
    assert torch.isfinite(mean.grad).all() and torch.isfinite(logvar.grad).all()
    assert torch.isfinite(reg.posterior(mean.detach(), logvar.detach(), 3, 0, torch.Generator().manual_seed(0))).all()
    # finite inputs: the same KL as the Gaussian KL of the continuous axes alone
    small = torch.randn(4, 8)
    torch.nn.init.zeros_(reg.to_logits.weight)
    torch.nn.init.zeros_(reg.to_logits.bias)
    _, extra = reg.sample(mean.detach(), small, 0, torch.Generator().manual_seed(0))
    kl_uniform = reg.penalty(mean.detach(), small, extra)
    expected = 0.5 * (small[:, 5:].exp() - small[:, 5:] - 1.0).sum(-1).mean()
    assert torch.allclose(kl_uniform, expected, atol=1e-6)


def test_keypoint_encoder_finds_a_red_square():
    from weaklfd.nn.keypoints import SpatialSoftmax

    maps = torch.full((2, 1, 32, 32), -20.0)
    maps[0, 0, 8, 24] = 20.0  # row 8, column 24
    maps[1, 0, 30, 2] = 20.0
    uv = SpatialSoftmax()(maps)  # (B, 2K): u then v
    assert torch.allclose(uv[0], torch.tensor([24 / 31 * 2 - 1, 8 / 31 * 2 - 1]), atol=1e-3)
    assert torch.allclose(uv[1], torch.tensor([2 / 31 * 2 - 1, 30 / 31 * 2 - 1]), atol=1e-3)
    from weaklfd.nn.keypoints import KeypointImageEncoder

    assert KeypointImageEncoder(code_dim=4)(torch.rand(3, 3, 128, 128)).shape == (3, 4)


def test_axis_weights_scale_each_axis_kl():
    reg = GaussianKL()
    reg.build(4, [2], [0])
    mean = torch.ones(3, 4)
    kl = reg.penalty(mean, torch.zeros(3, 4), {})
    reg.set_axis_weights(torch.tensor([1.0, 10.0, 10.0, 10.0]))
    weighted = reg.penalty(mean, torch.zeros(3, 4), {})
    assert float(kl) == pytest.approx(4 * 0.5) and float(weighted) == pytest.approx(31 * 0.5)


def test_channels_last_image_encoder_computes_what_the_contiguous_one_does():
    torch.manual_seed(0)
    enc = ImageEncoder()
    assert enc.convs[0].weight.is_contiguous(memory_format=torch.channels_last)
    image = torch.rand(4, 3, 128, 128)
    fast = enc(image)
    enc.memory_format = torch.contiguous_format
    enc.convs.to(memory_format=torch.contiguous_format)
    assert enc.convs[0].weight.is_contiguous()
    torch.testing.assert_close(fast, enc(image), rtol=1e-5, atol=1e-6)
    # a state dict saved from either layout loads into the other (safetensors needs contiguous tensors)
    other = ImageEncoder()
    other.load_state_dict({k: v.contiguous() for k, v in enc.state_dict().items()})
    torch.testing.assert_close(other(image), fast, rtol=1e-5, atol=1e-6)


def test_pairwise_dependence_is_the_normalised_hsic_and_sees_a_rotation():
    from weaklfd.nn.independence import mean_dependence, pairwise_dependence

    g = torch.Generator().manual_seed(0)
    x = torch.randn(50, 2, generator=g, dtype=torch.float64)
    n = len(x)
    h = torch.eye(n, dtype=x.dtype) - 1.0 / n  # the naive form: tr(K H L H) with the centring matrix

    def gram(v):
        d2 = (v[:, None] - v[None, :]).pow(2)
        return torch.exp(-d2 / (2.0 * d2[d2 > 0].median()))

    k, l = gram(x[:, 0]), gram(x[:, 1])
    naive = torch.trace(k @ h @ l @ h) / torch.sqrt(torch.trace(k @ h @ k @ h) * torch.trace(l @ h @ l @ h))
    assert torch.allclose(pairwise_dependence(x)[0, 1], naive)
    # four clusters (two independent two-valued factors): aligned axes are independent, rotated ones are not
    f = torch.randint(0, 2, (200, 2), generator=g).double() * 2 - 1 + 0.3 * torch.randn(200, 2, generator=g, dtype=torch.float64)
    turn = torch.tensor([[math.cos(0.6), -math.sin(0.6)], [math.sin(0.6), math.cos(0.6)]], dtype=torch.float64)
    assert mean_dependence(f) < 0.02 and mean_dependence(f @ turn.T) > 0.1


@pytest.mark.parametrize("family", [GaussianKL, AdversarialUniform, GumbelSoftmaxGroups])
def test_a_demonstrations_code_is_its_posteriors_centre_where_its_draws_average_to(family):
    """The mixture sampler draws around ``code``: without the draws' noise, the value many draws average to on every
    axis of the VAE, near it for the others (the AAE's squashed and the GS's relaxed draws are not linear in it)."""
    reg = family()
    reg.build(8, SIZES, AXES)
    gen = torch.Generator().manual_seed(0)
    mean, logvar = torch.randn(4, 8, generator=gen) * 0.5, torch.full((4, 8), -1.0)
    logvar[:, 5:] = 0.0  # the free axes' posterior as wide as the prior
    code = reg.code(mean, logvar)
    assert code.shape == (4, 8)
    assert torch.equal(code, reg.code(mean, logvar))  # no noise: the same every call
    draws = reg.posterior(mean, logvar, 20000, 0, gen).mean(1)
    assert torch.allclose(draws, code, atol=0.1 if family is GaussianKL else 0.25)
    ten = reg.posterior(mean, logvar, 10, 0, gen).mean(1)  # what the mixture once drew around
    assert (ten[:, 5:] - code[:, 5:]).abs().mean() > 0.1  # 10 draws' mean sits off the centre on the free axes
    if family is GaussianKL:
        assert torch.equal(code, mean)
    if family is AdversarialUniform:
        assert code.abs().max() <= 1.0
    if family is GumbelSoftmaxGroups:  # each group's axis: its label probabilities times the label codes (-1, +1)
        probs = [lg.softmax(-1) for lg in reg._logits(mean, logvar)]
        assert torch.allclose(code[:, AXES[0]], probs[0] @ torch.tensor([-1.0, 1.0]))
        assert torch.equal(code[:, 5:], mean[:, 5:])
