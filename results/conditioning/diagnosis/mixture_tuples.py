"""Which tuples of demonstrations the mixture sampler draws a composition from, and what they decode to.

For each force x duration x speed composition: the three heaviest tuples (one training demonstration per
label) of the checkpoint's own mixture (``module.label_mixtures``), their weight, each member's intended
labels by the simulator (H/S hard/soft, L/s long/short, F/w fast/slow), each member's code on the force,
duration and speed axes, and two shares in the 5 held-out scenes: the tuple's centre decoded and judged as
the composition, and each member's own code decoded and judged so. A diagnosis, not part of the package.
SIMULATED data.

    python results/conditioning/diagnosis/mixture_tuples.py CKPT [CKPT ...] [--data weak-label-lfd]
"""

from __future__ import annotations

import itertools

import torch
from datasets import load_dataset

from checkpoints_cli import load, run, run_datamodule, share_in_scenes  # beside this script
from weaklfd.evaluation import held_out_scenes
from weaklfd.schema import COMPOSED_GROUPS, SIM_PREFIX

TOP = 3
SHORT = {"soft": "S", "hard": "H", "short": "s", "long": "L", "slow": "w", "fast": "F"}


@torch.no_grad()
def diagnose(ckpt: str, data: str) -> None:
    m, s, lab, test = load(ckpt, data, "test")
    scenes = held_out_scenes(test, s)
    _, dm = run_datamodule(ckpt, data)
    ids = dm.train_set.demo_ids.tolist()
    mix = m.label_mixtures
    assert len(mix.codes) == len(ids), (len(mix.codes), len(ids))
    rows = load_dataset(data, s.task, split="train").to_dict()
    composed = [s.group_index(name) for name in COMPOSED_GROUPS[s.task]]
    axes = [s.groups[j].axis for j in composed]
    truth = {i: "".join(SHORT[s.groups[j].labels[rows[SIM_PREFIX + "label_" + s.groups[j].name][rows["demo_id"].index(i)]]]
                        for j in composed) for i in ids}
    print(f"== {ckpt}")
    for labs in itertools.product(*(range(len(s.groups[j].labels)) for j in composed)):
        spec = dict(zip(composed, labs))
        words = " ".join(s.groups[j].labels[l] for j, l in spec.items())
        weights, centres = mix.tuples(spec)
        members = [mix.members(j, spec[j]).tolist() for j in sorted(spec)]
        index = list(itertools.product(*members))
        print(f"  {words}: {len(index)} tuples, effective {1.0 / weights.pow(2).sum():.1f}")
        for t in weights.argsort(descending=True)[:TOP].tolist():
            centre = share_in_scenes(m, lab, scenes, lambda: centres[t][None], spec)
            own = [share_in_scenes(m, lab, scenes, lambda n=n: mix.codes[n][None], spec) for n in index[t]]
            parts = "  ".join(f"{truth[ids[n]]} ({' '.join(f'{mix.codes[n, a]:+.2f}' for a in axes)}) {o:.1f}"
                              for n, o in zip(index[t], own))
            print(f"    w {weights[t]:.2f}  centre {centre:.1f}  | {parts}")


if __name__ == "__main__":
    run(diagnose, __doc__)
