"""Model cards with measured results (``weaklfd card``), rendered by huggingface_hub's ``ModelCard``.

The card is ``model_cards/template.md`` (packaged as ``weaklfd/templates/model_card.md``) filled from
an export folder's ``config.json`` (architecture, variant, axes, data, recipe) and an evaluation's
``metrics.json`` (``weaklfd evaluate --out DIR``)::

    {"task", "model": {"variant", "recipe", "epoch", "checkpoint_sha256"},
     "single": {label: {"acc_mean", "acc_std", "mae"}},
     "composition": {"hard long fast": {"acc_mean", "acc_std"}, ...},
     "disentanglement": {"mig", "sap", "dci_disentanglement", "dci_completeness",
                         "dci_informativeness", "axis_purity": {group: value}},
     "reconstruction_mse", "num", "scenes", "seed"}

An evaluation of a build with the demonstrators' reference adds to every label and composition its
``demonstrators`` share and ``ratio`` (accuracy / share), ``composition_spatial`` (dabbing's compositions of a
spatial label with force, duration and speed), ``demonstrators`` (where the shares come from) and
``workspace`` (the spatial labels over scenes covering the workspace; null for imported data): the card shows
them beside the accuracies and leaves them out for a metrics.json of before them.

Any value may be missing or null: tables show "n/a" and the model-index leaves it out. The YAML
metadata's ``model-index`` holds every label's accuracy, every composition and every
disentanglement score, so the Hub shows them as evaluation results.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any

import yaml
from huggingface_hub import EvalResult, ModelCard, ModelCardData

from weaklfd.atomic import atomic_path
from weaklfd.conditioning import PAPER_DRAWS, default_emphasis
from weaklfd.errors import WeakLFDError
from weaklfd.losses import TERMS
from weaklfd.model.upgrade import is_flat, upgrade_hparams
from weaklfd.pretrained import CONFIG_FILE, OPENREVIEW_URL, PAPER_URL, RECIPE_FILE, WEIGHTS_FILE, WeakLabelModel, _version
from weaklfd.robot.metadata import load_metadata
from weaklfd.schema import METADATA_FILE
from weaklfd.spec import vocabulary

TEMPLATE = Path(__file__).with_name("templates") / "model_card.md"
TASK_TYPE = "robotics"
TASK_NAME = "trajectory generation from weak labels"
DISENTANGLEMENT = ("mig", "sap", "dci_disentanglement", "dci_completeness", "dci_informativeness")
WEAK_ACCURACY = 0.75  # single labels below this are listed as failures in the limitations
WEAK_COMPOSITION = 0.5
TAGS = ["robotics", "learning-from-demonstration", "imitation-learning", "pr2", "trajectory-generation",
        "disentanglement", "weak-supervision", "vae", "simulated-data", "weaklfd", "pytorch", "lightning", "safetensors"]
VARIANT_TEXT = {
    "vae": "a Gaussian latent (reparameterised posterior, KL to N(0, I)) trained without labels (gamma = 0).",
    "aae": "a latent in (-1, 1)^Z pushed towards a uniform prior by a discriminator (adversarial autoencoder), trained without labels (gamma = 0).",
    "gs": "the axes tied to concept groups carry one relaxed categorical each (Gumbel-Softmax, KL to uniform), the rest Gaussian; trained without labels (gamma = 0).",
}


SECTIONS = ("model", "data", "environment", "single", "single_by_sampler", "composition", "composition_by_sampler",
            "composition_spatial", "demonstrators", "scene_following", "disentanglement", "units")


class CardError(WeakLFDError, ValueError):
    """A metrics.json that cannot be read, or that was measured on another model."""


def _reject_constant(name: str):
    raise ValueError(f"{name} is not valid JSON")


def load_metrics(path: str | Path) -> dict:
    """A metrics.json, parsed strictly (NaN/Infinity refused), with a task."""
    path = Path(path)
    if not path.is_file():
        raise CardError(f"metrics file {path} does not exist")
    try:
        metrics = json.loads(path.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError) as err:
        raise CardError(f"{path} is not strict JSON: {' '.join(str(err).split())[:160]}") from None
    if not isinstance(metrics, dict) or not isinstance(metrics.get("task"), str):
        raise CardError(f"{path} is not a weaklfd metrics.json (no task; write one with `weaklfd evaluate --out DIR`)")
    for key in SECTIONS + ("workspace",):  # a part that is not an object is not what `weaklfd evaluate` writes
        if key in metrics and not isinstance(metrics[key], dict) and not (key == "workspace" and metrics[key] is None):
            raise CardError(f"{path}: {key!r} is a {type(metrics[key]).__name__}, expected an object as `weaklfd evaluate` writes it")
    for key in ("single", "composition", "composition_spatial"):
        bad = [name for name, entry in _section(metrics, key).items() if not isinstance(entry, dict)]
        if bad:
            raise CardError(f"{path}: {key}[{bad[0]!r}] is not an object with acc_mean and acc_std")
    return metrics


def _number(value: Any) -> float | None:
    """A finite number, or None for anything else (null, missing, text)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return None
    return float(value)


