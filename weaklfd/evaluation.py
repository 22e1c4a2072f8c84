"""The paper's evaluation of a trained model on the held-out (simulated) test scenes: ``metrics.json``.

For every test scene and every label, ``num`` trajectories are generated from that single label
(Algorithm 1) and judged by the heuristics: accuracy per label (mean and std over the scenes, as the
paper's Tables 1-2) and, for spatial labels, the landmark MAE of the misclassified trajectories in
normalised image coordinates (dabbing: dab point to cube; pouring: pour point to the target cup).
Every composition of one label from each composed group is generated too (dabbing: force x
duration x speed, the paper's figure; pouring: cup x side x amount) with every sampler of
:data:`~weaklfd.conditioning.SAMPLERS` (``paper`` is Algorithm 2; ``composition`` holds the default
sampler's) and scored as the share of trajectories whose composed heuristic labels all match. The
landmark is found in the image by colour segmentation, as in the paper. Scene following
(:mod:`weaklfd.metrics.scene_following`) asks whether, for a fixed spatial label, the generated point
moves with the object across the test scenes; ``image_code_std`` is ~0 for a model that ignores them.

Beyond the paper, the simulator's ground truth allows disentanglement scores (MIG, SAP, DCI, axis
purity; :mod:`weaklfd.metrics.disentanglement`) of the posterior-mean codes of the held-out
demonstrations against the true label of every concept group (``sim_label_<group>``), and the
reconstruction error of those demonstrations.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from datamodules.datamodule import load_local
from weaklfd.atomic import atomic_path
from weaklfd.checkpoint import read_checkpoint
from weaklfd.conditioning import DEFAULT_COMPLETE, SAMPLERS, check_emphasis, check_spread, drawn_emphasis, single_label_other
from weaklfd.errors import EvaluationError
from weaklfd.metrics import HeuristicLabeler
from weaklfd.metrics.agreement import composition_name, compositions
from weaklfd.metrics.demonstrators import load_reference
from weaklfd.metrics.disentanglement import disentanglement_scores
from weaklfd.metrics.points import SPATIAL, _seed, landmark_error, landmark_of, spatial_points
from weaklfd.metrics.scene_following import scene_following
from weaklfd.metrics.segmentation import object_centroids
from weaklfd.pretrained import WEIGHTS_FILE, WeakLabelModel
from weaklfd.provenance import data_fingerprint, environment, sha256_file, variant_name
from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.schema import COMPOSED_GROUPS, N_JOINTS, SIM_PREFIX, TaskSchema

POSTERIOR_SAMPLES = 64  # draws of q(c | x, i) averaged into the posterior-mean code of a demonstration
METRICS_FILE = "metrics.json"

Progress = Callable[[int], None]  # advance(by): called as generation batches finish


# ------------------------------------------------------------------------------- test data
@dataclass
class Demos:
    """Clean demonstrations of one split, as the model reads them, with their ground truth."""

    images: torch.Tensor  # (N, 3, H, W) float in [0, 1]
    trajectories: torch.Tensor  # (N, T, 14) normalised with the model's channel ranges
    true_labels: np.ndarray  # (N, G) the simulator's label of every group
    scene_ids: np.ndarray  # (N,)
    raw_images: np.ndarray  # (N, H, W, 3) uint8


def load_demos(data: str | Path, schema: TaskSchema, split: str, channel_min: torch.Tensor, channel_max: torch.Tensor) -> Demos:
    """One split of a local dataset folder, normalised with a model's channel ranges."""
    if not Path(data).is_dir():
        raise EvaluationError(f"dataset folder {data} does not exist")
    rows = load_local(data, schema.task, split=split).with_format("numpy")[:]
    missing = [SIM_PREFIX + "label_" + g.name for g in schema.groups if SIM_PREFIX + "label_" + g.name not in rows]
    if missing:
        raise EvaluationError(f"{schema.task} {split} split of {data} lacks the ground-truth column(s) {', '.join(missing)}")
    x = torch.from_numpy(np.concatenate([rows["joint_positions"], rows["joint_efforts"]], axis=-1)).float()  # (N, T, 14)
    half = (channel_max - channel_min) / 2
    half = torch.where(half > 0, half, torch.ones_like(half))
    trajectories = (x - (channel_min + channel_max) / 2) / half
    images = np.stack(rows["image"])  # (N, H, W, 3) uint8
    return Demos(
        images=torch.from_numpy(images).permute(0, 3, 1, 2).float() / 255.0,
        trajectories=trajectories,
        true_labels=np.stack([rows[SIM_PREFIX + "label_" + g.name] for g in schema.groups], axis=1),
        scene_ids=np.asarray(rows["scene_id"]),
        raw_images=images,
    )


