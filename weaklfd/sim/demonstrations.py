"""Simulate a whole dataset config: scenes, weakly labelled demonstrations, IK, efforts, images.

``simulate(task, seed)`` returns, per split, the columns of ``task_schema(task).features()``.
Every demonstration draws from its own child of ``np.random.SeedSequence(seed)``, so the result is a
pure function of (task, seed).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch

from weaklfd.limits import MAX_DEMOS_PER_LABEL
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import ARM_JOINTS, Counterbalance, PR2Arm
from weaklfd.robot.metadata import robot_metadata
from weaklfd.schema import SIM_PREFIX, T_STEPS, TaskSchema, task_schema
from weaklfd.sim import dabbing, pouring
from weaklfd.sim.motion import pad_last, poses, rotation_about
from weaklfd.sim.scene import (
    ARM_FRAMES,
    Scene,
    arm_capsules,
    hidden_fraction,
    object_pixels,
    render,
    sample_dabbing_scene,
    sample_pouring_scene,
)
from weaklfd.sim.labels import balanced_design, check_cooccurrence
from weaklfd.sim.variability import check_variability

# IK seeds at each kind of demonstration's start pose, found once by random-restart IK (picking the
# solution furthest inside the joint limits) and kept, so paths are smooth and repeatable; dabbing's
# has the elbow out to the side, where pressing down lowers the upper-arm-roll effort
IK_SEEDS = {
    "dabbing": (-0.576, 0.235, -1.698, -1.475, -1.795, -1.425, -2.212),
    "pouring/sideways": (-0.993, 0.563, -1.567, -2.01, 2.785, -0.974, -1.852),
    "pouring/behind": (-0.912, 0.365, -1.412, -1.204, -0.399, -1.31, 1.581),
}


WRIST_ROLL = 6  # index of r_wrist_roll_joint
# 10 Hz: 240 steps are 24 s of teleoperation (a dab or a pour takes 10-24 s); every joint's fastest
# simulated motion is then within its URDF velocity limit (a test checks it: the quickest is the pouring
# tilt, about 2/3 of the wrist-roll limit), and each step is short against the phases it samples (a
# press rise of 4-85 steps, a tilt of 22-34)
SAMPLING_RATE_HZ = 10.0
TABLE_Z = 0.70  # m, base_link height of the table top
CUP_HEIGHT = 0.10  # m (the rim the pouring heuristic drops the pour point to is TABLE_Z + CUP_HEIGHT)
# a scene is re-drawn when the arm at a nominal start pose, every capsule thickened by START_MARGIN (so
# that it covers the arm anywhere within the start jitter), would cover more than MAX_HIDDEN of an
# object's silhouette in the first frame
MAX_HIDDEN = 0.5
START_MARGIN = 0.015  # m
COUNTERBALANCE = Counterbalance()
IK_BATCH = 50  # demonstrations solved together: large batches amortise pytorch-kinematics per-call overhead


@dataclass(frozen=True)
class SimulatorNoise:
    """Sensor noise added to the recorded channels.

    Args:
        effort_std: N m, Gaussian noise of the joint effort readings.
        position_std: rad, Gaussian noise of the joint encoders.
    """

    effort_std: float = 0.15
    position_std: float = 1e-4


@dataclass
class _Demo:
    split: str
    scene_id: int
    scene: Scene
    label: str
    factors: dict
    truth: dict
    poses: np.ndarray  # (L, 4, 4) tool poses before the wrist-roll tilt
    roll: np.ndarray  # (L,) rad added to r_wrist_roll_joint (pouring tilt)
    force: np.ndarray  # (L, 3) force the tool applies, base_link (N)
    payload: np.ndarray  # (L,) kg held at the tool
    ik_seed: tuple[float, ...]  # (J,) start of the IK path


def _plan(schema: TaskSchema, scene: Scene, label: str, rng: np.random.Generator, variability: str, truth: dict | None):
    if schema.task == "dabbing":
        factors, truth = dabbing.sample_factors(rng, label, variability=variability, truth=truth)
        path, force = dabbing.plan(scene, factors, rng, variability=variability)
        return factors, truth, path, np.zeros(len(path)), force, np.zeros(len(path))
    factors, truth = pouring.sample_factors(rng, label, variability=variability, truth=truth)
    path, roll, payload = pouring.plan(scene, factors, truth, rng, variability=variability)
    return factors, truth, path, roll, np.zeros((len(path), 3)), payload


# where objects are placed: in front of the right arm, inside the reach (and joint limits) of every
# demonstrated pose at the torso lift of PR2Arm(); both orders of the cups are equally likely
DABBING_SCENE = dict(x_range=(0.42, 0.62), y_range=(-0.40, -0.16), table_z=TABLE_Z)
POURING_SCENE = dict(x_range=(0.52, 0.59), y_range=(-0.28, 0.06), min_separation=0.22, table_z=TABLE_Z,
                     cup_height=CUP_HEIGHT)


_START_ARMS: dict[str, tuple] = {}


def _nominal_start_arms(task: str, arm: PR2Arm) -> tuple:
    """The arm's capsules at each kind of demonstration's nominal start pose (home, no jitter)."""
    if task not in _START_ARMS:
        if task == "dabbing":
            starts = [("dabbing", poses(np.asarray(dabbing.DabbingConfig().home)[None], dabbing.TOOL_DOWN))]
        else:
            home = np.asarray(pouring.PouringConfig().home)[None]
            starts = [
                ("pouring/sideways", poses(home, pouring.UPRIGHT_FORWARD)),
                ("pouring/behind", poses(home, rotation_about((0, 0, 1), np.pi / 2) @ pouring.UPRIGHT_FORWARD)),
            ]
        arms = []
        for kind, target in starts:
            q, ok = arm.inverse_kinematics(torch.from_numpy(target), torch.tensor(IK_SEEDS[kind], dtype=torch.float64),
                                           max_iterations=200)
            assert bool(ok.all()), kind
            frames = arm.frame_poses(q[0], ARM_FRAMES)
            capsules = arm_capsules({k: v.numpy() for k, v in frames.items()}, holding=task == "pouring")
            arms.append(tuple(dataclasses.replace(c, radius_start=c.radius_start + START_MARGIN,
                                                  radius_end=c.radius_end + START_MARGIN) for c in capsules))
        _START_ARMS[task] = tuple(arms)
    return _START_ARMS[task]


def _sample_scene(task: str, rng: np.random.Generator, camera: Kinect2Camera | None = None,
                  arm: PR2Arm | None = None) -> Scene:
    """An object placement; re-drawn (up to 100 times) while the arm at a nominal start pose,
    thickened by START_MARGIN, would hide more than MAX_HIDDEN of an object's silhouette."""
    for _ in range(100):
        scene = sample_dabbing_scene(rng, **DABBING_SCENE) if task == "dabbing" else sample_pouring_scene(rng, **POURING_SCENE)
        if camera is None or arm is None:
            return scene
        if all(hidden_fraction(scene, camera, capsules).max() <= MAX_HIDDEN for capsules in _nominal_start_arms(task, arm)):
            return scene
    return scene


