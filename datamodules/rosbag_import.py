"""Package ROS 1 and ROS 2 bags of PR2 demonstrations as a weak-label-lfd dataset folder.

One bag per demonstration: a ROS 1 ``.bag`` file or a ROS 2 bag folder (``metadata.yaml`` beside its
storage files), read with the pure-Python ``rosbags`` package (no ROS installation needed)::

    /joint_states                                  sensor_msgs/JointState: the 7 right-arm joints by name
                                                   (any order, among other joints), position and effort;
                                                   head_pan_joint, head_tilt_joint, torso_lift_joint if present
    /head_mount_kinect2/qhd/image_color_rect       sensor_msgs/Image (rgb8, bgr8), first frame
      or .../image_color_rect/compressed           sensor_msgs/CompressedImage (JPEG, PNG)
    /head_mount_kinect2/qhd/camera_info            sensor_msgs/CameraInfo, optional: K of that image

A labels CSV (header ``recording,label`` and an optional ``split`` column, ``train`` or ``test``)
gives each bag its weak label; ``recording`` is the bag's file name without ``.bag`` or its folder name.

Joint messages are resampled to the dataset's 10 Hz by linear interpolation on their header stamps
(the bag's receive times when every stamp is zero), from the first message on; a demonstration must
fit in the dataset's 240 steps (23.9 s after its first message): a longer one is an error, as in
``datamodules/RAW_LAYOUT.md``, and a shorter one is padded with each channel's last value. The first
frame is cut to its largest centred square and resized to 128x128, as the dataset's camera is
(:func:`weaklfd.robot.camera.square_crop_intrinsics`); camera_info's K is mapped through the same
crop and resize into ``robot.json``. A bag without camera_info gets the PR2 head camera's default
intrinsics, and ``robot.json`` says so (``camera_source``). The rows are then packaged exactly as
:func:`datamodules.importer.import_recordings` packages raw folders (object segmentation, padding,
NaN / -1 simulator columns, validation, an atomic write).

Example::

    import_rosbags("bags/", "dabbing", "bags/labels.csv", "my-dataset")
"""

from __future__ import annotations

import csv
import math
import struct
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from datamodules.importer import import_target, recording_row, write_imported
from weaklfd.errors import DatasetError
from weaklfd.limits import MAX_IMAGE_PIXELS, check_file
from weaklfd.metrics.segmentation import object_centroid
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.kinematics import DEFAULT_TORSO_HEIGHT, PR2Arm
from weaklfd.robot.metadata import robot_metadata
from weaklfd.schema import IMAGE_SIZE, JOINT_NAMES, T_STEPS, TaskSchema
from weaklfd.sim.demonstrations import CUP_HEIGHT, SAMPLING_RATE_HZ, TABLE_Z

DEFAULT_IMAGE_TOPIC = "/head_mount_kinect2/qhd/image_color_rect"
HEAD_JOINTS = ("head_pan_joint", "head_tilt_joint")
TORSO_JOINT = "torso_lift_joint"
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
JOINT_STATE = "sensor_msgs/msg/JointState"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
DEFAULTS_SOURCE = "PR2 head camera defaults (no camera_info in the recording)"
MAX_CSV_BYTES = 16 << 20
# what a truncated or garbled message raises inside rosbags' deserialisers
_DECODE_ERRORS = (struct.error, IndexError, KeyError, ValueError, TypeError, UnicodeDecodeError, AssertionError, OSError)


@dataclass
class Recording:
    """What one bag holds, checked and resampled.

    Attributes:
        positions: (L, 7) rad at the dataset's rate, JOINT_NAMES order.
        efforts: (L, 7) N m.
        image: (128, 128, 3) uint8 RGB first frame.
        native_size: (width, height) of the recorded frame.
        crop: (x0, y0, w, h) of the centred square cut from it.
        intrinsics: (fx, fy, cx, cy) of the 128x128 image, from camera_info; None without one.
        camera_info_topic: the topic they came from.
        head: (pan, tilt) rad at the first joint message, or None when not recorded.
        torso: torso_lift_joint (m) at the first joint message, or None.
    """

    positions: np.ndarray
    efforts: np.ndarray
    image: np.ndarray
    native_size: tuple[int, int]
    crop: tuple[int, int, int, int]
    intrinsics: tuple[float, float, float, float] | None
    camera_info_topic: str | None
    head: tuple[float, float] | None
    torso: float | None