@dataclass
class Scene:
    """A held-out scene: its image and the segmented landmark pixels."""

    scene_id: int
    image: torch.Tensor  # (3, H, W) float in [0, 1]
    landmarks: torch.Tensor  # (n_objects, 2) px, in schema.objects order
    raw_image: np.ndarray  # (H, W, 3) uint8


def _has_true_factors(labels) -> bool:
    """Whether every demonstration has the simulator's true label of every group (imported rows hold -1)."""
    values = np.asarray(labels)
    return values.size > 0 and bool((values >= 0).all())


def held_out_scenes(demos: Demos, schema: TaskSchema) -> list[Scene]:
    """One Scene per distinct test scene id, in order of first appearance."""
    scenes, seen = [], set()
    for k, scene_id in enumerate(demos.scene_ids.tolist()):
        if scene_id in seen:
            continue
        seen.add(scene_id)
        landmarks = torch.from_numpy(object_centroids(demos.raw_images[k], schema.objects))
        scenes.append(Scene(int(scene_id), demos.images[k], landmarks, demos.raw_images[k]))
    return scenes


# ------------------------------------------------------------------------------- judging
def make_labeler(module) -> HeuristicLabeler:
    """The heuristics for a model's generated trajectories (its effort ranges), with the serial-path
    forward kinematics (the same poses as PR2Arm's, faster)."""
    return HeuristicLabeler(module.schema.task, module.channel_min[N_JOINTS:], module.channel_max[N_JOINTS:], arm=SerialArmKinematics())


def _mean_std(values: list[float]) -> tuple[float, float]:
    """Mean and population std (ddof 0) over the scenes."""
    arr = np.asarray(values, dtype=np.float64)
    return float(arr.mean()), float(arr.std())


@torch.no_grad()
def single_label_scores(
    module, labeler, scenes: list[Scene], num: int, seed: int, progress: Progress | None = None, **draws
) -> dict:
    """{label: {acc_mean, acc_std, acc_per_scene, mae, misclassified, variety}} of single-label
    generation; ``variety``: the generated trajectories' std across draws, averaged over the
    normalised values and the scenes (what a smaller ``spread`` gives up). ``draws``: ``spread`` and
    ``emphasis`` of ``module.generate``."""
    schema = module.schema
    out = {}
    for j, group in enumerate(schema.groups):
        for l, word in enumerate(group.labels):
            accs, errors, variety = [], [], []
            for k, scene in enumerate(scenes):
                gen = module.generate(scene.image, {j: l}, num, seed=_seed(seed, k, j, l), **draws)
                variety.append(float(gen["normalized"].std(0, correction=0).mean()))
                obj = scene.landmarks[None].expand(num, -1, -1)
                pred = labeler(gen["positions"].double(), gen["efforts"], obj)  # (num, G)
                hit = pred[:, j] == l
                accs.append(float(hit.float().mean()))
                if group.modality == SPATIAL and bool((~hit).any()):
                    target = landmark_of(schema, l)
                    errors.append(landmark_error(labeler, gen["positions"][~hit], scene.landmarks, target))
                if progress:
                    progress(num)
            mean, std = _mean_std(accs)
            mae = float(torch.cat(errors).mean()) if errors else None
            out[word] = {
                "acc_mean": mean, "acc_std": std, "acc_per_scene": accs,
                "mae": mae if group.modality == SPATIAL else None,
                "misclassified": int(sum(len(e) for e in errors)),
                "variety": float(np.mean(variety)),
            }
    return out


