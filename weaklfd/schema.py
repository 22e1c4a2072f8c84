"""The label vocabulary and the row schema of the weak-label-lfd datasets.

One :class:`TaskSchema` per task (dabbing, pouring) says which concept groups exist, which labels
each holds, which latent axis c_j each group is tied to, and which hidden factors the simulator
records. The Hugging Face ``Features`` of a dataset config are derived from it, so the builder, the
importer, the validator and the DataModule all read the same definition.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import datasets

T_STEPS = 240  # every trajectory is padded to the longest demonstration (paper: 240 steps)
N_JOINTS = 7
IMAGE_SIZE = 128
SIM_PREFIX = "sim_"  # columns holding the simulator's ground truth: never for training
METADATA_FILE = "robot.json"  # <dataset>/<task>/robot.json: sampling rate, camera, joints (weaklfd.robot.metadata)
VARIABILITIES = ("realistic", "clean")  # how much the simulated demonstrators vary; the first is the default
COOCCURRENCES = ("random", "balanced")  # how a simulated demonstration's unlabelled groups are drawn (weaklfd.sim.labels)
# the groups composed in the compositional experiment (paper: the three effort groups of dabbing)
REFERENCE_FILE = "agreement.json"  # <dataset>/<task>/agreement.json: the demonstrators' reference (weaklfd.sim.reference)
REFERENCE_PER_LABEL = 50  # demonstrations per label of a build's reference simulation
REFERENCE_SCENE_DEMOS = 1000  # about this many in the test scenes for the reference there (weaklfd.sim.reference)
COMPOSED_GROUPS: dict[str, tuple[str, ...]] = {"dabbing": ("force", "duration", "speed"), "pouring": ("cup", "side", "amount")}

JOINT_NAMES: tuple[str, ...] = (
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
)

# batch keys of the DataModules (constants, never literals at the use site)
IMAGE = "image"  # (B, 3, 128, 128) float in [0, 1]
TRAJECTORY = "trajectory"  # (B, T, 14) normalised to [-1, 1]: 7 positions then 7 efforts
LABELS = "labels"  # (B, G) long, -1 where the group has no label
LENGTH = "length"  # (B,) long, true length before padding
DEMO_ID = "demo_id"  # (B,) long, the source demonstration
LANDMARKS = "landmarks"  # (B, n_objects, 2) float: segmented object centres (u, v) in [-1, 1], NaN if unseen


@dataclass(frozen=True)
class LabelGroup:
    """A concept group: mutually exclusive labels tied to one latent axis.

    Attributes:
        name: group name (``force``).
        labels: label words, in class-index order (``("soft", "hard")``).
        axis: index of the latent axis c_j this group is tied to.
        modality: where the concept shows (``spatial``: image + joint angles; ``effort``: joint
            efforts; ``manner``: joint angles).
        emphasised: whether the samplers' emphasis pushes this group's labels along its axis
            (:func:`weaklfd.conditioning.group_emphasis`). False for pouring's side: `sideways` is two motions,
            beside the cup on its left or on its right, at two places on the one axis, and a push from
            the labels' midpoint moves a draw made at one of them by the same amount whichever it is
            (measured to cost compositions, docs/decisions.md, the emphasis row).
    """

    name: str
    labels: tuple[str, ...]
    axis: int
    modality: str
    emphasised: bool = True


@dataclass(frozen=True)
class Factor:
    """A hidden continuous factor the simulator samples for every demonstration."""

    name: str
    unit: str
    doc: str


@dataclass(frozen=True)
class TaskSchema:
    """Everything task-specific about the dataset rows and labels.

    Attributes:
        task: config name (``dabbing`` or ``pouring``).
        groups: concept groups in axis order.
        objects: the objects whose pixel centres are stored, in ``object_px`` row order.
        factors: hidden factors recorded in ``sim_<name>`` columns.
        demos_per_label: train demonstrations per label (paper: 10 dabbing, 20 pouring).
        test_scenes: held-out scenes in the test split.
    """

    task: str
    groups: tuple[LabelGroup, ...]
    objects: tuple[str, ...]
    factors: tuple[Factor, ...]
    demos_per_label: int
    test_scenes: int

    @cached_property
    def labels(self) -> tuple[str, ...]:
        """Every label word, group by group: the ``label`` ClassLabel's names."""
        return tuple(label for group in self.groups for label in group.labels)

    @property
    def num_train(self) -> int:
        return self.demos_per_label * len(self.labels)

    def group_of(self, label: str) -> LabelGroup:
        """The group a label belongs to; ValueError naming the vocabulary for an unknown word."""
        for group in self.groups:
            if label in group.labels:
                return group
        raise ValueError(f"unknown {self.task} label {label!r}; labels are: {', '.join(self.labels)}")

    def group_index(self, name: str) -> int:
        for j, group in enumerate(self.groups):
            if group.name == name:
                return j
        raise ValueError(f"unknown {self.task} group {name!r}; groups are: {', '.join(g.name for g in self.groups)}")

    def features(self) -> datasets.Features:
        """The Hugging Face features of one row of this task's dataset."""
        # imported here, not at the top: the CLI's parsers read this module's constants, and importing
        # datasets (pandas, pyarrow) cost about 1.2 s of every `weaklfd --help`
        import datasets

        cols = {
            "demo_id": datasets.Value("int64"),
            "scene_id": datasets.Value("int64"),
            "image": datasets.Image(),
            "joint_positions": datasets.Array2D(shape=(T_STEPS, N_JOINTS), dtype="float32"),
            "joint_efforts": datasets.Array2D(shape=(T_STEPS, N_JOINTS), dtype="float32"),
            "length": datasets.Value("int32"),
            "group": datasets.ClassLabel(names=[g.name for g in self.groups]),
            "label": datasets.ClassLabel(names=list(self.labels)),
            "object_px": datasets.Array2D(shape=(len(self.objects), 2), dtype="float32"),
        }
        cols[SIM_PREFIX + "object_xyz"] = datasets.Array2D(shape=(len(self.objects), 3), dtype="float32")
        for factor in self.factors:
            cols[SIM_PREFIX + factor.name] = datasets.Value("float32")
        for group in self.groups:
            cols[SIM_PREFIX + "label_" + group.name] = datasets.ClassLabel(names=list(group.labels))
        return datasets.Features(cols)

    @property
    def training_columns(self) -> tuple[str, ...]:
        return tuple(c for c in self.features() if not c.startswith(SIM_PREFIX))


