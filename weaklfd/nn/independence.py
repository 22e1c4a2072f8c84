"""A dependence measure between latent axes: the normalised HSIC of every pair, with Gaussian kernels.

Used by :class:`weaklfd.losses.Independence`. The Gaussian KL of a VAE is
the same for every rotation of the code, and a weak-label head only asks its axis to separate its
labelled demonstrations, so an encoder may put a mix of force and duration on both axes and still
satisfy both heads. The demonstrators' intents are drawn independently and each is two-valued, so
only the unrotated axes are independent of each other (a rotated square of four clusters has
dependent projections): penalising the axes' dependence picks the rotation the labels name.

HSIC (Gretton et al., 2005) with the biased estimator ``tr(K H L H) / (n - 1)^2`` and normalised by
``sqrt(HSIC(a, a) HSIC(b, b))`` (the kernel-alignment form, in [0, 1]), so it does not grow with an
axis' scale. Each axis' kernel width is the median distance between its values (the median heuristic).
"""

from __future__ import annotations

import itertools

import torch


def _centred_kernel(x: torch.Tensor) -> torch.Tensor:
    """(n,) values -> (n, n) centred Gaussian Gram matrix, width the median pairwise distance."""
    d2 = (x[:, None] - x[None, :]).pow(2)
    apart = d2.detach()[d2.detach() > 0]
    width2 = apart.median() if len(apart) else torch.ones((), dtype=x.dtype)
    k = torch.exp(-d2 / (2.0 * width2))
    return k - k.mean(0, keepdim=True) - k.mean(1, keepdim=True) + k.mean()


def pairwise_dependence(codes: torch.Tensor) -> torch.Tensor:
    """(n, k) codes -> (k, k) normalised HSIC of every pair of columns (1 on the diagonal).

    Example:
        >>> g = torch.Generator().manual_seed(0)
        >>> a, b = torch.randn(200, generator=g), torch.randn(200, generator=g)
        >>> dep = pairwise_dependence(torch.stack([a, b, a.pow(2)], dim=1))
        >>> bool(dep[0, 1] < 0.05), bool(dep[0, 2] > 0.2)  # independent; dependent though uncorrelated
        (True, True)
    """
    kernels = [_centred_kernel(codes[:, j]) for j in range(codes.shape[1])]
    hsic = torch.stack([torch.stack([(ka * kb).sum() for kb in kernels]) for ka in kernels])  # tr(K H L H), both centred
    norm = hsic.diagonal().clamp(min=1e-12).sqrt()
    return hsic / (norm[:, None] * norm[None, :])


def mean_dependence(codes: torch.Tensor) -> torch.Tensor:
    """(n, k) codes -> scalar: the normalised HSIC averaged over the k (k - 1) / 2 pairs of columns."""
    k = codes.shape[1]
    dep = pairwise_dependence(codes)
    pairs = list(itertools.combinations(range(k), 2))
    return torch.stack([dep[a, b] for a, b in pairs]).mean()