@torch.no_grad()
def composition_scores(
    module, labeler, scenes: list[Scene], num: int, seed: int, progress: Progress | None = None, sampler: str | None = None,
    spatial: bool = False, **draws,
) -> dict:
    """{"w1 w2 w3": {acc_mean, acc_std, acc_per_scene}}: the share of trajectories generated from a
    composition (``sampler``, None: the model's default; ``paper`` is Algorithm 2) whose composed heuristic labels all match it. With
    ``spatial``, the compositions of a spatial label with them ("left hard long fast",
    :func:`~weaklfd.metrics.agreement.compositions`)."""
    schema = module.schema
    out = {}
    for groups, combo in compositions(schema, spatial):
        accs = []
        salt, key = (7927, (*groups, *combo)) if spatial else (7919, combo)  # the three-label draws as they always were
        for k, scene in enumerate(scenes):
            spec = dict(zip(groups, combo))
            gen = module.generate(scene.image, spec, num, seed=_seed(seed, salt, k, *key), sampler=sampler, **draws)
            pred = labeler(gen["positions"].double(), gen["efforts"], scene.landmarks[None].expand(num, -1, -1))
            accs.append(float((pred[:, groups] == torch.tensor(combo)).all(dim=1).float().mean()))
            if progress:
                progress(num)
        mean, std = _mean_std(accs)
        out[composition_name(schema, groups, combo)] = {"acc_mean": mean, "acc_std": std, "acc_per_scene": accs}
    return out


def ratio(acc: float | None, share: float | None) -> float | None:
    """Model / demonstrators: a generated label's accuracy over the demonstrators' own agreement on it (None where
    either is unknown or the demonstrators never agree)."""
    if acc is None or share is None or share <= 0 or not math.isfinite(acc):
        return None
    return float(acc) / float(share)


def with_reference(entries: dict, shares: dict, scene_shares: dict | None = None) -> dict:
    """``entries`` ({name: {acc_mean, ...}}) with each one's ``demonstrators`` share (``shares``: {name: {share,
    rows}}) and ``ratio`` added, in place; a name the reference lacks gets None. With ``scene_shares`` (the
    demonstrators in the same test scenes), ``demonstrators_scenes`` and ``ratio_scenes`` too."""
    for name, entry in entries.items():
        share = (shares.get(name) or {}).get("share")
        entry["demonstrators"] = share
        entry["ratio"] = ratio(entry.get("acc_mean"), share)
    return entries if scene_shares is None else with_scene_reference(entries, scene_shares)


def with_scene_reference(entries: dict, scene_shares: dict) -> dict:
    """``entries`` with each one's ``demonstrators_scenes`` share (the same demonstrators in the test scenes,
    {name: {share, rows}}) and ``ratio_scenes`` added, in place; a name the reference lacks gets None."""
    for name, entry in entries.items():
        share = (scene_shares.get(name) or {}).get("share")
        entry["demonstrators_scenes"], entry["ratio_scenes"] = share, ratio(entry.get("acc_mean"), share)
    return entries


def reference_summary(reference: dict) -> dict:
    """metrics.json's ``demonstrators``: where the reference comes from and its shares (and ``test_scenes``, the
    same demonstrators in the test scenes, where the build has it)."""
    keys = ("source", "rows", "per_label", "seed", "variability", "cooccurrence", "scenes", "per_cell", "labels", "compositions",
            "composition_spatial")
    out = {k: reference[k] for k in keys if k in reference}
    if reference.get("test_scenes"):
        out["test_scenes"] = reference_summary(reference["test_scenes"])
    return out