def _section(metrics: dict, key: str) -> dict:
    value = metrics.get(key)
    return value if isinstance(value, dict) else {}


def _fmt(value: Any, digits: int = 3) -> str:
    number = _number(value)
    return "n/a" if number is None else f"{number:.{digits}f}"


def _mean_std(entry: Any) -> str:
    entry = entry if isinstance(entry, dict) else {}
    mean, std = _number(entry.get("acc_mean")), _number(entry.get("acc_std"))
    if mean is None:
        return "n/a"
    return f"{mean:.3f} ± {std:.3f}" if std is not None else f"{mean:.3f}"


def _has_reference(entries: dict) -> bool:
    """Whether any entry carries the demonstrators' share (metrics.json of before the reference: none)."""
    return any(isinstance(e, dict) and _number(e.get("demonstrators")) is not None for e in entries.values())


def _ratio(entry: Any) -> str:
    """``0.97x``: the entry's accuracy over the demonstrators' share ("n/a" where unknown)."""
    number = _number(entry.get("ratio")) if isinstance(entry, dict) else None
    return "n/a" if number is None else f"{number:.2f}x"


def _share(entry: Any) -> str:
    return _fmt(entry.get("demonstrators") if isinstance(entry, dict) else None)


def _norm(name: Any) -> str:
    return str(name).lower().replace("-", "_").replace(" ", "_")


def check_metrics(metrics: dict, config: dict) -> None:
    """Refuse a metrics.json measured on another task, variant or checkpoint than the export."""
    if metrics["task"] != config.get("task"):
        raise CardError(f"metrics.json is for {metrics['task']}, the model is a {config.get('task')} model")
    model = _section(metrics, "model")
    if model.get("variant") and _norm(model["variant"]) != _norm(config.get("variant")):
        raise CardError(f"metrics.json is for variant {model['variant']}, the model is {config.get('variant')}")
    measured = model.get("checkpoint_sha256")
    exported = (config.get("source") or {}).get("checkpoint_sha256")
    if measured and exported and measured != exported:
        raise CardError(f"metrics.json was measured on checkpoint {measured[:12]}..., the model was exported from {exported[:12]}...")


# ----------------------------------------------------------------------------------- model-index
def eval_results(metrics: dict, dataset_id: str, dataset_name: str) -> list[EvalResult]:
    """Every non-null number of metrics.json as a Hub evaluation result (test split of the task)."""
    task = metrics["task"]
    common = dict(task_type=TASK_TYPE, task_name=TASK_NAME, dataset_type=dataset_id, dataset_name=dataset_name,
                  dataset_config=task, dataset_split="test")
    out: list[EvalResult] = []

    def add(metric_type: str, name: str, value: Any) -> None:
        number = _number(value)
        if number is not None:
            out.append(EvalResult(metric_type=metric_type, metric_name=name, metric_value=round(number, 4), **common))

    for label, entry in _section(metrics, "single").items():
        entry = entry if isinstance(entry, dict) else {}
        add("accuracy", f"accuracy: {label}", entry.get("acc_mean"))
        add("mae", f"landmark MAE of misclassified (normalised image coordinates): {label}", entry.get("mae"))
    for combo, entry in _section(metrics, "composition").items():
        add("accuracy", f"composition accuracy{_sampler_note(metrics)}: {combo}", (entry or {}).get("acc_mean") if isinstance(entry, dict) else None)
    dis = _section(metrics, "disentanglement")
    for key in DISENTANGLEMENT:
        add(key, key.replace("_", " ").replace("dci", "DCI").replace("mig", "MIG").replace("sap", "SAP"), dis.get(key))
    purity = dis.get("axis_purity") if isinstance(dis.get("axis_purity"), dict) else {}
    for group, value in purity.items():
        add("axis_purity", f"axis purity: {group}", value)
    add("mse", "reconstruction MSE (normalised trajectories, test)", metrics.get("reconstruction_mse"))
    return out