def default_camera() -> Kinect2Camera:
    """The head camera of the simulated recordings (the default head pose, square pixels)."""
    return Kinect2Camera()


def recording_metadata(task: str, variability: str = "realistic", cooccurrence: str = "random") -> dict[str, Any]:
    """The ``robot.json`` content of a simulated task: sampling rate, camera, joints, effort model."""
    arm, camera = PR2Arm(), default_camera()
    effort_model = {
        "recorded_effort": "gravity(q, payload) - counterbalance(q) + J_v(q)^T F_contact + N(0, effort_std^2)",
        "counterbalance": {
            "joints": [ARM_JOINTS[j] for j in COUNTERBALANCE.joints],
            "cancelled_fraction_of_link_gravity": COUNTERBALANCE.fraction,
            "left_uncancelled": f"{1 - COUNTERBALANCE.fraction:.0%} of the arm links' gravity torque on those joints, all of the payload's, "
                                "all gravity torque of the other joints, all contact torques",
        },
        "effort_noise_std_nm": SimulatorNoise().effort_std,
        "position_noise_std_rad": SimulatorNoise().position_std,
    }
    if task == "dabbing":
        cfg = dabbing.DabbingConfig()
        effort_model["contact_force_n"] = {
            "soft": list(cfg.soft_force) if variability == "clean" else list(cfg.realistic_soft_force[2:]),
            "hard": list(cfg.hard_force) if variability == "clean" else list(cfg.realistic_hard_force[2:]),
        }
    else:
        cfg = pouring.PouringConfig()
        effort_model["payload_kg"] = {"container": cfg.container_kg, "liquid_at_start": cfg.liquid_kg}
    scene = DABBING_SCENE if task == "dabbing" else POURING_SCENE
    extra = {
        "steps": T_STEPS,
        "sampling_note": "10 Hz: 240 steps are 24 s; the fastest simulated joint motion stays within every URDF "
                         "velocity limit at this rate (fastest: the pouring tilt, about 2/3 of the wrist-roll limit)",
        "variability": variability,
        **({} if cooccurrence == "random" else {"cooccurrence": cooccurrence}),  # the default build's file unchanged
        "effort_model": effort_model,
        "workspace_m": {"x": list(scene["x_range"]), "y": list(scene["y_range"])},
        "first_frame": "the head camera's image at step 0, with the forearm, wrist and gripper drawn from the URDF "
                       f"link frames (pouring: and the held container); scenes where that arm at the nominal start pose, thickened by {START_MARGIN} m, would hide more than "
                       f"{MAX_HIDDEN:.0%} of an object are re-drawn",
    }
    return robot_metadata(camera, arm, SAMPLING_RATE_HZ, TABLE_Z,
                          rim_z_m=round(TABLE_Z + CUP_HEIGHT, 6) if task == "pouring" else None, extra=extra)


