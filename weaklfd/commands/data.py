"""``weaklfd data build|import|export|push|show|agreement``: parse the arguments, call the library, report.

Examples::

    weaklfd data build --out weak-label-lfd --seed 0            # both tasks, simulated
    weaklfd data import raw/ --task dabbing --out my-lfd        # real recordings (RAW_LAYOUT.md)
    weaklfd data import bags/ --format rosbag --labels labels.csv --task dabbing --out my-lfd
    weaklfd data export weak-label-lfd --format lerobot --task dabbing --out lerobot-dabbing
    weaklfd data import lerobot-dabbing --format lerobot --task dabbing --out my-lfd
    weaklfd data push weak-label-lfd --repo-id me/weak-label-lfd
    weaklfd data show weak-label-lfd --task dabbing --index 0 --out demo.png
    weaklfd data agreement weak-label-lfd --task dabbing           # heuristics vs the demonstrators' intent
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rich.table import Table

from weaklfd.console import cli_console

from weaklfd.atomic import atomic_files
from weaklfd.commands import bounded_int
from weaklfd.errors import DatasetError
from weaklfd.limits import MAX_DEMOS_PER_LABEL, MAX_SCENE_REFERENCE
from weaklfd.schema import COOCCURRENCES, REFERENCE_PER_LABEL, REFERENCE_SCENE_DEMOS, TASKS, VARIABILITIES

DEFAULT_OUT = "weak-label-lfd"


def seed_type(text: str) -> int:
    """argparse type of a seed: an integer 0 .. 2**32 - 1 (what numpy's generators take)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer seed") from None
    if not 0 <= value < 2**32:
        raise argparse.ArgumentTypeError(f"seed must be an integer from 0 to {2**32 - 1}, got {value}")
    return value


def _summary(path: Path, seconds: float, verb: str) -> None:
    """Print rows per split per config (read back from the card) and the time taken."""
    from datamodules.validate import CARD_FILE, read_card_metadata

    infos = read_card_metadata(path / CARD_FILE).get("dataset_info", [])
    infos = infos if isinstance(infos, list) else [infos]
    table = Table()
    for column in ("config", "split", "rows"):
        table.add_column(column, justify="right" if column == "rows" else "left")
    for info in infos:
        for split in info.get("splits", []):
            table.add_row(str(info.get("config_name")), str(split["name"]), str(split["num_examples"]))
    console = cli_console()
    console.print(f"{verb} {path} in {seconds:.1f} s")
    console.print(table)


def build(args: argparse.Namespace) -> int:
    """``data build``: simulate and write the dataset folder."""
    from datamodules.build import build_dataset

    start = time.perf_counter()
    path = build_dataset(args.out, seed=args.seed, tasks=tuple(args.task or TASKS), overwrite=args.overwrite,
                         variability=args.variability, demos_per_label=args.demos_per_label,
                         cooccurrence=args.cooccurrence, reference_per_label=args.reference_per_label,
                         reference_scene_demos=args.reference_scene_demos)
    _summary(path, time.perf_counter() - start, "built")
    return 0


IMPORT_FORMATS = ("raw", "rosbag", "lerobot")  # the first is the default
EXPORT_FORMATS = ("lerobot",)
DEFAULT_JOINT_TOPIC = "/joint_states"


def import_(args: argparse.Namespace) -> int:
    """``data import``: package recordings (raw folders, ROS bags or a LeRobot dataset)."""
    start = time.perf_counter()
    if args.format != "rosbag":
        for flag, value, default in (("--joint-topic", args.joint_topic, DEFAULT_JOINT_TOPIC),
                                     ("--image-topic", args.image_topic, None),
                                     ("--camera-info-topic", args.camera_info_topic, None)):
            if value != default:
                raise DatasetError(f"{flag} is read with --format rosbag only, not --format {args.format}")
    if args.format == "raw":
        from datamodules.importer import import_recordings

        if args.labels is not None:
            raise DatasetError("--labels is read with --format rosbag or lerobot; raw recordings keep theirs in label.txt")
        path = import_recordings(Path(args.raw_dir), args.task, args.out, overwrite=args.overwrite)
    elif args.format == "lerobot":
        from datamodules.lerobot_import import import_lerobot

        path = import_lerobot(args.raw_dir, args.task, args.out, labels=args.labels, overwrite=args.overwrite)
    else:
        if args.labels is None:
            raise DatasetError("--format rosbag needs --labels CSV (recording,label[,split]): a bag carries no weak label")
        try:
            from datamodules.rosbag_import import import_rosbags
        except ImportError as err:
            raise DatasetError(f"ROS bag import is not available in this installation ({err})") from None
        path = import_rosbags(Path(args.raw_dir), args.task, args.labels, args.out, overwrite=args.overwrite,
                              joint_topic=args.joint_topic, image_topic=args.image_topic,
                              camera_info_topic=args.camera_info_topic)
    _summary(path, time.perf_counter() - start, "imported")
    return 0


def export(args: argparse.Namespace) -> int:
    """``data export``: write one task of a dataset folder in another format (LeRobot)."""
    from datamodules.lerobot import export_lerobot

    start = time.perf_counter()
    path = export_lerobot(args.dir, args.out, task=args.task, overwrite=args.overwrite)
    info = json.loads((path / "meta" / "info.json").read_text(encoding="utf-8"))
    console = cli_console()
    console.print(f"exported {args.dir} to {path} (LeRobot {info['codebase_version']}) in {time.perf_counter() - start:.1f} s")
    console.print(f"{info['total_episodes']} episodes, {info['total_frames']} frames at {info['fps']} Hz; "
                  f"splits {', '.join(f'{k} {v}' for k, v in info['splits'].items())}")
    return 0


def push(args: argparse.Namespace) -> int:
    """``data push``: validate and upload a dataset folder to the Hub."""
    from weaklfd.hub import push_dataset

    url = push_dataset(args.dir, args.repo_id, token=args.token, private=args.private)
    cli_console().print(f"pushed {args.dir} to {url}")
    return 0


def show(args: argparse.Namespace) -> int:
    """``data show``: draw one demonstration to a PNG."""
    import datasets

    from datamodules.datamodule import load_local
    from datamodules.validate import validate_dataset_dir
    from weaklfd.plots import plot_demonstration

    for flag, path in (("--out", args.out), ("--scene-out", args.scene_out)):
        if path is not None and path.suffix.lower() != ".png":
            raise DatasetError(f"{flag} {path}: the picture is written as PNG; name it *.png")
    validate_dataset_dir(args.dir, args.task)
    datasets.disable_progress_bars()
    splits = load_local(args.dir, args.task)
    if args.split not in splits:
        raise DatasetError(f"{args.dir}: config {args.task!r} has no split {args.split!r} (splits: {', '.join(splits)})")
    ds = splits[args.split]
    if not 0 <= args.index < len(ds):
        raise DatasetError(f"--index {args.index} is out of range: {args.task}/{args.split} has {len(ds)} rows")
    row = ds.with_format("numpy")[args.index]
    label = ds.features["label"].int2str(int(row["label"]))
    group = ds.features["group"].int2str(int(row["group"]))
    title = f"{args.task} demo {int(row['demo_id'])} ({args.split} row {args.index}): label {label}, group {group}"
    outs = [args.out] + ([args.scene_out] if args.scene_out is not None else [])
    with atomic_files(outs) as tmps:  # the figure (and the bare scene) appear whole, or not at all
        plot_demonstration(row["image"], row["joint_positions"], row["joint_efforts"], int(row["length"]), title, tmps[0])
        if args.scene_out is not None:  # the bare 128x128 scene, e.g. for `weaklfd generate --image`
            import cv2

            if not cv2.imwrite(str(tmps[1]), cv2.cvtColor(row["image"], cv2.COLOR_RGB2BGR)):
                raise DatasetError(f"could not write {args.scene_out}")
    for out in outs:
        cli_console().print(f"wrote {out}")
    return 0


def agreement(args: argparse.Namespace) -> int:
    """``data agreement``: the heuristics' agreement with the demonstrators' intent, per group, label and composition."""
    import datasets

    from datamodules.validate import validate_dataset_dir
    from weaklfd.evaluation import write_json
    from weaklfd.metrics.demonstrators import demonstrator_agreement

    validate_dataset_dir(args.dir, args.task)
    datasets.disable_progress_bars()
    out = demonstrator_agreement(args.dir, args.task, splits=tuple(args.split or ("train", "test")))
    table = Table(title=f"{args.task}: heuristic class = demonstrator's intent ({out['rows']} demonstrations)")
    for column in ("", "share", "demonstrations"):
        table.add_column(column, justify="left" if not column else "right")
    for part, word in (("groups", "group"), ("labels", "label"), ("compositions", "composition"),
                       ("composition_spatial", "composition")):
        for name, v in out[part].items():
            table.add_row(f"{word} {name}", "-" if v["share"] is None else f"{v['share']:.3f}", str(v["rows"]))
    cli_console().print(table)
    if args.json is not None:
        write_json(args.json, {"data": str(args.dir), "task": args.task, **out})
        cli_console().print(f"wrote {args.json}")
    return 0


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register ``data`` and its actions on the top-level sub-parsers."""
    parser = verbs.add_parser("data", help="build, import, push, show and check the weak-label-lfd datasets")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    tasks = sorted(TASKS)

    p = actions.add_parser("build", help="simulate the datasets and write the folder")
    p.add_argument("--out", type=Path, default=Path(DEFAULT_OUT), help=f"dataset folder to create (default {DEFAULT_OUT})")
    p.add_argument("--seed", type=seed_type, default=0,
                   help="simulator seed, 0 .. 2**32-1 (same seed, same bytes on one machine and venv; "
                        "a fresh one has built other training-split bytes)")
    p.add_argument("--task", action="append", choices=tasks, help="config to build (repeatable; default: all)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing folder once the new one is complete")
    p.add_argument("--variability", choices=VARIABILITIES, default=VARIABILITIES[0],
                   help="simulated demonstrators: realistic (human-like, default) or clean (tidy, for tests)")
    p.add_argument("--demos-per-label", type=bounded_int(1, MAX_DEMOS_PER_LABEL), default=None, metavar="N",
                   help=f"train demonstrations per label, 1 .. {MAX_DEMOS_PER_LABEL}, each in its own scene (default: the paper's, 10 dabbing, "
                        "20 pouring); the test split is the same for every N")
    p.add_argument("--cooccurrence", choices=COOCCURRENCES, default=COOCCURRENCES[0],
                   help="how a train demonstration's unlabelled groups are drawn: random (default, as demonstrators "
                        "would) or balanced (an experiment: each label's demonstrations cover the other labels evenly)")
    p.add_argument("--reference-per-label", type=bounded_int(0, MAX_DEMOS_PER_LABEL), default=REFERENCE_PER_LABEL, metavar="N",
                   help=f"demonstrations per label of the demonstrators' reference, a separate simulation judged by the "
                        f"heuristics into <task>/agreement.json, 0 .. {MAX_DEMOS_PER_LABEL} (default {REFERENCE_PER_LABEL}; 0: none)")
    p.add_argument("--reference-scene-demos", type=bounded_int(0, MAX_SCENE_REFERENCE), default=REFERENCE_SCENE_DEMOS, metavar="N",
                   help=f"about N demonstrations of the same demonstrators in the build's own test scenes, every label "
                        f"combination alike, judged into agreement.json's test_scenes, 0 .. {MAX_SCENE_REFERENCE} "
                        f"(default {REFERENCE_SCENE_DEMOS}; 0: none)")
    p.set_defaults(run=build)

    p = actions.add_parser("import", help="package recordings: raw folders (datamodules/RAW_LAYOUT.md), ROS bags or a LeRobot dataset")
    p.add_argument("raw_dir", metavar="SOURCE",
                   help="raw: folder of demonstration folders (frame.png, trajectory.csv or .npz, label.txt); "
                        "rosbag: the bag file(s) folder; lerobot: a LeRobot dataset folder or Hub dataset repo id")
    p.add_argument("--task", required=True, choices=tasks, help="the config the recordings are of; their labels must be its words")
    p.add_argument("--out", type=Path, required=True, help="dataset folder to create")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset folder (one weaklfd wrote) once the new one is complete")
    p.add_argument("--format", choices=IMPORT_FORMATS, default=IMPORT_FORMATS[0],
                   help="what SOURCE holds: raw recordings folders (default raw), ROS bags (rosbag) or a LeRobot v3.0 dataset (lerobot)")
    p.add_argument("--labels", type=Path, default=None, metavar="CSV",
                   help="recording,label[,split] rows: required with rosbag; with lerobot (recording = episode index) "
                        "it replaces the episodes' weak labels (default: none, the labels the source carries)")
    p.add_argument("--joint-topic", default=DEFAULT_JOINT_TOPIC,
                   help=f"rosbag: sensor_msgs/JointState topic (default {DEFAULT_JOINT_TOPIC})")
    p.add_argument("--image-topic", default=None,
                   help="rosbag: sensor_msgs/Image topic of the scene camera (default: none given, the importer's choice)")
    p.add_argument("--camera-info-topic", default=None,
                   help="rosbag: sensor_msgs/CameraInfo topic (default: none given, the importer's choice)")
    p.set_defaults(run=import_)

    p = actions.add_parser("export", help="write one config of a dataset folder as a LeRobot dataset")
    p.add_argument("dir", type=Path, metavar="DIR", help="the dataset folder (checked first)")
    p.add_argument("--format", choices=EXPORT_FORMATS, default=EXPORT_FORMATS[0],
                   help="the format to write (default lerobot: LeRobot v3.0, meta/ + data/ parquet)")
    p.add_argument("--task", choices=tasks, default=None, help="config to export (default: the folder's only config)")
    p.add_argument("--out", type=Path, required=True, metavar="LDIR", help="the LeRobot dataset folder to create")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing export (a folder of meta/, data/ and README.md) once the new one is complete")
    p.set_defaults(run=export)

    p = actions.add_parser("push", help="upload a dataset folder to the Hugging Face Hub")
    p.add_argument("dir", type=Path, metavar="DIR", help="the dataset folder to upload (checked first)")
    p.add_argument("--repo-id", required=True, help="user/name of the dataset repository")
    p.add_argument("--private", action="store_true", help="create the repository as private (an existing one keeps its visibility)")
    p.add_argument("--token", default=None, help="Hub token (default: HF_TOKEN or the logged-in token)")
    p.set_defaults(run=push)

    p = actions.add_parser("show", help="draw one demonstration to a PNG")
    p.add_argument("dir", type=Path, metavar="DIR", help="the dataset folder")
    p.add_argument("--task", default="dabbing", choices=tasks, help="config (default dabbing)")
    p.add_argument("--split", default="train", help="split (default train)")
    p.add_argument("--index", type=int, default=0, help="row of the split, from 0 (default 0)")
    p.add_argument("--out", type=Path, default=Path("demo.png"), help="the picture, *.png (default demo.png)")
    p.add_argument("--scene-out", type=Path, default=None, help="also write the bare scene image (PNG)")
    p.set_defaults(run=show)

    p = actions.add_parser("agreement", help="how often the heuristics agree with the simulated demonstrators' intent")
    p.add_argument("dir", type=Path, metavar="DIR", help="the dataset folder")
    p.add_argument("--task", default="dabbing", choices=tasks, help="config (default dabbing)")
    p.add_argument("--split", action="append", choices=("train", "test"), help="split to pool (repeatable; default both)")
    p.add_argument("--json", type=Path, default=None, help="also write the shares to this JSON file")
    p.set_defaults(run=agreement)