def find_bags(source: str | Path) -> list[Path]:
    """``source`` as one bag or a folder of bags (sorted by name, hidden entries ignored)."""
    source = Path(source)
    if _is_bag(source):
        return [source]
    if not source.is_dir():
        raise DatasetError(f"{source}: no such bag or folder of bags")
    bags = sorted(p for p in source.iterdir() if not p.name.startswith(".") and _is_bag(p))
    if not bags:
        raise DatasetError(f"{source}: holds no ROS bags (.bag files or ROS 2 bag folders with metadata.yaml)")
    return bags


def _is_bag(path: Path) -> bool:
    return (path.is_file() and path.suffix == ".bag") or (path.is_dir() and (path / "metadata.yaml").is_file())


def recording_name(bag: Path) -> str:
    """The name a labels file gives a bag: its file name without ``.bag``, or its folder name."""
    return bag.stem if bag.is_file() else bag.name


def read_labels(path: str | Path, schema: TaskSchema, names: list[str]) -> dict[str, tuple[str, str]]:
    """labels CSV -> recording name -> (label, split), every bag labelled and every row a bag."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such labels file (CSV with header recording,label[,split])")
    check_file(path, MAX_CSV_BYTES, "labels file")
    try:
        with path.open(encoding="utf-8-sig", newline="") as f:
            reader = csv.DictReader(f)
            header = [h.strip() for h in reader.fieldnames or []]
            if "recording" not in header or "label" not in header or set(header) - {"recording", "label", "split"}:
                raise DatasetError(f"{path}: header {','.join(header) or '(empty)'}; expected recording,label and an optional split")
            reader.fieldnames = header
            rows = list(reader)
    except UnicodeDecodeError as err:
        raise DatasetError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except csv.Error as err:
        raise DatasetError(f"{path}: not a readable CSV ({err})") from None
    labels: dict[str, tuple[str, str]] = {}
    for line, row in enumerate(rows, start=2):
        name, word = (row.get("recording") or "").strip(), (row.get("label") or "").strip()
        split = (row.get("split") or "").strip() or "train"
        if None in row:
            raise DatasetError(f"{path}, line {line}: more fields than the header's")
        if name in labels:
            raise DatasetError(f"{path}, line {line}: recording {name!r} labelled twice")
        if name not in names:
            raise DatasetError(f"{path}, line {line}: recording {name!r} is not among the bags ({', '.join(names)})")
        try:
            schema.group_of(word)
        except ValueError as err:
            raise DatasetError(f"{path}, line {line}: {err}") from None
        if split not in ("train", "test"):
            raise DatasetError(f"{path}, line {line}: split {split!r}, expected train or test")
        labels[name] = (word, split)
    for name in names:
        if name not in labels:
            raise DatasetError(f"{path}: no label for recording {name!r}")
    return labels


def resample(stamps_ns: np.ndarray, values: np.ndarray, rate_hz: float, steps: int, where: str) -> np.ndarray:
    """(N,) increasing stamps and (N, C) values -> (L, C) at ``rate_hz`` from the first stamp, L <= ``steps``."""
    if len(stamps_ns) < 2:
        raise DatasetError(f"{where}: {len(stamps_ns)} joint message(s); a demonstration needs at least 2")
    gaps = np.diff(stamps_ns)
    if (gaps <= 0).any():
        k = int(np.argmax(gaps <= 0)) + 1
        what = "repeats the one before" if gaps[k - 1] == 0 else "is earlier than the one before"
        raise DatasetError(f"{where}: joint message {k}'s time stamp {what} (stamps must increase)")
    t = (stamps_ns - stamps_ns[0]) / 1e9  # s from the first message
    length = int(math.floor(t[-1] * rate_hz + 1e-6)) + 1
    if length > steps:
        raise DatasetError(f"{where}: the demonstration lasts {t[-1]:.2f} s, more than the {steps} steps "
                           f"({(steps - 1) / rate_hz:.1f} s at {rate_hz:g} Hz) a dataset row holds")
    grid = np.arange(length) / rate_hz
    return np.stack([np.interp(grid, t, values[:, c]) for c in range(values.shape[1])], axis=1)


def _stamp(msg) -> int:
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _joints(reader, connections, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, float]]:
    """(N,) stamps (ns), (N, 7) positions, (N, 7) efforts and the first head/torso values of the joint topic."""
    header_ns, log_ns, positions, efforts, extra, count = [], [], [], [], {}, 0
    for connection, timestamp, raw in reader.messages(connections=connections):
        count += 1
        msg = reader.deserialize(raw, connection.msgtype)
        names = list(msg.name)
        if not set(JOINT_NAMES) & set(names):
            continue  # another publisher on the topic (e.g. the grippers alone)
        missing = [j for j in JOINT_NAMES if j not in names]
        if missing:
            raise DatasetError(f"{where}: a joint message lacks {', '.join(missing)}")
        pos, eff = np.asarray(msg.position, np.float64), np.asarray(msg.effort, np.float64)
        if len(pos) != len(names) or len(eff) != len(names):
            raise DatasetError(f"{where}: a joint message has {len(names)} names, {len(pos)} positions and {len(eff)} "
                               "efforts; positions and efforts are needed for every joint")
        index = [names.index(j) for j in JOINT_NAMES]
        positions.append(pos[index])
        efforts.append(eff[index])
        header_ns.append(_stamp(msg))
        log_ns.append(int(timestamp))
        if not extra:
            extra = {j: float(pos[names.index(j)]) for j in (*HEAD_JOINTS, TORSO_JOINT) if j in names}
    if not count:
        raise DatasetError(f"{where}: the joint topic {connections[0].topic} holds no message (an empty demonstration)")
    if not positions:
        raise DatasetError(f"{where}: no message on the joint topic names the right-arm joints ({', '.join(JOINT_NAMES)})")
    stamps = np.asarray(header_ns if any(header_ns) else log_ns, dtype=np.int64)  # unstamped: the receive times
    return stamps, np.stack(positions), np.stack(efforts), extra


def _decode_image(msg, msgtype: str, where: str) -> np.ndarray:
    """A sensor_msgs Image or CompressedImage -> (H, W, 3) uint8 RGB."""
    if msgtype == "sensor_msgs/msg/CompressedImage":
        data = np.frombuffer(bytes(msg.data), np.uint8)
        image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        if image is None:
            raise DatasetError(f"{where}: the compressed image ({msg.format or 'no format'}) does not decode")
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    width, height, encoding, step = int(msg.width), int(msg.height), str(msg.encoding), int(msg.step)
    if encoding not in ("rgb8", "bgr8"):
        raise DatasetError(f"{where}: image encoding {encoding!r}; rgb8 and bgr8 are read")
    if not (0 < width and 0 < height and width * height <= MAX_IMAGE_PIXELS) or step < 3 * width:
        raise DatasetError(f"{where}: image of {width}x{height} with a row step of {step} bytes")
    data = np.frombuffer(bytes(msg.data), np.uint8)
    if data.size < step * height:
        raise DatasetError(f"{where}: image data holds {data.size} bytes, {step * height} expected for {width}x{height}")
    image = data[: step * height].reshape(height, step)[:, : 3 * width].reshape(height, width, 3)  # (H, W, 3)
    return np.ascontiguousarray(image if encoding == "rgb8" else image[..., ::-1])


def square_crop(width: int, height: int) -> tuple[int, int, int, int]:
    """(x0, y0, w, h) of the largest centred square of a ``width`` x ``height`` frame, in whole pixels."""
    side = min(width, height)
    return (width - side) // 2, (height - side) // 2, side, side


def crop_intrinsics(k: np.ndarray, crop: tuple[int, int, int, int], size: int = IMAGE_SIZE) -> tuple[float, float, float, float]:
    """(3, 3) K of the native frame -> (fx, fy, cx, cy) of its ``crop`` resized to ``size`` x ``size``."""
    x0, y0, w, h = crop
    sx, sy = w / size, h / size  # native px per output px
    # pixel centres at integers on both sides, as weaklfd.robot.camera.square_crop_intrinsics
    return (float(k[0, 0]) / sx, float(k[1, 1]) / sy,
            (float(k[0, 2]) - x0 + 0.5) / sx - 0.5, (float(k[1, 2]) - y0 + 0.5) / sy - 0.5)


def _first(reader, connections, where: str):
    for connection, _, raw in reader.messages(connections=connections):
        return connection, reader.deserialize(raw, connection.msgtype)
    raise DatasetError(f"{where}: the topic {connections[0].topic} holds no message")


def read_bag(
    bag: Path, joint_topic: str = "/joint_states", image_topic: str | None = None, camera_info_topic: str | None = None
) -> Recording:
    """One bag -> its checked :class:`Recording`; DatasetError naming the bag and the problem."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Rosbag1Error
    from rosbags.rosbag2 import ReaderError as Rosbag2Error
    from rosbags.typesys import Stores, get_typestore

    where = str(bag)
    try:
        # ROS 1 bags carry their message definitions; ROS 2 bags without them are read with Humble's
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            return _read(reader, where, joint_topic, image_topic, camera_info_topic)
    except (AnyReaderError, Rosbag1Error, Rosbag2Error, *_DECODE_ERRORS) as err:
        if isinstance(err, DatasetError):
            raise
        raise DatasetError(f"{where}: not a readable ROS bag ({' '.join(str(err).split()) or type(err).__name__})") from None