def expected_offsets(module, labeler, demos: Demos) -> dict[tuple[int, int], np.ndarray]:
    """{(group, label): (2,) px} mean offset of the spatial point from its landmark over the
    demonstrations whose true label is that one (the label's expected side)."""
    schema = module.schema
    positions, _ = module.denormalize(demos.trajectories)
    points = spatial_points(labeler, positions).numpy()  # (N, 2)
    landmarks = np.stack([object_centroids(img, schema.objects) for img in demos.raw_images])  # (N, O, 2)
    out = {}
    for j, group in enumerate(schema.groups):
        if group.modality != SPATIAL:
            continue
        for l in range(len(group.labels)):
            rows = demos.true_labels[:, j] == l
            target = landmark_of(schema, l)
            out[(j, l)] = (points[rows] - landmarks[rows, target]).mean(0) if rows.any() else np.zeros(2)
    return out


@torch.no_grad()
def scene_following_scores(
    module, labeler, scenes: list[Scene], train: Demos, num: int, seed: int, progress: Progress | None = None, **draws
) -> dict:
    """:func:`~weaklfd.metrics.scene_following.scene_following` of every spatial label over the
    held-out scenes, and the means over them (``corr``, ``offset_error``).

    Every scene gets the same latent draws (one seed per label), so the generated points differ
    between scenes only through the image code: a model that ignores the scene scores ``corr`` 0.
    """
    schema = module.schema
    expected = expected_offsets(module, labeler, train)
    size = (labeler.camera.width, labeler.camera.height)
    per_label = {}
    for (j, l), offset in expected.items():
        target = landmark_of(schema, l)
        points = []
        for scene in scenes:
            gen = module.generate(scene.image, {j: l}, num, seed=_seed(seed, 104729, j, l), **draws)
            points.append(spatial_points(labeler, gen["positions"]).mean(0).numpy())
            if progress:
                progress(num)
        landmarks = np.stack([scene.landmarks[target].numpy() for scene in scenes])
        per_label[schema.groups[j].labels[l]] = {**scene_following(np.stack(points), landmarks, offset, size), "expected_offset_px": offset}
    values = list(per_label.values())
    return {
        "corr": float(np.mean([v["corr"] for v in values])),
        "offset_error": float(np.mean([v["offset_error"] for v in values])),
        "per_label": per_label,
    }


@torch.no_grad()
def posterior_codes(module, demos: Demos, seed: int = 0, batch: int = 64) -> torch.Tensor:
    """(N, Z) posterior-mean code E[c | x, i] of each demonstration (the mean of
    POSTERIOR_SAMPLES draws, so every latent family, Gaussian, squashed or Gumbel, is read alike)."""
    generator = torch.Generator().manual_seed(seed)
    codes = []
    for start in range(0, len(demos.images), batch):
        _, mean, logvar = module.encode(demos.images[start : start + batch], demos.trajectories[start : start + batch])
        # step 0: the GS temperature of a model loaded for evaluation, as before the network was split out
        codes.append(module.regularizer.posterior(mean, logvar, POSTERIOR_SAMPLES, 0, generator).mean(1))
    return torch.cat(codes)


@torch.no_grad()
def image_code_std(module, demos: Demos, batch: int = 64) -> float:
    """Std of the image code across the demonstrations' scenes, mean over its dimensions (~0: the
    model ignores the scene)."""
    codes = torch.cat([module.image_encoder(demos.images[k : k + batch]) for k in range(0, len(demos.images), batch)])
    return float(codes.std(0).mean())


@torch.no_grad()
def reconstruction_mse(module, demos: Demos, codes: torch.Tensor) -> float:
    """Mean squared error per normalised value of the demonstrations decoded from their codes."""
    i = module.image_encoder(demos.images)
    return float((module.decode(codes, i) - demos.trajectories).pow(2).mean())