DABBING = TaskSchema(
    task="dabbing",
    groups=(
        LabelGroup("lateral", ("left", "right"), axis=0, modality="spatial"),
        LabelGroup("depth", ("front", "behind"), axis=1, modality="spatial"),
        LabelGroup("force", ("soft", "hard"), axis=2, modality="effort"),
        LabelGroup("duration", ("short", "long"), axis=3, modality="effort"),
        LabelGroup("speed", ("slow", "fast"), axis=4, modality="effort"),
    ),
    objects=("red_cube",),
    factors=(
        Factor("offset_lateral_m", "m", "dab point minus cube centre along base_link +y (robot's left = image left)"),
        Factor("offset_depth_m", "m", "dab point minus cube centre along base_link +x (away from the robot = behind)"),
        Factor("peak_force_n", "N", "peak normal force of the press"),
        Factor("hold_steps", "steps", "steps the force is held near its peak"),
        Factor("rise_steps", "steps", "steps from contact to peak force"),
    ),
    demos_per_label=10,
    test_scenes=5,
)

POURING = TaskSchema(
    task="pouring",
    groups=(
        LabelGroup("cup", ("red_cup", "blue_cup"), axis=0, modality="spatial"),
        LabelGroup("side", ("behind", "sideways"), axis=1, modality="manner", emphasised=False),
        LabelGroup("amount", ("fully", "partially"), axis=2, modality="manner"),
    ),
    objects=("red_cup", "blue_cup"),
    factors=(
        Factor("pour_offset_m", "m", "horizontal distance of the container lip from the target cup's centre"),
        Factor("pour_azimuth_rad", "rad", "direction of that offset in base_link: 0 = behind (+x), pi/2 = robot's left"),
        Factor("tilt_rad", "rad", "peak wrist-roll tilt of the held container away from upright"),
        Factor("carry_steps", "steps", "steps to carry the container above the cup"),
        Factor("pour_steps", "steps", "steps the container is held tilted"),
    ),
    demos_per_label=20,
    test_scenes=4,
)

TASKS: dict[str, TaskSchema] = {s.task: s for s in (DABBING, POURING)}


def task_schema(task: str) -> TaskSchema:
    """The schema of a task by name; ValueError listing the tasks for an unknown one."""
    try:
        return TASKS[task]
    except KeyError:
        raise ValueError(f"unknown task {task!r}; tasks are: {', '.join(TASKS)}") from None
