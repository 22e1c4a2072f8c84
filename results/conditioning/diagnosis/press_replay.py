"""The demonstrators' own presses replayed in the held-out scenes: is a hard press hard anywhere?

The default build's training demonstrations are drawn again, factor for factor (seed 0, realistic, the
paper-sized plan of ``weaklfd.sim.demonstrations``): the same scene, weak label, hidden intents and
press (force, hold, rise, offsets, and the same tremor and drift draws). Each press is then planned
and solved once in its own scene and once in each of the 5 held-out scenes, and the heuristics judge
every copy, with the training set's effort ranges. If the own-scene copies are judged as the dataset
is but the held-out copies less often, the effort heuristics depend on where the cube is: the same
force gives other joint torques in another arm pose, and no model that presses as its demonstrators
did can score higher there.

    python results/conditioning/diagnosis/press_replay.py [--data weak-label-lfd]

A diagnosis, not part of the package. SIMULATED data.
"""

from __future__ import annotations

import argparse
import copy
import itertools

import numpy as np
import torch

from datamodules.normalization import ChannelNormalizer
from weaklfd.evaluation import SerialArmKinematics
from weaklfd.metrics.label_accuracy import HeuristicLabeler
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import COMPOSED_GROUPS, N_JOINTS, task_schema
from weaklfd.sim import dabbing
from weaklfd.sim.demonstrations import IK_SEEDS, SimulatorNoise, _Demo, _sample_scene, _solve, default_camera, paper_plan
from weaklfd.sim.scene import object_pixels

VARIABILITY = "realistic"


def replayed(seed: int = 0):
    """(scenes of the held-out split, [(label, truth, own scene, factors, rng after the factors)] of the train split)."""
    schema, arm, camera = task_schema("dabbing"), PR2Arm(), default_camera()
    plan, rngs, test_scenes = paper_plan(schema, seed, camera, arm)
    tests = list(test_scenes.values())
    train = []
    for k, (split, _, label) in enumerate(plan):
        if split != "train":
            continue
        rng = rngs[k]
        scene = _sample_scene("dabbing", rng, camera, arm)
        factors, truth = dabbing.sample_factors(rng, label, variability=VARIABILITY)
        train.append((label, truth, scene, factors, copy.deepcopy(rng)))
    return schema, arm, camera, tests, train


def solve(demos: list[_Demo], arm: PR2Arm, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Positions and efforts (N, 240, 7) of ``demos``, with the recordings' sensor noise, padded as the dataset is."""
    from weaklfd.sim.motion import pad_last

    noise = SimulatorNoise()
    pos, eff = [], []
    for start in range(0, len(demos), 50):
        for q, e in _solve(demos[start:start + 50], arm):
            pos.append(pad_last(q + rng.normal(0, noise.position_std, q.shape), 240))
            eff.append(pad_last(e + rng.normal(0, noise.effort_std, e.shape), 240))
    return torch.from_numpy(np.stack(pos)), torch.from_numpy(np.stack(eff))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default="weak-label-lfd")
    args = p.parse_args()
    torch.set_num_threads(1)
    schema, arm, camera, tests, train = replayed()
    stats = ChannelNormalizer.from_stats_file(f"{args.data}/dabbing/stats.json")
    lo, hi = stats.minimum[N_JOINTS:], stats.maximum[N_JOINTS:]
    labeler = HeuristicLabeler("dabbing", lo, hi, arm=SerialArmKinematics())
    places = [("own", None)] + [(f"test {k}", s) for k, s in enumerate(tests)]
    judged = {}
    for name, scene in places:
        demos = []
        for label, truth, own, factors, rng in train:
            where = own if scene is None else scene
            path, force = dabbing.plan(where, factors, copy.deepcopy(rng), variability=VARIABILITY)
            demos.append(_Demo("train", 0, where, label, factors, truth, path, np.zeros(len(path)), force,
                               np.zeros(len(path)), IK_SEEDS["dabbing"]))
        positions, efforts = solve(demos, arm, np.random.default_rng(1))
        landmarks = torch.stack([torch.from_numpy(object_pixels(d.scene, camera)) for d in demos])  # (N, 1, 2) px
        judged[name] = labeler(positions, efforts, landmarks).numpy()
        print(f"solved {name}", flush=True)
    truth = np.array([[g.labels.index(t[g.name]) for g in schema.groups] for _, t, _, _, _ in train])
    composed = [schema.group_index(name) for name in COMPOSED_GROUPS["dabbing"]]
    from datamodules.datamodule import load_local

    rows = load_local(args.data, "dabbing", split="train").with_format("numpy")[:]
    recorded = labeler(torch.from_numpy(rows["joint_positions"]), torch.from_numpy(rows["joint_efforts"]),
                       torch.from_numpy(rows["object_px"])).numpy()
    same = (recorded == judged["own"]).mean(0)
    print("the own-scene replay judged as the dataset's recordings are, per group: " + ", ".join(f"{g.name} {v:.2f}" for g, v in zip(schema.groups, same)))
    print("share of the 100 training presses judged as their hidden intent, in their own scene and replayed in each held-out scene")
    print(f"{'':18s}" + "".join(f"{n:>8s}" for n, _ in places))
    for g, group in enumerate(schema.groups):
        for v, label in enumerate(group.labels):
            rows = truth[:, g] == v
            print(f"{label:18s}" + "".join(f"{(judged[n][rows, g] == v).mean():8.2f}" for n, _ in places))
    for combo in itertools.product(*[range(len(schema.groups[g].labels)) for g in composed]):
        rows = np.all(truth[:, composed] == combo, axis=1)
        name = " ".join(schema.groups[g].labels[v] for g, v in zip(composed, combo))
        hits = {n: np.all(judged[n][rows][:, composed] == combo, axis=1).mean() for n, _ in places}
        print(f"{name:18s}" + "".join(f"{hits[n]:8.2f}" for n, _ in places) + f"   (n {rows.sum()})")


if __name__ == "__main__":
    main()