# ------------------------------------------------------------------------------- metrics.json
def work_units(schema: TaskSchema, scenes: int, num: int, samplers: tuple[str, ...] = SAMPLERS, workspace: bool = False) -> int:
    """Trajectories the evaluation generates (for a progress bar's total); with the ``mixture``
    sampler among ``samplers`` the single labels are generated twice; ``workspace``: and the workspace scenes'."""
    combos = math.prod(len(schema.groups[schema.group_index(g)].labels) for g in COMPOSED_GROUPS[schema.task])
    spatial = sum(len(g.labels) for g in schema.groups if g.modality == SPATIAL)
    singles = len(schema.labels) * (2 if "mixture" in samplers else 1)
    units = scenes * num * (singles + combos * len(samplers) + spatial + len(compositions(schema, spatial=True)))
    if workspace:
        from weaklfd.sim.workspace import workspace_scenes

        units += len(workspace_scenes(schema.task)) * num * spatial
    return units


def is_simulated(data: str | Path, task: str) -> bool:
    """Whether a dataset folder's task was built by weaklfd's simulator (its ``robot.json`` names the simulated
    demonstrators' variability); imported recordings' scenes are not the simulator's."""
    from weaklfd.robot.metadata import load_metadata

    try:
        return "variability" in load_metadata(data, task)
    except (OSError, ValueError):  # none, or not readable: not a simulated build's
        return False


def available_samplers(module) -> tuple[str, ...]:
    """:data:`~weaklfd.conditioning.SAMPLERS` less ``mixture`` for a model saved without demonstration codes."""
    return tuple(s for s in SAMPLERS if s != "mixture" or module.has_demo_codes)


def _model_and_source(path: str | Path, recipe: str | None) -> tuple:
    """The network to evaluate and metrics.json's ``model`` entry, from a Lightning checkpoint (its bytes read
    once, then used) or an export folder (``weaklfd export``: the entry names the checkpoint the export was made
    from, so a card can check that it describes that export)."""
    if Path(path).is_dir():
        model = WeakLabelModel.from_pretrained(path)
        source = model.info.get("source") or {}
        epoch = source.get("epoch")
        return model.net, {
            "variant": model.variant,
            "recipe": recipe if recipe is not None else source.get("recipe"),
            "epoch": None if epoch is None else int(epoch) + 1,
            "global_step": source.get("global_step"),
            "checkpoint": source.get("checkpoint"),
            "checkpoint_sha256": source.get("checkpoint_sha256"),
            "export": str(path),
            "export_dtype": model.info.get("dtype"),
            "weights_sha256": sha256_file(Path(path) / WEIGHTS_FILE),
        }
    raw = read_checkpoint(path)
    return WeakLabelModel.from_checkpoint(raw).net, {
        "variant": variant_name(dict(raw["hyper_parameters"])),
        "recipe": recipe,
        "epoch": int(raw.get("epoch", -1)) + 1,  # epochs completed (Lightning stores the 0-based index)
        "global_step": int(raw.get("global_step", 0)),
        "checkpoint": str(path),
        "checkpoint_sha256": sha256_file(path),
    }