# ----------------------------------------------------------------------------------- tables
def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _single_table(metrics: dict, config: dict) -> str:
    single = _section(metrics, "single")
    if not single:
        return "Not measured."
    group_of = {label: g["name"] for g in config["labels"]["groups"] for label in g["labels"]}
    reference = _has_reference(single)
    rows = []
    for label, entry in single.items():
        entry = entry if isinstance(entry, dict) else {}
        rows.append([group_of.get(label, "?"), label, _mean_std(entry), _fmt(entry.get("mae"))] + ([_share(entry), _ratio(entry)] if reference else []))
    header = ["group", "label", "accuracy (mean ± std over scenes)", "landmark MAE of misclassified (normalised image coords)"]
    if not reference:
        return _table(header, rows)
    return _reference_text(metrics) + "\n\n" + _table(header + ["demonstrators' share", "ratio"], rows)


def _reference_text(metrics: dict) -> str:
    """What the demonstrators' share and the ratio beside the accuracies are."""
    reference = _section(metrics, "demonstrators")
    source = f"; measured on {reference['source']}" if isinstance(reference.get("source"), str) else ""
    rows = f", {reference['rows']} demonstrations" if _number(reference.get("rows")) is not None else ""
    return ("Beside each accuracy: the demonstrators' share (how often the heuristics agree with the demonstrators' own "
            f"intent, the score of a model that copied them exactly{source}{rows}) and the ratio accuracy / share "
            "(1.00x: as the demonstrators; a model that generates the typical demonstration can exceed 1).")


def _sampler_note(metrics: dict) -> str:
    """`` (product sampler)`` after the name of a composition figure, when metrics.json names its sampler."""
    return f" ({metrics['sampler']} sampler)" if isinstance(metrics.get("sampler"), str) else ""


def _composition_table(metrics: dict) -> str:
    comp = _section(metrics, "composition")
    if not comp:
        return "Not measured (compositions are measured for dabbing's force, duration and speed)."
    by_sampler = metrics.get("composition_by_sampler") if isinstance(metrics.get("composition_by_sampler"), dict) else {}
    reference = _has_reference(comp) or any(_has_reference(v) for v in by_sampler.values() if isinstance(v, dict))

    def cell(entry: Any) -> str:  # accuracy, and its ratio to the demonstrators' share where known
        return _mean_std(entry) + (f" ({_ratio(entry)})" if reference and _number((entry or {}).get("ratio")) is not None else "")

    share = (lambda k: [_share(comp.get(k))]) if reference else (lambda k: [])
    first = ["labels"] + (["demonstrators' share"] if reference else [])
    note = (" In brackets: the ratio accuracy / the demonstrators' share of the composition." if reference else "")
    if not by_sampler:
        return _table(first + ["accuracy: all labels match (mean ± std over scenes)"], [[k] + share(k) + [cell(v)] for k, v in comp.items()]) + _spatial_table(metrics)
    default = metrics.get("sampler")
    names = list(by_sampler)
    header = first + [f"{n} (default)" if n == default else n for n in names]
    rows = [[k] + share(k) + [cell((by_sampler[n] or {}).get(k) or {}) for n in names] for k in comp]
    return (
        "Accuracy: the share of trajectories whose composed labels all match (mean ± std over scenes), for "
        "each sampler: `paper` is the paper's Algorithm 2 (the specified axes from their labels' Gaussians, "
        "the rest from the prior), `conditional` draws the rest from the aggregate posterior given the "
        "specified axes, `product` samples the product of the labels' Gaussians, `marginal` the product of "
        "each label's Gaussian marginalised off the other specified groups' axes, `mixture` draws around "
        "the labels' training demonstrations' codes. The model-index holds "
        f"the default sampler's (`{default}`).{note}\n\n" + _table(header, rows) + _spatial_table(metrics)
    )


def _spatial_table(metrics: dict) -> str:
    """dabbing's compositions of a spatial label with force, duration and speed, folded ("" where not measured)."""
    spatial = _section(metrics, "composition_spatial")
    if not spatial:
        return ""
    ratios = [r for r in (_number(e.get("ratio")) for e in spatial.values()) if r is not None]
    summary = f": ratio to the demonstrators min {min(ratios):.2f}x, mean {sum(ratios) / len(ratios):.2f}x" if ratios else ""
    rows = [[k, _mean_std(e), _share(e), _ratio(e)] for k, e in spatial.items()]
    return (
        f"\n\n<details><summary>The {len(spatial)} compositions of a spatial label with the others{_sampler_note(metrics)}"
        f"{summary}</summary>\n\n" + _table(["labels", "accuracy: all four match (mean ± std over scenes)", "demonstrators' share", "ratio"], rows)
        + "\n\n</details>"
    )