def _solve(demos: list[_Demo], arm: PR2Arm) -> list[tuple[np.ndarray, np.ndarray]]:
    """IK of several demonstrations' tool paths in one batch, then efforts = gravity + J^T F.

    Returns (positions (L, J), efforts (L, J)) per demonstration, noise-free and unpadded.
    """
    steps = max(len(d.poses) for d in demos)
    targets = np.stack([pad_last(d.poses.reshape(-1, 16), steps).reshape(-1, 4, 4) for d in demos])
    seeds = torch.tensor([d.ik_seed for d in demos], dtype=torch.float64)
    q, ok = arm.inverse_kinematics_path(torch.from_numpy(targets), seeds)  # (B, steps, J)
    out = []
    for demo, q_demo, ok_demo in zip(demos, q, ok):
        n = len(demo.poses)
        if not bool(ok_demo[:n].all()):
            raise RuntimeError(f"IK did not converge on {int((~ok_demo[:n]).sum())} steps of a {demo.label} demo "
                               f"(objects at {[o.center[:2] for o in demo.scene.objects]}, factors {demo.factors})")
        q_demo = q_demo[:n].clone()
        q_demo[:, WRIST_ROLL] += torch.from_numpy(demo.roll)
        limits = arm.joint_limits
        outside = (q_demo < limits[:, 0]) | (q_demo > limits[:, 1])
        if bool(outside.any()):
            joint = int(outside.any(dim=0).nonzero()[0, 0])
            raise RuntimeError(f"a {demo.label} demo ({demo.truth}) leaves the limits of {ARM_JOINTS[joint]} "
                               f"(range {float(q_demo[:, joint].min()):.3f}..{float(q_demo[:, joint].max()):.3f})")
        effort = arm.motor_torques(q_demo, torch.from_numpy(demo.payload), torch.from_numpy(demo.force), COUNTERBALANCE)
        out.append((q_demo.numpy(), effort.numpy()))
    return out


def _row(schema: TaskSchema, demo_id: int, demo: _Demo, positions, efforts, camera: Kinect2Camera, image: np.ndarray) -> dict:
    """One dataset row: the recorded channels padded to T_STEPS, the scene image and the ground truth."""
    group = schema.group_of(demo.label)
    row = {
        "demo_id": demo_id,
        "scene_id": demo.scene_id,
        "image": image,
        "joint_positions": pad_last(positions, T_STEPS).astype(np.float32),
        "joint_efforts": pad_last(efforts, T_STEPS).astype(np.float32),
        "length": len(positions),
        "group": schema.groups.index(group),
        "label": schema.labels.index(demo.label),
        "object_px": object_pixels(demo.scene, camera).astype(np.float32),
        SIM_PREFIX + "object_xyz": np.array([o.center for o in demo.scene.objects], dtype=np.float32),
    }
    for factor in schema.factors:
        row[SIM_PREFIX + factor.name] = float(demo.factors[factor.name])
    for g in schema.groups:
        row[SIM_PREFIX + "label_" + g.name] = g.labels.index(demo.truth[g.name])
    return row