def evaluate_model(
    ckpt: str | Path,
    data: str | Path = "weak-label-lfd",
    num: int = 100,
    seed: int = 0,
    recipe: str | None = None,
    progress: Progress | None = None,
    on_start: Callable[[int], None] | None = None,
    spread: float = 1.0,
    emphasis: float | None = None,
) -> dict:
    """The whole evaluation of one checkpoint, as the ``metrics.json`` dict (NaN where undefined).

    Args:
        ckpt: a weaklfd checkpoint.
        data: local dataset folder with the test scenes.
        num: trajectories per scene and label (paper: 1000).
        seed: seed of every latent draw.
        recipe: the recipe the model was trained from, recorded as given.
        progress: ``advance(n)`` called after every n generated trajectories.
        on_start: called once with the total number of trajectories, before generation starts.
        spread: scale of every latent draw's deviation from its Gaussian's mean (1: the paper's
            sampling; smaller draws more typical demonstrations, :mod:`weaklfd.conditioning`).
        emphasis: how far every specified effort label is pushed along its group's axis away from the
            group's other labels (1: the paper's sampling; None: the task's, :func:`~weaklfd.conditioning.default_emphasis`).
    """
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise EvaluationError(f"--num must be a positive integer, got {num}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise EvaluationError(f"--seed must be a non-negative integer, got {seed}")
    spread = check_spread(spread, "--spread")  # a SamplerError: one line from the CLI, like EvaluationError
    check_emphasis(emphasis, "--emphasis")  # one error line before the model is read
    module, model_info = _model_and_source(ckpt, recipe)
    if not module.has_label_gaussians:
        raise EvaluationError(f"checkpoint {ckpt} has no label Gaussians: train it at least one epoch")
    schema = module.schema
    emphasis = drawn_emphasis(schema.groups, check_emphasis(emphasis, "--emphasis", schema.task))  # recorded as drawn
    draws = {"spread": spread, "emphasis": emphasis}
    labeler = make_labeler(module)
    test = load_demos(data, schema, "test", module.channel_min, module.channel_max)
    train = load_demos(data, schema, "train", module.channel_min, module.channel_max)
    reference = load_reference(data, schema.task)  # before minutes of generation: a damaged one is refused now
    scenes = held_out_scenes(test, schema)
    samplers = available_samplers(module)
    simulated = is_simulated(data, schema.task)
    if on_start:
        on_start(work_units(schema, len(scenes), num, samplers, workspace=simulated))
    default = module.default_sampler
    single = single_label_scores(module, labeler, scenes, num, seed, progress, **draws)
    # single labels drawn the other way: around a demonstration's code (mixture) or from the label's Gaussian (Algorithm 1,
    # which every Gaussian sampler draws one label by), whichever is not the default
    other = single_label_other(default)
    single_by_sampler = {other: single_label_scores(module, labeler, scenes, num, seed, progress, sampler=other, **draws)} if other in samplers else {}
    by_sampler = {name: composition_scores(module, labeler, scenes, num, seed, progress, sampler=name, **draws) for name in samplers}
    spatial = composition_scores(module, labeler, scenes, num, seed, progress, spatial=True, **draws)
    workspace = None
    if simulated:  # the workspace scenes are the simulator's renders: they stand for a simulated build's scenes only
        from weaklfd.metrics.workspace import workspace_scores
        from weaklfd.sim.workspace import workspace_scenes

        workspace = workspace_scores(module, labeler, workspace_scenes(schema.task), num, seed, progress, **draws)
    in_scenes = reference.get("test_scenes") or {}
    parts = {"labels": [single, *single_by_sampler.values()], "compositions": by_sampler.values(), "composition_spatial": [spatial]}
    for part, sections in parts.items():
        for entries in sections:
            with_reference(entries, reference.get(part) or {}, (in_scenes.get(part) or {}) if in_scenes else None)
    following = scene_following_scores(module, labeler, scenes, train, num, seed, progress, **draws)
    codes_test, codes_train = posterior_codes(module, test, seed), posterior_codes(module, train, seed)
    axes = [g.axis for g in schema.groups]
    if _has_true_factors(test.true_labels) and _has_true_factors(train.true_labels):
        scores = disentanglement_scores(codes_test.numpy(), test.true_labels, codes_train.numpy(), train.true_labels, axes, seed)
        scores["axis_purity"] = {g.name: float(v) for g, v in zip(schema.groups, scores["axis_purity"])}
    else:  # imported recordings carry no simulator factors (sim_label_* -1): the scores are undefined, not zero
        scores = {name: None for name in ("mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness")}
        scores["axis_purity"] = {g.name: None for g in schema.groups}
    scores["factors"] = [SIM_PREFIX + "label_" + g.name for g in schema.groups]
    return {
        "task": schema.task,
        "model": model_info,
        "data": data_fingerprint(data, schema.task),
        "environment": environment(),  # of this evaluation (in a reproduce study, the machine that trained it too)
        "single": single,
        "single_by_sampler": single_by_sampler,
        "composition": by_sampler[default],
        "sampler": default,
        "completes_how_groups": DEFAULT_COMPLETE,  # unspecified effort / manner groups drawn as one of their labels
        "composition_by_sampler": by_sampler,
        "composition_groups": list(COMPOSED_GROUPS[schema.task]),
        "composition_spatial": spatial,
        "demonstrators": reference_summary(reference),
        "workspace": workspace,  # None: not a simulated build
        "scene_following": following,
        "image_code_std": image_code_std(module, train),
        "disentanglement": scores,
        "reconstruction_mse": reconstruction_mse(module, test, codes_test),
        "num": num,
        "scenes": len(scenes),
        "scene_ids": [s.scene_id for s in scenes],
        "seed": seed,
        "spread": spread,
        "emphasis": emphasis,
        "units": {"mae": "normalised image coordinates (u / width, v / height)", "acc": "fraction of trajectories", "variety": "std across draws per normalised value ([-1, 1] channels)",
                  "reconstruction_mse": "per normalised value ([-1, 1] channels)", "mutual information": "nats"},
    }


def strict(value):
    """A copy of nested dicts/lists with NaN and inf replaced by None (JSON null) and numpy scalars
    made Python numbers, so ``json.dumps(..., allow_nan=False)`` accepts it."""
    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if isinstance(value, np.ndarray):
        return strict(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_atomic(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Write a file through ``write(tmp)`` into a temporary name beside it, then rename: a failure or
    a kill leaves the old file (or none), never a half-written one."""
    path = Path(path)
    with atomic_path(path) as tmp:  # creates missing folders, and removes them again on a failure
        write(tmp)
    return path


def json_text(value) -> str:
    """The strict JSON text (null for NaN) that :func:`write_json` writes."""
    return json.dumps(strict(value), indent=2, allow_nan=False) + "\n"


def write_json(path: str | Path, value) -> Path:
    """Strict JSON (null for NaN), atomically: the whole file or, on any failure (a full disk), none."""
    text = json_text(value)
    return write_atomic(path, lambda tmp: tmp.write_text(text))


def read_metrics(path: str | Path) -> dict:
    """A metrics.json written by :func:`write_json`; EvaluationError if missing or not strict JSON."""
    path = Path(path)
    try:
        return json.loads(path.read_text(), parse_constant=_refuse_constant)
    except (OSError, ValueError) as err:
        raise EvaluationError(f"cannot read metrics {path}: {' '.join(str(err).split())}") from None


def _refuse_constant(name: str):
    raise ValueError(f"non-standard JSON constant {name}")


def judge(module, image: np.ndarray, positions: torch.Tensor, efforts: torch.Tensor, spec: dict[int, int]) -> list[tuple[bool, str]]:
    """The heuristics' verdict on generated trajectories: per trajectory, whether every specified
    group's heuristic label equals the specified one, and the mismatching groups ("speed=slow").

    Args:
        module: the model that generated them (its effort ranges normalise the efforts).
        image: (H, W, 3) uint8 scene the landmarks are segmented from.
        positions: (N, T, 7) rad.
        efforts: (N, T, 7) N m.
        spec: group index -> specified label index.
    """
    schema = module.schema
    landmarks = torch.from_numpy(object_centroids(image, schema.objects))[None].expand(len(positions), -1, -1)
    pred = make_labeler(module)(torch.as_tensor(positions).double(), torch.as_tensor(efforts), landmarks)  # (N, G)
    out = []
    for row in pred.tolist():
        wrong = [f"{schema.groups[j].name}={schema.groups[j].labels[row[j]]}" for j, l in sorted(spec.items()) if row[j] != l]
        out.append((not wrong, ", ".join(wrong)))
    return out