def _workspace_text(metrics: dict) -> str:
    """A paragraph on the spatial labels over the workspace scenes ("" where not measured: imported data, older metrics)."""
    workspace = _section(metrics, "workspace")
    spatial = workspace.get("spatial") if isinstance(workspace.get("spatial"), dict) else {}
    if not spatial:
        return ""
    labels = ", ".join(f"{label} {_fmt((e or {}).get('acc_mean'))} (worst scene {_fmt((e or {}).get('worst_scene'), 2)})"
                       for label, e in spatial.items())
    slope = workspace.get("slope") if isinstance(workspace.get("slope"), dict) else {}
    return (
        f"Each spatial label generated on {workspace.get('scenes', 'n/a')} held-out scenes on a grid over the whole workspace "
        f"({workspace.get('num', 'n/a')} samples per scene and label), beyond the few test scenes above. Accuracy (mean over the "
        f"scenes) and the lowest of any scene: {labels}. Slope of the generated point against the landmark's pixel position "
        f"across the scenes (1: it follows the object, 0: it ignores it): u {_fmt(slope.get('u'), 2)}, v {_fmt(slope.get('v'), 2)}."
    )


def _disentanglement_table(metrics: dict) -> str:
    dis = _section(metrics, "disentanglement")
    purity = dis.get("axis_purity") if isinstance(dis.get("axis_purity"), dict) else {}
    if all(_number(dis.get(key)) is None for key in DISENTANGLEMENT) and all(_number(v) is None for v in purity.values()):
        return "Not measured."
    rows = [[key, _fmt(dis.get(key))] for key in DISENTANGLEMENT]
    rows += [[f"axis purity: {group}", _fmt(value)] for group, value in purity.items()]
    return (
        "On the encoder means of the held-out demonstrations, against the simulator's hidden factors "
        "(`sim_*` columns): MIG, SAP and DCI as in disentanglement_lib; axis purity is the share of "
        "the aligned axis' information that is about its own factor.\n\n" + _table(["score", "value"], rows)
    )


def _axes_table(model: WeakLabelModel) -> str:
    separation = model.net.label_gaussians.separation().tolist() if model.net.has_label_gaussians else [None] * len(model.schema.groups)
    rows = [[f"c{g.axis}", g.name, ", ".join(g.labels), g.modality, _fmt(d, 2)] for g, d in zip(model.schema.groups, separation)]
    free = model.net.config.latent_dim - len(model.schema.groups)
    return _table(["axis", "concept group", "labels", "shows in", "d'"], rows) + (
        f"\n\nThe other {free} axes of c are not tied to any label." if free > 0 else ""
    )


def recipe_losses(model_dir: Path) -> list[dict] | None:
    """The loss terms of the export's recipe (``recipe.yaml``; a flat recipe of before the split is mapped), or None."""
    path = model_dir / RECIPE_FILE
    try:
        model = (yaml.safe_load(path.read_text(encoding="utf-8")) or {}).get("model") or {}
        if isinstance(model, dict) and is_flat(model):
            model = upgrade_hparams(model, str(path))
        losses = model.get("losses") if isinstance(model, dict) else None
    except (OSError, yaml.YAMLError, WeakLFDError, AttributeError):
        return None
    return losses if isinstance(losses, list) else None


def _loss_text(losses: list[dict] | None, config) -> str:
    if losses is None:
        return "The loss is the recipe's (not found beside the export)."
    names = [(str(t.get("class_path", "")).rpartition(".")[2], (t.get("init_args") or {}).get("weight")) for t in losses if isinstance(t, dict)]
    terms = [f"{w} x {TERMS[n].summary if n in TERMS else n}" for n, w in names]
    norm = "; the image code is standardised over the batch (`image_code_norm`)" if config.image_code_norm else ""
    return "Loss: " + " + ".join(terms) + norm + "."


ENCODER_TEXT = {"conv": "A convolutional image encoder (the paper's)", "keypoints": "A keypoint image encoder (convolutions and a spatial softmax)",
                "keypoints+norm": "A keypoint image encoder (group-normalised convolutions and a spatial softmax)"}


