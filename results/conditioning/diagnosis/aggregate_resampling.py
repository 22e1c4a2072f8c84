"""Whether the label Gaussians or the demonstrations are what a label lacks: resampling the aggregate posterior.

For each checkpoint, the held-out accuracy of the 10 single labels and the 8 force/duration/speed
compositions (5 held-out scenes x 200 draws, judged by the heuristics, as the evaluation) for three
ways of drawing c:
- ``product``: the evaluation's default sampler (one label: its Gaussian, Algorithm 1);
- ``resample_gauss``: 20 posterior draws of every clean training demonstration (the aggregate
  posterior, on the data's own codes), resampled with weights prod_l N(c; mu_l, Sigma_l) over the
  specified labels;
- ``resample_heads``: the same pool, weighted by the label heads' prod_l p(y_j = l | c_j).
- ``oracle_demos``: the same pool restricted to the demonstrations whose simulator's hidden intents
  (``sim_label_*``, every group known) are the specified labels, uniformly: not a sampler (a model
  never sees those labels) but what replaying the right demonstrations' codes in a new scene scores.
``ess`` is the weights' effective sample size out of the pool (number of demonstrations x 20): how
many of the data's codes a draw really comes from.

    python results/conditioning/diagnosis/aggregate_resampling.py CKPT [CKPT ...] [--data weak-label-lfd]

A diagnosis, not a sampler of the package. SIMULATED data.
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import load  # beside this script
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS

DRAWS, POSTERIOR_DRAWS = 200, 20


def resample(pool: torch.Tensor, log_weight: torch.Tensor, n: int, generator: torch.Generator) -> tuple[torch.Tensor, float]:
    """n rows of ``pool`` drawn with probabilities exp(log_weight), and the weights' effective sample size."""
    w = (log_weight - log_weight.max()).exp()
    idx = torch.multinomial(w / w.sum(), n, replacement=True, generator=generator)
    return pool[idx], float(w.sum() ** 2 / (w**2).sum())


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test, train = load(ckpt, data, "test", "train")
    scenes = held_out_scenes(test, s)
    _, mean, logvar = m.encode(train.images, train.trajectories)
    pool = m.regularizer.posterior(mean, logvar, POSTERIOR_DRAWS, m.global_step, torch.Generator().manual_seed(0))
    pool = pool.reshape(-1, mean.shape[-1])  # (demos x draws, Z)
    truth = np.repeat(train.true_labels, POSTERIOR_DRAWS, axis=0)  # (demos x draws, G): the simulator's intents
    head_logp = [lg.log_softmax(-1) for lg in m.heads(pool)]
    gauss = {(j, l): torch.distributions.MultivariateNormal(m.gauss_means[j, l], m.gauss_covariances[j, l])
             for j in range(len(s.groups)) for l in range(len(s.groups[j].labels))}
    weights = {
        "resample_gauss": lambda spec: sum(gauss[j, l].log_prob(pool) for j, l in spec.items()),
        "resample_heads": lambda spec: sum(head_logp[j][:, l] for j, l in spec.items()),
        "oracle_demos": lambda spec: torch.where(
            torch.from_numpy(np.all([truth[:, j] == l for j, l in spec.items()], axis=0)), 0.0, -torch.inf),
    }
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    specs = [{j: l} for j in range(len(s.groups)) for l in range(len(s.groups[j].labels))]
    specs += [dict(zip(composed, combo)) for combo in itertools.product(*(range(len(s.groups[j].labels)) for j in composed))]
    print(f"== {ckpt}  (pool: {len(pool)} posterior draws of {len(mean)} training demonstrations)")
    for how in ("product", *weights):
        cells = []
        for spec in specs:
            acc, ess = [], None
            for k, scene in enumerate(scenes):
                if how == "product":
                    out = m.generate(scene.image, spec, DRAWS, seed=k, sampler="product")
                    positions, efforts = out["positions"], out["efforts"]
                else:
                    c, ess = resample(pool, weights[how](spec), DRAWS, torch.Generator().manual_seed(k))
                    positions, efforts = m.denormalize(m.decode(c, m.image_encoder(scene.image[None]).expand(DRAWS, -1)))
                judged = lab(positions.double(), efforts, scene.landmarks[None].expand(DRAWS, -1, -1))
                acc.append(float(torch.stack([judged[:, j] == l for j, l in spec.items()]).all(0).float().mean()))
            name = " ".join(s.groups[j].labels[l] for j, l in spec.items())
            cells.append((name, float(np.mean(acc)), ess))
        singles = [a for name, a, _ in cells if " " not in name]
        print(f"  {how}: single labels {np.mean(singles):.3f}, compositions {np.mean([a for n, a, _ in cells if ' ' in n]):.3f}")
        print("    " + " | ".join(f"{n} {a:.2f}" + ("" if e is None else f" (ess {e:.0f})") for n, a, e in cells))


if __name__ == "__main__":
    from checkpoints_cli import run

    run(diagnose, __doc__)
