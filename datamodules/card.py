"""The dataset card (README.md) of a weak-label-lfd folder, rendered from ``templates/dataset_card.md``.

The YAML front matter is what ``datasets.load_dataset`` reads offline: ``configs`` (one per task,
dabbing the default, ``data_files`` per split) and ``dataset_info`` (the features of each config,
serialised by ``datasets`` itself). The prose is filled in from :mod:`weaklfd.schema`, so the card
cannot drift from the rows. The text is deterministic: no dates, no absolute paths.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from string import Template
from typing import Any

import datasets
from datasets.info import DatasetInfo, DatasetInfosDict
from datasets.splits import SplitDict, SplitInfo
from huggingface_hub import DatasetCardData

from weaklfd.metrics.heuristics import DabbingThresholds, PouringThresholds
from weaklfd.provenance import package_version
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES, METADATA_FILE, SIM_PREFIX, T_STEPS, TaskSchema, task_schema

TEMPLATE = Path(__file__).parent / "templates" / "dataset_card.md"
DEFAULT_CONFIG = "dabbing"
ORIGINAL_DATA_URL = "https://sites.google.com/view/weak-label-lfd"
TAGS = ("learning-from-demonstration", "weak-supervision", "disentanglement", "pr2", "simulated", "trajectories")
# the thresholds the heuristics in weaklfd.metrics use (dabbing: the paper appendix's values)
DEFAULT_HEURISTIC_THRESHOLDS: dict[str, Any] = {
    "dabbing": asdict(DabbingThresholds()),
    "pouring": asdict(PouringThresholds()),
}
SOURCES = ("simulated", "imported")

_UNITS = {
    "demo_id": "-", "scene_id": "-", "image": "px", "joint_positions": "rad", "joint_efforts": "N m",
    "length": "steps", "group": "-", "label": "-", "object_px": "px", SIM_PREFIX + "object_xyz": "m",
}
_MEANINGS = {
    "demo_id": "index of the demonstration within its task, unique across splits",
    "scene_id": "object placement the demonstration was made in; test scenes never occur in train",
    "image": f"first Kinect2 RGB frame of the demonstration, {IMAGE_SIZE}x{IMAGE_SIZE}",
    "joint_positions": f"right-arm joint angles per time step, padded to T={T_STEPS}",
    "joint_efforts": f"right-arm joint efforts per time step, padded to T={T_STEPS}",
    "length": f"true number of steps before padding (1..{T_STEPS})",
    "group": "concept group of the demonstration's one weak label",
    "label": "the demonstration's one weak label",
}


@dataclass(frozen=True)
class SplitSummary:
    """What the card says about one written split.

    Attributes:
        num_examples: rows.
        num_bytes: Arrow size of the rows (``Dataset.data.nbytes``).
        file_bytes: size of the parquet file(s) on disk.
    """

    num_examples: int
    num_bytes: int
    file_bytes: int


def _dtype(feature: Any) -> str:
    if isinstance(feature, datasets.Image):
        return f"image (PNG) {IMAGE_SIZE}x{IMAGE_SIZE}x3 uint8 RGB"
    if isinstance(feature, datasets.Array2D):
        return f"{feature.dtype} [{', '.join(map(str, feature.shape))}]"
    if isinstance(feature, datasets.ClassLabel):
        return f"class label (int64, {feature.num_classes} classes)"
    return str(feature.dtype)


def _schema_table(schema: TaskSchema, source: str) -> str:
    """Markdown table: every column of the task with its dtype/shape, unit and meaning."""
    sim_note = "simulator ground truth, NOT for training" + ("; empty here (NaN / -1)" if source == "imported" else "")
    meanings = dict(_MEANINGS)
    objects = ", ".join(schema.objects)
    meanings["object_px"] = f"pixel centre (u, v) = (column, row) in `image` of each object, rows: {objects}"
    meanings[SIM_PREFIX + "object_xyz"] = f"object centres in base_link, rows: {objects}"
    units = dict(_UNITS)
    for factor in schema.factors:
        units[SIM_PREFIX + factor.name], meanings[SIM_PREFIX + factor.name] = factor.unit, factor.doc
    for group in schema.groups:
        units[SIM_PREFIX + "label_" + group.name] = "-"
        meanings[SIM_PREFIX + "label_" + group.name] = f"the {group.name} label the motion was generated with"
    rows = ["| column | dtype / shape | unit | meaning |", "|---|---|---|---|"]
    for name, feature in schema.features().items():
        meaning = meanings[name] + (f" ({sim_note})" if name.startswith(SIM_PREFIX) else "")
        rows.append(f"| `{name}` | {_dtype(feature)} | {units[name]} | {meaning} |")
    return "\n".join(rows)


def _labels_table(schema: TaskSchema) -> str:
    rows = ["| group (class) | latent axis | modality | labels (`label` class index) |", "|---|---|---|---|"]
    for j, group in enumerate(schema.groups):
        words = ", ".join(f"`{w}` ({schema.labels.index(w)})" for w in group.labels)
        rows.append(f"| `{group.name}` ({j}) | c{group.axis} | {group.modality} | {words} |")
    return "\n".join(rows)


def _splits_table(summaries: Mapping[str, Mapping[str, SplitSummary]]) -> str:
    rows = ["| config | split | rows | protocol |", "|---|---|---|---|"]
    for task, splits in summaries.items():
        schema = task_schema(task)
        n_train = splits["train"].num_examples if "train" in splits else schema.num_train
        per_label = f"{n_train // len(schema.labels)} per label = " if n_train % len(schema.labels) == 0 else ""
        protocol = {
            "train": f"{per_label}{n_train} demonstrations",
            "test": f"{schema.test_scenes} held-out scenes x 1 per label = {schema.test_scenes * len(schema.labels)}",
        }
        for split, summary in splits.items():
            rows.append(f"| {task} | {split} | {summary.num_examples} | {protocol.get(split, '')} |")
    return "\n".join(rows)


def _thresholds(thresholds: Mapping[str, Any], prefix: str = "") -> list[str]:
    lines = []
    for key, value in thresholds.items():
        if isinstance(value, Mapping):
            lines.extend(_thresholds(value, f"{prefix}{key}."))
        else:
            lines.append(f"- `{prefix}{key}`: {value}")
    return lines


def _size_category(n_rows: int) -> str:
    for limit, name in ((1_000, "n<1K"), (10_000, "1K<n<10K"), (100_000, "10K<n<100K")):
        if n_rows < limit:
            return name
    return "100K<n<1M"


def front_matter(
    summaries: Mapping[str, Mapping[str, SplitSummary]],
    source: str = "simulated",
    metadata_by_task: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """The card's YAML metadata (without the ``---`` fences).

    Args:
        summaries: task -> split -> what was written; a split absent here is absent from the configs.
        source: ``simulated`` or ``imported``.
        metadata_by_task: task -> robot metadata; adds ``fps`` (the sampling rate, as robotics
            datasets on the Hub carry it) and ``robot_type`` when every task has the same rate.
    """
    default = DEFAULT_CONFIG if DEFAULT_CONFIG in summaries else next(iter(summaries))
    configs = []
    for task, splits in summaries.items():
        config: dict[str, Any] = {
            "config_name": task,
            "data_files": [{"split": s, "path": f"{task}/{s}-*.parquet"} for s in splits],
        }
        if task == default:
            config["default"] = True
        configs.append(config)
    infos = DatasetInfosDict()
    for task, splits in summaries.items():
        split_dict = SplitDict()
        for split, summary in splits.items():
            split_dict.add(SplitInfo(name=split, num_bytes=summary.num_bytes, num_examples=summary.num_examples))
        infos[task] = DatasetInfo(
            config_name=task,
            features=task_schema(task).features(),
            splits=split_dict,
            download_size=sum(s.file_bytes for s in splits.values()),
            dataset_size=sum(s.num_bytes for s in splits.values()),
        )
    n_rows = sum(s.num_examples for splits in summaries.values() for s in splits.values())
    tags = [t for t in TAGS if source == "simulated" or t != "simulated"]
    card_data = DatasetCardData(
        pretty_name="weak-label-lfd: PR2 dabbing and pouring demonstrations"
        + (" (simulated)" if source == "simulated" else ""),
        license="mit",
        task_categories=["robotics"],
        tags=tags,
        size_categories=[_size_category(n_rows)],
        configs=configs,
    )
    rates = {float(m["sampling_rate_hz"]) for m in (metadata_by_task or {}).values()}
    if len(rates) == 1:
        rate = rates.pop()
        card_data["fps"] = int(rate) if rate.is_integer() else rate
        card_data["robot_type"] = "pr2"
    infos.to_dataset_card_data(card_data)
    return card_data.to_yaml()


def render_card(
    summaries: Mapping[str, Mapping[str, SplitSummary]],
    source: str = "simulated",
    seed: int | None = 0,
    heuristic_thresholds: Mapping[str, Any] | None = None,
    metadata_by_task: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """The full README.md text of a dataset folder.

    Args:
        summaries: task -> split -> what was written (see :func:`front_matter`).
        source: ``simulated`` (built by weaklfd's simulator) or ``imported`` (real recordings).
        seed: the simulator seed; None for imported recordings.
        heuristic_thresholds: the label heuristics' thresholds to list; the paper's values if None.
        metadata_by_task: task -> the ``robot.json`` content, summarised in the card.
    """
    if source not in SOURCES:
        raise ValueError(f"unknown card source {source!r}; expected one of {', '.join(SOURCES)}")
    version = package_version("weaklfd", "unknown")
    simulated = source == "simulated"
    thresholds = DEFAULT_HEURISTIC_THRESHOLDS if heuristic_thresholds is None else heuristic_thresholds
    tasks = list(summaries)
    values = {
        "front_matter": front_matter(summaries, source, metadata_by_task).rstrip("\n"),
        "sensors": sensors_section(metadata_by_task or {}),
        "title_suffix": "simulated" if simulated else "imported recordings",
        "source_statement": _SIMULATED if simulated else _IMPORTED,
        "url": ORIGINAL_DATA_URL,
        "splits_table": _splits_table(summaries),
        "schema_tables": "\n\n".join(
            f"### `{t}`\n\n{_schema_table(task_schema(t), source)}" for t in tasks
        ),
        "joints_table": "\n".join(
            ["| channel | joint | short name |", "|---|---|---|"]
            + [f"| {i} | `{n}` | {n.removeprefix('r_').removesuffix('_joint')} |" for i, n in enumerate(JOINT_NAMES)]
        ),
        "labels_tables": "\n\n".join(f"### `{t}`\n\n{_labels_table(task_schema(t))}" for t in tasks),
        "thresholds": "\n".join(_thresholds(thresholds)),
        "generation": _GENERATION_SIMULATED if simulated else _GENERATION_IMPORTED,
        "provenance": f"weaklfd {version}, " + (f"simulator seed {seed}" if simulated else "`weaklfd data import`")
        + "".join(sorted({f", {m['variability']} demonstrators" for m in (metadata_by_task or {}).values()
                          if simulated and "variability" in m}))
        + "".join(f", {m['demos_per_label']} train demonstrations per label for {t} (the paper: {task_schema(t).demos_per_label})"
                  for t, m in sorted((metadata_by_task or {}).items()) if simulated and "demos_per_label" in m)
        + "".join(sorted({f", {m['cooccurrence']} co-occurrence of the unlabelled groups (the default: random)"
                          for m in (metadata_by_task or {}).values() if simulated and "cooccurrence" in m})),
        "protocol": "; ".join(
            f"{s.demos_per_label} demonstrations per label for {s.task} ({len(s.labels)} labels = {s.num_train})"
            for s in map(task_schema, ("dabbing", "pouring"))
        ),
        "T": str(T_STEPS),
    }
    return Template(TEMPLATE.read_text(encoding="utf-8")).substitute(values)


def sensors_section(metadata_by_task: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown: the recording setup of each task, from its ``robot.json``."""
    if not metadata_by_task:
        return f"No `{METADATA_FILE}` was written for this folder."
    rows = ["| config | rate (Hz) | torso lift (m) | head pan / tilt (rad) | image | fx, fy, cx, cy (px) | table z (m) |",
            "|---|---|---|---|---|---|---|"]
    for task, m in metadata_by_task.items():
        cam, head = m["camera"], m.get("head", {})
        pan, tilt = head.get("pan_rad"), head.get("tilt_rad")
        rows.append(
            f"| {task} | {m['sampling_rate_hz']:g} | {m['torso_lift_m']:g} | "
            f"{'-' if pan is None else f'{pan:.4f}'} / {'-' if tilt is None else f'{tilt:.4f}'} | "
            f"{cam['width']}x{cam['height']} | {cam['fx']:.2f}, {cam['fy']:.2f}, {cam['cx']:.2f}, {cam['cy']:.2f} | "
            f"{m['table_z_m']:g} |"
        )
    for task, m in metadata_by_task.items():  # where an importer took the camera from (camera_info, or defaults)
        for key, what in (("camera_source", "camera intrinsics"), ("table_z_note", "table height")):
            if m.get(key):
                rows += ["", f"{task}: {what}: {m[key]}."]
    joints = next(iter(metadata_by_task.values()))["joints"]
    rows += ["", "| joint | effort limit (N m) | velocity limit (rad/s) | lower / upper (rad) |", "|---|---|---|---|"]
    for j in joints:
        lo, hi = j["lower_rad"], j["upper_rad"]
        span = "continuous" if lo is None else f"{lo:.4f} / {hi:.4f}"
        rows.append(f"| `{j['name']}` | {j['effort_limit_nm']:g} | {j['velocity_limit_rad_s']:g} | {span} |")
    return "\n".join(rows)


_SIMULATED = (
    "**This data is SIMULATED.** It was generated by weaklfd's simulator from the PR2 right-arm "
    "kinematics (URDF, expressed in `base_link`); it was **not** recorded on a robot. The original "
    f"recordings of the paper are at {ORIGINAL_DATA_URL} and cannot be downloaded here."
)
_IMPORTED = (
    "**These are imported recordings**, packaged by `weaklfd data import` from raw PR2 demonstrations "
    "(see `datamodules/RAW_LAYOUT.md`); they are not simulated, so every `sim_*` column is empty "
    f"(NaN, class -1). The paper's original recordings are described at {ORIGINAL_DATA_URL}."
)
_GENERATION_SIMULATED = """For every demonstration the simulator samples a scene (table, Kinect2 view
from the PR2 head), places the cube (dabbing, over 20 x 24 cm) or the two cups (pouring, 7 x 34 cm,
at least 22 cm apart, both left-right orders equally often) within the right arm's reach and joint
limits at a 0.3 m torso lift (pouring's x range is what both grasps allow: from behind, the tool stands
7 cm beyond the cup and reaches only to x = 0.68 m; sideways, the gripper points forward and the elbow
folds past its limit below x = 0.5 m), and draws the hidden factors (`sim_*` columns) that realise the
demonstration's label. The tool path is solved by damped-least-squares inverse kinematics at every
step, at 10 Hz (240 steps = 24 s; every joint stays within its URDF velocity limit).

**Efforts** are what the PR2's motors would give: the gravity torque of the link masses (and of the
carried container when pouring), minus the passive spring counterbalance of the shoulder lift and
upper-arm roll (modelled as cancelling 90% of the links' gravity torque on those two joints; the
other 10%, the payload's torque and all of the other joints' gravity torques are left to the motors),
plus J^T F_contact (the sponge's push through the Jacobian), plus Gaussian sensor noise (0.15 N m).
Dab forces: clean soft 14-20 N, hard 38-44 N; realistic soft 6-30 N (mean 15), hard 26-44 N (mean
40.5), the press direction drifting up to a few degrees from vertical. No effort exceeds its URDF
limit (30 N m, 10 N m for the wrist joints).

**The first frame** shows the robot's forearm, wrist and gripper (and, pouring, the held container) at
step 0: simple shaded capsules placed by the URDF link frames (forward kinematics) and projected with
the camera model, drawn in front of the objects. A scene is re-drawn when that arm at the nominal start
pose, thickened by 1.5 cm, would hide more than half of an object, so colour segmentation still finds
every object (median centroid error about 0.2-0.5 px, at most about 3 px on the seed-0 build).

**Demonstrators** (`robot.json` -> `variability`): `realistic` (the default build) draws every factor
from a continuous distribution whose tail comes close to, and now and then crosses, its heuristic's
threshold, and adds timing jitter, a hesitation before contact or before tilting (about a third of
the demonstrations), speed that varies within a demonstration (a smooth time warp), slow drifts of
the path and of the press direction and a tremor of force and tilt; `weaklfd data build --variability
clean` gives tidy demonstrators whose factors stay far from the thresholds. The weak label is always
the demonstrator's intent, so on realistic data the heuristics disagree with it now and then (seed 0:
dabbing lateral 100%, depth 98.7%, force 92.7%, duration 97.3%, speed 94.7%; pouring cup 100%, side
100%, amount 97.2% agreement; clean: 100% for every group).

The image is the 640x480 Kinect2 frame cropped to its centred 480x480 square and resized to 128x128:
square pixels, fx = fy = 157.16 px, cx = cy = 63.5 (see `robot.json`). Effort magnitudes follow this
model, not a real PR2's calibration; train and evaluate on the same source."""
_GENERATION_IMPORTED = """Each demonstration folder (first camera frame, joint trajectory, one label
word, optional split and scene) was read, checked and padded by `weaklfd data import`; `object_px`
is the colour-segmentation centroid of each object in the frame (red cube; red then blue cup)."""