def _architecture(model: WeakLabelModel, losses: list[dict] | None) -> str:
    config = model.net.config
    steps, channels = config.trajectory_shape
    return (
        f"An image-conditioned variational autoencoder over PR2 right-arm trajectories ({steps} steps x "
        f"{channels} channels: 7 joint angles and 7 joint efforts, normalised per channel to [-1, 1]). "
        f"{ENCODER_TEXT[config.image_encoder + ('+norm' if config.keypoint_norm else '')]} maps the 128x128 RGB scene"
        f"{f' (average-pooled to {128 // config.keypoint_pool}x{128 // config.keypoint_pool})' if config.keypoint_pool != 1 else ''}"
        f" to a code i (|i| = {config.image_code_dim}"
        f"{', standardised with its training statistics' if config.image_code_norm else ''}"
        f"{', learnt from the scene loss alone' if config.image_code_detached else ''}); "
        f"a trajectory encoder maps the trajectory to tau (|tau| = {config.trajectory_code_dim}); an MLP maps "
        f"(i, tau) to the posterior over the latent c (|c| = {config.latent_dim}); a temporal convolutional "
        f"decoder maps (c, i) back to the trajectory. In training, one classifier head per concept group reads its own "
        f"axis c_j. {_loss_text(losses, config)} After training, one Gaussian over c per label (fitted to the posterior samples of "
        f"that label's demonstrations) is stored with the weights; generation draws c from them."
    )


def _variant_text(config: dict, model: WeakLabelModel, losses: list[dict] | None) -> str:
    variant = str(config.get("variant", ""))
    family = variant.removesuffix("_weak")
    text = VARIANT_TEXT.get(family, f"regulariser {model.net.config.regularizer['class_path']}.")
    gamma = next(((t.get("init_args") or {}).get("weight") for t in losses or [] if str(t.get("class_path")).endswith("WeakLabels")), None)
    if variant.endswith("_weak"):
        text = text.replace("trained without labels (gamma = 0)", "trained with the weak labels" + (f" (gamma = {gamma})" if gamma is not None else ""))
    return text


# ----------------------------------------------------------------------------------- the data's effort model
def _sha256_text(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_text(encoding="utf-8").encode()).hexdigest()  # as the export records it
    except (OSError, UnicodeDecodeError):
        return None


def data_effort_model(config: dict, data_dir: str | Path | None = None, strict: bool = True) -> dict | None:
    """The ``effort_model`` of the training data's ``robot.json`` (what the simulator put in the efforts:
    gravity, the counterbalance spring, contact, noise), from ``data_dir`` or else the dataset folder the
    export records (``config.json``'s ``data.dataset``, relative to the working directory).

    The folder must be the data the model was trained on: its dataset card's sha256 must be the one the
    export recorded. With ``strict``, a ``data_dir`` that is not is refused (CardError); otherwise it is
    passed over for the recorded folder. A recorded folder that is missing or has changed gives None
    (the card then says the effort model was not at hand).
    """
    data = config.get("data") or {}
    candidates = ([(Path(data_dir), strict)] if data_dir is not None else []) + (
        [(Path(str(data["dataset"])), False)] if data.get("dataset") else [])
    for folder, refuse in candidates:
        try:
            return _effort_model_of(folder, config["task"], data.get("card_sha256"))
        except CardError:
            if refuse:
                raise
    return None


def _effort_model_of(folder: Path, task: str, recorded: str | None) -> dict:
    if not folder.is_dir():
        raise CardError(f"--data {folder} is not a dataset folder")
    found = _sha256_text(folder / "README.md")
    if recorded and found != recorded:
        raise CardError(f"--data {folder} is not the data the model was trained on (dataset card sha256 "
                        f"{(found or 'missing')[:12]}..., the export records {recorded[:12]}...)")
    try:
        meta = load_metadata(folder, task)
    except (FileNotFoundError, ValueError) as err:
        raise CardError(f"--data {folder}: {' '.join(str(err).split())[:160]}") from None
    effort = meta.get("effort_model")
    return effort if isinstance(effort, dict) else {}


def _joint_list(names) -> str:
    short = [str(n).removeprefix("r_").removesuffix("_joint").replace("_", " ") for n in names]
    return " and ".join(short) if len(short) <= 2 else ", ".join(short[:-1]) + " and " + short[-1]


def effort_model_text(effort: dict | None) -> str:
    """What the simulated efforts are made of, in words, from the data's ``robot.json`` ``effort_model``
    (None: not found)."""
    if effort is None:
        return (f"The training data's `{METADATA_FILE}`, which records how its efforts were simulated, was not at hand "
                "when this card was rendered: the dataset card describes them.")
    if not effort:
        return f"The training data's `{METADATA_FILE}` does not describe how its efforts were made: see the dataset card."
    spring = effort.get("counterbalance")
    noise = _number(effort.get("effort_noise_std_nm"))
    noise_text = f" plus sensor noise (std {noise:g} N m)" if noise is not None else ""
    if isinstance(spring, dict) and spring.get("joints"):
        share = _number(spring.get("cancelled_fraction_of_link_gravity"))
        cancels = f"{share:.0%} of the links' gravity torque" if share is not None else "part of the links' gravity torque"
        gravity = (f"the gravity torques of the link masses (and of a carried payload) less the shoulder's counterbalance spring, "
                   f"which cancels {cancels} on the {_joint_list(spring['joints'])} joints")
    else:
        gravity = "the gravity torques of the link masses (and of a carried payload), with no counterbalance spring"
    return f"As the data's `{METADATA_FILE}` records it, efforts are {gravity}, plus J^T F contact forces{noise_text}."