def simulate(
    task: str,
    seed: int = 0,
    on_progress: Callable[[int], None] | None = None,
    noise: SimulatorNoise = SimulatorNoise(),
    variability: str = "realistic",
    demos_per_label: int | None = None,
    cooccurrence: str = "random",
    images: bool = True,
) -> dict[str, dict[str, list]]:
    """Simulate the train and test splits of one task.

    Train: ``demos_per_label`` demonstrations per label, each in its own scene. Test: ``test_scenes``
    held-out scenes, one demonstration per label in each.

    The test split never depends on ``demos_per_label``: fewer train demonstrations than the
    paper's are the first ones of each label of the paper-sized build, and more are drawn from a
    separate random stream and come after the test rows (new scene ids), so the paper-sized build
    is unchanged, byte for byte, and every size is judged on the same held-out scenes.

    Args:
        task: ``dabbing`` or ``pouring``.
        seed: the only source of randomness.
        on_progress: called with the number of demonstrations finished since its last call.
        noise: sensor noise.
        variability: ``realistic`` (human-like demonstrators, the default) or ``clean``.
        demos_per_label: train demonstrations per label; None: the paper's (the schema's).
        cooccurrence: ``random`` (the default) or ``balanced``: how the train demonstrations' unlabelled
            groups are drawn (:mod:`weaklfd.sim.labels`). Balanced keeps every random stream (scenes,
            factor draws and noise come from the same positions) and the test split as they are.
        images: render each first frame (False: ``image`` is None, for judging the trajectories only).
    """
    check_variability(variability)
    check_cooccurrence(cooccurrence)
    if demos_per_label is not None:
        check_demos_per_label(demos_per_label)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # thousands of tiny kinematics ops: extra threads only contend (20x slower on a busy box)
    try:
        return _simulate(task_schema(task), seed, on_progress, noise, variability, demos_per_label, cooccurrence, images)
    finally:
        torch.set_num_threads(threads)


def _designs(schema: TaskSchema, seed: int, train_labels: list[str], cooccurrence: str) -> dict[str, list[dict]]:
    """Per label, the true labels its train demonstrations take (balanced), from a stream of their own;
    empty for ``random`` (each demonstration draws its own)."""
    if cooccurrence == "random":
        return {}
    rng = np.random.default_rng(np.random.SeedSequence([seed, 2]))
    return {label: balanced_design(schema, label, train_labels.count(label), rng) for label in schema.labels}


