"""The mixture sampler with its tuples' members weighted by the model's own label heads: a prototype.

The ``mixture`` sampler (:mod:`weaklfd.label_mixtures`) weights a tuple of one demonstration per specified
label by how well their codes agree on the specified axes, and draws around the tuple's centre, the mean
of its members' codes on every axis. On the default build the winning tuple of press10 seed 1's
`hard short slow` is a hard demonstration and two soft `short`/`slow` ones (mixture_tuples_press10.txt):
the centre's force coordinate is the mean of one hard and two soft codes, and is decoded soft. Here each
member n of a tuple for the specification {(j, l_j)} also carries
    own:  p_j(l_j | m_n) for its own label only (is the code where the model puts its label?), or
    all:  prod_j p_j(l_j | m_n) over every specified group (does the model read the whole specification
          in the member's code, e.g. a `short` demonstration that is also hard and slow?),
    all xL: the same raised to the power L (the kernels are narrow, h = 0.1: the agreement term's log
          weights span hundreds, the heads' a few units),
with p_j the model's head for group j (it reads only group j's axis). The tuple's weight is the mixture's
weight times the product over its members. Judged in the 5 held-out scenes, N draws each.
A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/mixture_member_heads.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import load, run, share_in_scenes  # beside this script
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

N = 100
MODES = ("mixture", "own", "all", "all x10", "all x100")



def member_log_weights(module, codes: torch.Tensor, spec: dict[int, int], mode: str) -> torch.Tensor:
    """(N, K) log weight of every demonstration as the member of each specified group (sorted)."""
    groups = sorted(spec)
    log_p = [torch.log_softmax(logits, -1) for logits in module.heads(codes)]  # one (N, L_j) per group
    out = torch.zeros(len(codes), len(groups), dtype=codes.dtype)
    name, _, scale = mode.partition(" x")
    for k, j in enumerate(groups):
        if name == "own":
            out[:, k] = log_p[j][:, spec[j]]
        elif name == "all":
            out[:, k] = sum(log_p[g][:, spec[g]] for g in groups)
    return out * float(scale or 1)


def draw(module, spec: dict[int, int], mode: str, n: int, generator: torch.Generator) -> torch.Tensor:
    """(n, Z) latents: LabelMixtures.sample with the members' head weights multiplied into the tuples'."""
    mix = module.label_mixtures
    groups = sorted(spec)
    members = [mix.members(j, spec[j]) for j in groups]
    index = torch.tensor(list(itertools.product(*[m.tolist() for m in members])))  # (M, K)
    codes = mix.codes[index]
    precision = mix.precisions(groups)
    centres = (precision * codes).sum(1) / precision.sum(0)
    axes = [mix.group_axes[j] for j in groups]
    disagreement = (precision[:, axes] * (codes[..., axes] - centres[:, None, axes]).pow(2)).sum((1, 2))
    extra = member_log_weights(module, mix.codes, spec, mode)[index, torch.arange(len(groups))].sum(1)  # (M,)
    weights = torch.softmax(-0.5 * disagreement + extra, 0)
    pick = torch.multinomial(weights, n, replacement=True, generator=generator)
    width = precision.sum(0).rsqrt()
    return centres[pick] + width * torch.randn(n, codes.shape[-1], generator=generator, dtype=codes.dtype)


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    gen = torch.Generator().manual_seed(0)
    singles = [{j: l} for j in composed for l in range(len(s.groups[j].labels))]
    comps = [dict(zip(composed, labs)) for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in composed))]
    print(f"== {ckpt}\n  {'specification':16s} " + " ".join(f"{mode:>7s}" for mode in MODES))
    for block in (singles, comps):
        res = []
        for spec in block:
            row = [share_in_scenes(m, lab, scenes, lambda: draw(m, spec, mode, N, gen), spec) for mode in MODES]
            res.append(row)
            words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
            print(f"  {words:16s} " + " ".join(f"{v:7.2f}" for v in row))
        print(f"  {'mean':16s} " + " ".join(f"{v:7.2f}" for v in np.mean(res, 0)), flush=True)


if __name__ == "__main__":
    run(diagnose, __doc__)