def _read(reader, where: str, joint_topic: str, image_topic: str | None, camera_info_topic: str | None) -> Recording:
    by_topic = {}
    for c in reader.connections:
        by_topic.setdefault(c.topic, []).append(c)
    joints = [c for c in by_topic.get(joint_topic, []) if c.msgtype == JOINT_STATE]
    if not joints:
        raise DatasetError(f"{where}: no {JOINT_STATE} topic {joint_topic} (topics: {', '.join(sorted(by_topic)) or 'none'})")
    stamps, positions, efforts, extra = _joints(reader, joints, where)
    if not (np.isfinite(positions).all() and np.isfinite(efforts).all()):
        raise DatasetError(f"{where}: joint messages hold NaN or inf values")
    positions = resample(stamps, positions, SAMPLING_RATE_HZ, T_STEPS, where)
    efforts = resample(stamps, efforts, SAMPLING_RATE_HZ, T_STEPS, where)

    wanted = [image_topic] if image_topic else [DEFAULT_IMAGE_TOPIC, DEFAULT_IMAGE_TOPIC + "/compressed"]
    found = [c for t in wanted for c in by_topic.get(t, []) if c.msgtype in IMAGE_TYPES]
    if not found:
        raise DatasetError(f"{where}: no image topic {' or '.join(wanted)} (sensor_msgs Image or CompressedImage; "
                           f"topics: {', '.join(sorted(by_topic))})")
    topic = found[0].topic
    connection, msg = _first(reader, [c for c in found if c.topic == topic], where)
    frame = _decode_image(msg, connection.msgtype, f"{where} ({topic})")
    height, width = frame.shape[:2]
    crop = square_crop(width, height)
    x0, y0, side, _ = crop
    square = frame[y0: y0 + side, x0: x0 + side]
    image = square if side == IMAGE_SIZE else cv2.resize(square, (IMAGE_SIZE, IMAGE_SIZE), interpolation=cv2.INTER_AREA)

    base = topic.removesuffix("/compressed").rsplit("/", 1)[0]
    info_topic = camera_info_topic or f"{base}/camera_info"
    infos = [c for c in by_topic.get(info_topic, []) if c.msgtype == CAMERA_INFO]
    intrinsics = None
    if infos:
        _, info = _first(reader, infos, where)
        k = np.asarray(info.k if hasattr(info, "k") else info.K, np.float64).reshape(3, 3)
        if (int(info.width), int(info.height)) != (width, height):
            raise DatasetError(f"{where}: camera_info on {info_topic} is for {info.width}x{info.height} images, "
                               f"the frame on {topic} is {width}x{height}")
        if not (np.isfinite(k).all() and k[0, 0] > 0 and k[1, 1] > 0):
            raise DatasetError(f"{where}: camera_info on {info_topic} has no valid K (fx, fy must be positive)")
        intrinsics = crop_intrinsics(k, crop)
    elif camera_info_topic:
        raise DatasetError(f"{where}: no {CAMERA_INFO} topic {camera_info_topic}")
    head = (extra[HEAD_JOINTS[0]], extra[HEAD_JOINTS[1]]) if all(j in extra for j in HEAD_JOINTS) else None
    return Recording(positions.astype(np.float32), efforts.astype(np.float32), np.ascontiguousarray(image),
                     (width, height), crop, intrinsics, info_topic if infos else None, head, extra.get(TORSO_JOINT))