def check_demos_per_label(n) -> None:
    """ValueError unless ``n`` is an int from 1 to :data:`weaklfd.limits.MAX_DEMOS_PER_LABEL` (not a bool, not a float)."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_DEMOS_PER_LABEL:
        raise ValueError(f"demos per label must be an integer from 1 to {MAX_DEMOS_PER_LABEL}, got {n!r}")


def paper_plan(schema: TaskSchema, seed: int, camera: Kinect2Camera, arm: PR2Arm) -> tuple[list, list, dict]:
    """The paper-sized build's plan ``[(split, scene_id, label)]``, each entry's random stream (its
    scene, factors and noise are drawn from it in that order), and the held-out scenes by id."""
    plan = [("train", i, label) for i, label in enumerate(l for l in schema.labels for _ in range(schema.demos_per_label))]
    test_scene_ids = range(schema.num_train, schema.num_train + schema.test_scenes)
    plan += [("test", s, label) for s in test_scene_ids for label in schema.labels]
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(plan) + len(test_scene_ids))]
    test_scenes = {s: _sample_scene(schema.task, rngs[len(plan) + k], camera, arm) for k, s in enumerate(test_scene_ids)}
    return plan, rngs, test_scenes


def _simulate(
    schema: TaskSchema, seed: int, on_progress, noise: SimulatorNoise, variability: str, demos_per_label: int | None = None,
    cooccurrence: str = "random",
    images: bool = True,
) -> dict[str, dict[str, list]]:
    task = schema.task
    arm, camera = PR2Arm(), default_camera()
    per_label = schema.demos_per_label if demos_per_label is None else demos_per_label
    # the paper-sized plan and its random streams, as always; then a subset of it, or extra demonstrations
    plan, rngs, test_scenes = paper_plan(schema, seed, camera, arm)
    items = [(k, split, scene_id, label, rngs[k]) for k, (split, scene_id, label) in enumerate(plan)
             if split == "test" or scene_id % schema.demos_per_label < per_label]
    extra = max(0, per_label - schema.demos_per_label)
    if extra:
        first_scene = schema.num_train + schema.test_scenes
        extra_plan = [label for label in schema.labels for _ in range(extra)]
        extra_rngs = np.random.SeedSequence([seed, 1]).spawn(len(extra_plan))
        items += [(len(plan) + n, "train", first_scene + n, label, np.random.default_rng(r))
                  for n, (label, r) in enumerate(zip(extra_plan, extra_rngs))]

    designs = _designs(schema, seed, [label for _, split, _, label, _ in items if split == "train"], cooccurrence)
    demos = []
    for _, split, scene_id, label, rng in items:
        scene = test_scenes[scene_id] if split == "test" else _sample_scene(task, rng, camera, arm)
        truth = designs[label].pop() if split == "train" and designs else None
        factors, truth, path, roll, force, payload = _plan(schema, scene, label, rng, variability, truth)
        ik_seed = IK_SEEDS["dabbing" if task == "dabbing" else "pouring/" + truth["side"]]
        demos.append(_Demo(split, scene_id, scene, label, factors, truth, path, roll, force, payload, ik_seed))

    columns: dict[str, dict[str, list]] = {"train": {}, "test": {}}
    # the extra demonstrations are solved in batches of their own, so the paper-sized batches are unchanged
    base = len(demos) - extra * len(schema.labels)
    chunks = [range(start, min(start + IK_BATCH, hi)) for lo, hi in ((0, base), (base, len(demos))) for start in range(lo, hi, IK_BATCH)]
    for n, positions, efforts in _recorded(demos, [item[-1] for item in items], chunks, arm, noise, on_progress):
        demo, demo_id = demos[n], items[n][0]
        # the first frame: the scene's look (same for every demo of a test scene) with this demo's arm
        frames = arm.frame_poses(torch.from_numpy(positions[0]), ARM_FRAMES)
        capsules = arm_capsules({k: v.numpy() for k, v in frames.items()}, holding=task == "pouring")
        scene = dataclasses.replace(demo.scene, arm=capsules)
        image = render(scene, camera, np.random.default_rng([seed, demo.scene_id])) if images else None
        row = _row(schema, demo_id, demo, positions, efforts, camera, image)
        for key, value in row.items():
            columns[demo.split].setdefault(key, []).append(value)
    return columns


def _recorded(demos: list[_Demo], rngs: list, chunks: list[range], arm: PR2Arm, noise: SimulatorNoise, on_progress=None):
    """(index, positions, efforts) of each demonstration, solved a chunk at a time, with the sensor noise drawn from
    its own stream (after planning); ``on_progress`` after each chunk."""
    for chunk in chunks:
        for n, (positions, efforts) in zip(chunk, _solve([demos[n] for n in chunk], arm)):
            rng = rngs[n]
            positions = positions + rng.normal(0.0, noise.position_std, size=positions.shape)
            efforts = efforts + rng.normal(0.0, noise.effort_std, size=efforts.shape)
            yield n, positions, efforts
        if on_progress is not None:
            on_progress(len(chunk))


def simulate_in_test_scenes(
    task: str, seed: int, per_cell: int, variability: str = "realistic", noise: SimulatorNoise = SimulatorNoise(),
    on_progress: Callable[[int], None] | None = None,
) -> dict[str, list]:
    """``per_cell`` demonstrations of every combination of all groups' labels in each held-out test scene of the
    build ``(task, seed)``, from a random stream of their own: the columns of a split, without images.

    The test split holds one demonstration per label and scene, so a combination is met in 0-2 of them; this
    is the same demonstrators in the same scenes, as often as a reference needs. The arm's efforts depend on
    where it presses, so a heuristic that reads them (dabbing's force, duration and speed) agrees with the
    demonstrators' intent more or less often in these scenes than over the whole workspace.
    """
    check_variability(variability)
    schema = task_schema(task)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as simulate: tiny kinematics ops
    try:
        arm, camera = PR2Arm(), default_camera()
        _, _, test_scenes = paper_plan(schema, seed, camera, arm)
        cells = [(scene_id, scene, combo) for scene_id, scene in test_scenes.items()
                 for combo in itertools.product(*(g.labels for g in schema.groups)) for _ in range(per_cell)]
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence([seed, 0x5CE]).spawn(len(cells))]
        demos = []
        for (scene_id, scene, combo), rng in zip(cells, rngs):
            truth = {g.name: label for g, label in zip(schema.groups, combo)}
            factors, truth, path, roll, force, payload = _plan(schema, scene, combo[0], rng, variability, truth)
            ik_seed = IK_SEEDS["dabbing" if task == "dabbing" else "pouring/" + truth["side"]]
            demos.append(_Demo("test", scene_id, scene, combo[0], factors, truth, path, roll, force, payload, ik_seed))
        columns: dict[str, list] = {}
        chunks = [range(start, min(start + IK_BATCH, len(demos))) for start in range(0, len(demos), IK_BATCH)]
        for n, positions, efforts in _recorded(demos, rngs, chunks, arm, noise, on_progress):
            for key, value in _row(schema, n, demos[n], positions, efforts, camera, None).items():
                columns.setdefault(key, []).append(value)
        return columns
    finally:
        torch.set_num_threads(threads)
