"""Each label as a mixture over its own demonstrations' codes, not one Gaussian: the prototype of the mixture sampler, now drawn with it.

A label's 9 training demonstrations (default build) differ in every other group: the `long` ones are 6 hard
and 4 soft by the simulator's hidden intents, so one Gaussian's mean sits between a soft and a hard press,
where the decoder has seen nothing (decoded there, `long`'s mean is judged short). Here label (j, l) is the
mixture of N(mu_n, h^2 s^2) over its labelled demonstrations n (mu_n the posterior mean, s the per-axis std of
all training codes, h the bandwidth). One label: pick a demonstration, draw around it. A composition: the
product of the labels' mixtures, a mixture over every tuple of one demonstration per label, each tuple
weighted by how well its codes agree (the Gaussian overlap integral, on the composed groups' axes only) and
drawn from the product of its Gaussians. Judged in the 5 held-out scenes, N draws each, against the
product of the stored label Gaussians. A diagnosis, not part of the package. SIMULATED data.

    python results/conditioning/diagnosis/mixture_sampler.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

from checkpoints_cli import load, run, share_in_scenes  # beside this script
from datamodules import WeakLabelDataModule
from weaklfd.conditioning import sample_product
from weaklfd.evaluation import held_out_scenes
from weaklfd.label_mixtures import LabelMixtures
from weaklfd.schema import COMPOSED_GROUPS

N = 100
BANDWIDTHS = (0.1, 0.3)


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    dm = WeakLabelDataModule(path=data, task=s.task)
    dm.prepare_data()
    dm.setup("fit")
    ts = dm.train_set  # the demonstrations the label Gaussians were fitted on
    _, mean, _ = m.encode(ts.images.float() / 255.0, ts.trajectories.float())
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    gen = torch.Generator().manual_seed(0)

    def score(draw, spec) -> float:
        return share_in_scenes(m, lab, scenes, draw, spec)

    def mixture(spec: dict[int, int], h: float):  # the package's sampler on these codes (it began here, as a prototype)
        mix = LabelMixtures(mean, ts.labels, tuple(m.hparams.group_sizes), tuple(m.hparams.group_axes), bandwidth=h)
        return (lambda: mix.sample(spec, N, gen)), mix.effective_tuples(spec)

    singles = [{j: l} for j in range(len(s.groups)) for l in range(len(s.groups[j].labels))]
    comps = [dict(zip(composed, labs)) for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in composed))]
    print(f"== {ckpt}\n  {'specification':16s} {'product':>7s} " + " ".join(f"{'h=' + str(h):>7s} {'eff.n':>5s}" for h in BANDWIDTHS))
    for block in (singles, comps):
        res = []
        for spec in block:
            row = [score(lambda: sample_product(m.label_gaussians, spec, N, generator=gen), spec)]
            effs = []
            for h in BANDWIDTHS:
                draw, eff = mixture(spec, h)
                row.append(score(draw, spec))
                effs.append(eff)
            res.append(row)
            words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
            print(f"  {words:16s} {row[0]:7.2f} " + " ".join(f"{v:7.2f} {e:5.1f}" for v, e in zip(row[1:], effs)))
        print(f"  {'mean':16s} " + " ".join(f"{v:7.2f}      " for v in np.mean(res, 0)))


if __name__ == "__main__":
    run(diagnose, __doc__)