def recording_metadata(task: str, first: Recording, name: str, joint_topic: str) -> dict:
    """``robot.json`` of the recordings, from the first bag's camera_info and head / torso joints."""
    torso = DEFAULT_TORSO_HEIGHT if first.torso is None else first.torso
    if first.head is None:
        camera = Kinect2Camera(torso_height=torso, intrinsics=first.intrinsics)
    else:
        camera = Kinect2Camera(*first.head, torso_height=torso, intrinsics=first.intrinsics)
    if first.intrinsics is None:
        camera_source = DEFAULTS_SOURCE
    else:
        camera_source = f"camera_info on {first.camera_info_topic} of recording {name}, K mapped through the crop"
    cam = camera.metadata()
    x0, y0, w, h = first.crop
    cam["native"] = {**cam.get("native", {}), "width": first.native_size[0], "height": first.native_size[1],
                     "crop_xywh": [x0, y0, w, h], "note": "centred crop to the output aspect, then resize"}
    extra = {
        "steps": T_STEPS,
        "camera_source": camera_source,
        "recording": {
            "format": "ROS bags (rosbags)", "joint_topic": joint_topic,
            "resampling": f"linear interpolation on the joint messages' stamps at {SAMPLING_RATE_HZ:g} Hz from the first",
            "head_joints": "recorded" if first.head is not None else "not recorded: the simulated head pose",
            "torso_lift": "recorded" if first.torso is not None else "not recorded: the default torso lift",
        },
        "table_z_note": "not in the recordings: the simulated scenes' table height",
    }
    meta = robot_metadata(camera, PR2Arm(torso_height=torso), SAMPLING_RATE_HZ, TABLE_Z,
                          rim_z_m=round(TABLE_Z + CUP_HEIGHT, 6) if task == "pouring" else None,
                          source="imported", extra=extra)
    meta["camera"] = cam
    return meta