def _spring_limitation(effort: dict | None) -> str:
    spring = (effort or {}).get("counterbalance")
    if effort is None or not effort:
        return "its efforts are modelled as the dataset card describes (gravity and contact torques, not measured ones)"
    if isinstance(spring, dict) and spring.get("joints"):
        share = _number(spring.get("cancelled_fraction_of_link_gravity"))
        return (f"the simulator models the shoulder counterbalance spring as cancelling a fixed "
                f"{f'{share:.0%}' if share is not None else 'share'} of the links' gravity torque on the "
                f"{_joint_list(spring['joints'])} joints (a real spring's torque depends on its calibration and the pose)")
    return "the simulator does not model the shoulder counterbalance spring"


def _data_text(config: dict, dataset_id: str, effort: dict | None = None) -> str:
    data = config.get("data") or {}
    link = f"[{dataset_id}](https://huggingface.co/datasets/{dataset_id})" if "/" in dataset_id else f"`{dataset_id}`"
    simulated = data.get("simulated")
    lines = [
        f"The `{config['task']}` config of the dataset {link} (its card documents the schema, units, "
        f"normalisation and how each demonstration was simulated). "
        + ("The data is **simulated**: the scene is rendered with OpenCV from the head Kinect2 camera model, "
           "tool paths are solved by inverse kinematics of the real PR2 right arm. " + effort_model_text(effort)
           if simulated is not False else "The dataset card does not say it is simulated: check its provenance."),
        "",
        _table(["", ""], [
            ["dataset folder", f"`{data.get('dataset')}`"],
            ["built by", str(data.get("provenance") or "unknown")],
            ["dataset card sha256", f"`{data.get('card_sha256') or 'unknown'}`"],
        ]),
    ]
    return "\n".join(lines)


def _recipe_text(model_dir: Path, config: dict) -> str:
    source = config.get("source") or {}
    facts = _table(["", ""], [
        ["recipe", f"`{source.get('recipe') or 'unknown'}`"],
        ["epoch (0-based) of the checkpoint", str(source.get("epoch"))],
        ["optimiser steps", str(source.get("global_step"))],
        ["checkpoint sha256", f"`{source.get('checkpoint_sha256') or 'unknown'}`"],
        ["exported weights", f"{config.get('dtype', 'float32')} safetensors, no optimiser state"],
        ["exported weights sha256", f"`{weights_sha256(model_dir) or 'unknown'}`"],
    ])
    recipe = model_dir / RECIPE_FILE
    if not recipe.is_file():
        return facts + "\n\nThe resolved recipe was not found beside the checkpoint."
    return (
        facts + "\n\n<details><summary>The resolved recipe (LightningCLI config)</summary>\n\n```yaml\n"
        + recipe.read_text(encoding="utf-8").rstrip() + "\n```\n\n</details>"
    )


def _limitations(metrics: dict, config: dict, effort: dict | None = None) -> list[str]:
    items = [
        f"**Simulated data only.** The model has never seen a real PR2; {_spring_limitation(effort)} and contact "
        "is reduced to a force profile, so the efforts of a real robot differ. Do not run its trajectories on hardware unchecked.",
        "**Heuristic metrics.** Accuracies are the paper's hand-designed heuristics (appendix B) applied "
        "to generated trajectories" + (" (pouring has none in the paper: ours are defined the same way)" if config["task"] == "pouring" else "")
        + "; they judge the joint efforts and the projected dab or pour point, not task success, and a "
        "trajectory near a threshold can flip.",
        f"The spread is over {metrics.get('scenes', 'the')} held-out test scenes with {metrics.get('num', 'n/a')} "
        f"samples per scene and label (seed {metrics.get('seed', 'n/a')}): few scenes, so the std is rough.",
    ]
    draws = [f"{name} {metrics[name]:g}" for name, paper in PAPER_DRAWS.items() if _number(metrics.get(name)) not in (None, paper)]
    if draws:
        items.append(f"**Not the paper's sampling.** These figures were measured with the latent draws at {', '.join(draws)} "
                     f"(1: the paper's); `weaklfd generate` draws at spread 1 and emphasis {default_emphasis(config['task']):g} "
                     "(the how labels only: force, duration, speed; pouring's amount) unless given `--spread` / `--emphasis`.")
    if metrics.get("completes_how_groups"):
        if metrics.get("sampler") == "mixture":
            items.append("**Drawn around demonstrations.** The default `mixture` sampler draws each label around one of "
                         "its training demonstrations' codes, and a composition around a tuple of demonstrations that agree "
                         "on the specified axes, of demonstrations whose codes read as every asked label (pouring sideways "
                         "is two motions, beside the cup on its left or on its right, which one Gaussian per label "
                         "averages); `--sampler marginal` draws from the labels' "
                         "Gaussians, `--sampler paper` the paper's Algorithms 1 and 2 as they are.")
        else:
            items.append("**Unspecified how labels.** With the default `marginal` sampler each draw gives every how group "
                         "(force, duration, speed; pouring's side and amount) "
                         "a specification leaves out one of its labels (as often as the training demonstrations carry it); "
                         "`--sampler paper` draws the paper's Algorithms 1 and 2 as they are.")
    failed = [f"{label} ({_mean_std(e)})" for label, e in _section(metrics, "single").items()
              if isinstance(e, dict) and _number(e.get("acc_mean")) is not None and e["acc_mean"] < WEAK_ACCURACY]
    if failed:
        items.append(f"**What failed:** single labels below {WEAK_ACCURACY:.2f} accuracy: {', '.join(failed)}.")
    missing = [label for label, e in _section(metrics, "single").items() if not isinstance(e, dict) or _number(e.get("acc_mean")) is None]
    if missing:
        items.append(f"Not measured (null in metrics.json): {', '.join(missing)}.")
    weak = [f"{k} ({_mean_std(e)})" for k, e in _section(metrics, "composition").items()
            if isinstance(e, dict) and _number(e.get("acc_mean")) is not None and e["acc_mean"] < WEAK_COMPOSITION]
    if weak:
        items.append(f"**Compositions below {WEAK_COMPOSITION:.2f}{_sampler_note(metrics)}:** {', '.join(weak)}.")
    if config.get("dtype") == "float16":
        check = config.get("float16_check") or {}
        items.append(
            f"The weights are stored in float16; on {check.get('trajectories', 'n/a')} trajectories the float16 "
            f"model gave the same heuristic label as the float32 checkpoint in {_fmt(check.get('agreement'), 4)} of the cases."
        )
    return items


def _example_spec(config: dict) -> str:
    return "press softly and slowly behind the cube" if config["task"] == "dabbing" else "pour partially into the blue cup from behind"


# ----------------------------------------------------------------------------------- identity
LOAD_ID = re.compile(r"[A-Za-z0-9_.~-]+(/[A-Za-z0-9_.~-]+)*/?")  # a Hub repo id or a plain relative/absolute path
CARD_KEY = "weaklfd"  # the card metadata's block naming the model it describes


def check_load_id(load_id: str) -> str:
    """``load_id`` if it is a Hub repo id or a plain path (letters, digits, ``_ . ~ -`` and ``/``); it is
    pasted into the card's Python example and shell command, so anything else (quotes, spaces,
    backslashes, newlines) is refused."""
    text = str(load_id)
    if not (LOAD_ID.fullmatch(text) or (text.startswith("/") and LOAD_ID.fullmatch(text[1:]))) or ".." in text.split("/"):
        raise CardError(f"--load-id {text!r} is neither a Hub repo id (user/name) nor a plain path (letters, digits, _ . ~ - and /)")
    return text


def default_load_id(model_dir: str | Path) -> str:
    """The export folder as the card's load id, when it is a plain path (else CardError: give one)."""
    try:
        return check_load_id(str(model_dir))
    except CardError:
        raise CardError(f"the folder {str(model_dir)!r} is not a plain path to paste into the card's example: "
                        "give --load-id (a Hub repo id or a plain path)") from None


def weights_sha256(model_dir: str | Path) -> str | None:
    """sha256 of the export's ``model.safetensors`` (the bytes users download), None without one."""
    path = Path(model_dir) / WEIGHTS_FILE
    if not path.is_file():
        return None
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def card_identity(model_dir: str | Path) -> dict:
    """What a card records of the model it describes (its metadata's ``weaklfd`` block): the sha256 of
    the exported weights and of ``config.json``; :func:`weaklfd.publish.check_model_folder` compares them."""
    model_dir = Path(model_dir)
    config = model_dir / CONFIG_FILE
    return {"weights_sha256": weights_sha256(model_dir),
            "config_sha256": hashlib.sha256(config.read_bytes()).hexdigest() if config.is_file() else None}