def _check_same_rig(first: Recording, other: Recording, first_name: str, where: str) -> None:
    """One ``robot.json`` describes every row: the camera and the head / torso must agree across bags."""
    def text(v) -> str:
        return "none" if v is None else ", ".join(f"{x:.4g}" for x in np.atleast_1d(v))

    for what, a, b, tol in (("camera intrinsics (fx, fy, cx, cy)", first.intrinsics, other.intrinsics, 0.5),
                            ("head pan, tilt", first.head, other.head, 0.01), ("torso lift", first.torso, other.torso, 0.005)):
        if (a is None) != (b is None) or (a is not None and np.abs(np.subtract(a, b)).max() > tol):
            raise DatasetError(f"{where}: {what} {text(b)} differ from recording {first_name}'s {text(a)}; "
                               "one dataset holds the recordings of one camera and head pose")


def import_rosbags(
    source: str | Path,
    task: str,
    labels: str | Path,
    out_dir: str | Path,
    overwrite: bool = False,
    joint_topic: str = "/joint_states",
    image_topic: str | None = None,
    camera_info_topic: str | None = None,
) -> Path:
    """Read, check and package ROS 1 / ROS 2 bags (one per demonstration) as a one-config dataset folder.

    Args:
        source: one bag (ROS 1 ``.bag`` file or ROS 2 bag folder) or a folder of bags; bags are taken
            in name order, which gives the ``demo_id`` (and ``scene_id``).
        task: the config to write (dabbing or pouring); labels must be of its vocabulary.
        labels: CSV with header ``recording,label`` and an optional ``split`` (train / test, default train).
        out_dir: the dataset folder to create.
        overwrite: replace an existing ``out_dir`` (only after the new folder is complete).
        joint_topic: the sensor_msgs/JointState topic.
        image_topic: the first-frame topic (Image or CompressedImage); None: the head Kinect2's
            ``/head_mount_kinect2/qhd/image_color_rect``, then its ``/compressed``.
        camera_info_topic: the CameraInfo topic; None: ``camera_info`` beside the image topic, and
            the PR2 head camera's default intrinsics when the bag has none. A topic given here must exist.

    Returns:
        The folder written.

    Raises:
        DatasetError: one line naming the bag or labels file and the problem; nothing is written then.
    """
    schema, out = import_target(task, out_dir, overwrite)
    bags = find_bags(source)
    names = [recording_name(b) for b in bags]
    for name in set(names):
        if names.count(name) > 1:
            raise DatasetError(f"{source}: two bags are named {name!r} (a .bag file and a ROS 2 folder)")
    labelled = read_labels(labels, schema, names)
    splits: dict[str, dict[str, list]] = {s: {c: [] for c in schema.features()} for s in ("train", "test")}
    first = None
    for index, (bag, name) in enumerate(zip(bags, names)):
        rec = read_bag(bag, joint_topic, image_topic, camera_info_topic)
        if first is None:
            first = rec
        else:
            _check_same_rig(first, rec, names[0], str(bag))
        word, split = labelled[name]
        row = recording_row(index, index, rec.image, rec.positions, rec.efforts, word, schema, object_centroid,
                            f"{bag} (first frame)")
        for column, value in row.items():
            splits[split][column].append(value)
    if not splits["train"]["demo_id"]:
        raise DatasetError(f"{labels}: no train demonstrations (every row's split is test)")
    meta = recording_metadata(task, first, names[0], joint_topic)
    return write_imported(splits, task, out, overwrite, meta, str(source))