# ----------------------------------------------------------------------------------- card
def render_card(model_dir: str | Path, metrics: dict, dataset_id: str = "weak-label-lfd", load_id: str | None = None,
                data_dir: str | Path | None = None, strict_data: bool = True) -> ModelCard:
    """The card of an export folder with the numbers of an evaluation.

    Args:
        model_dir: an export folder (``weaklfd export``).
        metrics: a parsed metrics.json (:func:`load_metrics`).
        dataset_id: the dataset's Hub id (``user/weak-label-lfd``) or folder name, for the metadata.
        load_id: what the card tells users to pass to ``from_pretrained`` (default: the folder); a Hub
            repo id or a plain path (:func:`check_load_id`).
        data_dir: the training data's folder, whose ``robot.json`` describes the simulated efforts
            (:func:`data_effort_model`); None: the folder the export records, if it is here unchanged.
        strict_data: refuse a ``data_dir`` that is not the training data (False: pass it over).
    """
    model_dir = Path(model_dir)
    load_id = check_load_id(load_id) if load_id is not None else default_load_id(model_dir)
    model = WeakLabelModel.from_pretrained(model_dir)
    config = json.loads((model_dir / CONFIG_FILE).read_text(encoding="utf-8"))
    check_metrics(metrics, config)
    effort = data_effort_model(config, data_dir, strict_data)
    losses = recipe_losses(model_dir)
    task, variant = config["task"], config["variant"]
    name = f"weaklfd-{task}-{variant}"
    dataset_name = f"weak-label-lfd ({task}, simulated, held-out test scenes)"
    data = ModelCardData(
        model_name=name,
        library_name="weaklfd",
        license="mit",
        pipeline_tag="robotics",
        tags=TAGS + [task, variant, "arxiv:2006.09107"],
        datasets=[dataset_id],
        metrics=sorted({r.metric_type for r in eval_results(metrics, dataset_id, dataset_name)}),
        eval_results=eval_results(metrics, dataset_id, dataset_name) or None,
        **{CARD_KEY: card_identity(model_dir)},
    )
    values = dict(
        model_name=name, task=task, variant=variant, paper_url=PAPER_URL, openreview_url=OPENREVIEW_URL,
        architecture=_architecture(model, losses), variant_text=_variant_text(config, model, losses), axes_table=_axes_table(model),
        data_text=_data_text(config, dataset_id, effort), recipe_text=_recipe_text(model_dir, config),
        evaluation_intro=(
            f"Generated trajectories judged by the heuristics on the held-out test scenes of the simulated "
            f"dataset: {metrics.get('num', 'n/a')} samples per scene and label, {metrics.get('scenes', 'n/a')} scenes, "
            f"seed {metrics.get('seed', 'n/a')} (`weaklfd evaluate`; checkpoint epoch {_section(metrics, 'model').get('epoch', 'n/a')})."
        ),
        single_table=_single_table(metrics, config), composition_table=_composition_table(metrics),
        workspace_text=_workspace_text(metrics),
        disentanglement_table=_disentanglement_table(metrics),
        other_numbers=f"Reconstruction MSE of the test demonstrations (normalised trajectories, as `weaklfd evaluate` "
        f"reports it): {_fmt(metrics.get('reconstruction_mse'))}.",
        load_id=load_id, load_id_literal=json.dumps(load_id), example_spec=_example_spec(config), vocabulary=vocabulary(model.schema),
        limitations=_limitations(metrics, config, effort), weaklfd_version=_version(),
    )
    return ModelCard.from_template(data, template_str=TEMPLATE.read_text(encoding="utf-8"), **values)


def write_card(model_dir: str | Path, metrics_path: str | Path | None, out: str | Path, dataset_id: str = "weak-label-lfd",
               load_id: str | None = None, data_dir: str | Path | None = None, strict_data: bool = True) -> Path:
    """Render the card and write it to ``out`` atomically (``weaklfd card``, ``weaklfd export``); it is re-read
    with ``ModelCard.load`` before it replaces anything. ``metrics_path`` None: a card with nothing measured."""
    metrics = load_metrics(metrics_path) if metrics_path is not None else {"task": json.loads((Path(model_dir) / CONFIG_FILE).read_text(encoding="utf-8")).get("task")}
    card = render_card(model_dir, metrics, dataset_id, load_id, data_dir, strict_data)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        tmp.write_text(str(card), encoding="utf-8")
        ModelCard.load(tmp)  # parses
    return out
