"""import_rosbags: ROS 1 and ROS 2 bags written from simulated demonstrations import, match the build and train.

Every bag here is written by rosbags' own writers from the simulated dataset (no real recording).
"""

from __future__ import annotations

import json

import cv2
import datasets
import numpy as np
import pytest
from conftest import RECIPES, fit
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from datamodules.rosbag_import import DEFAULTS_SOURCE, crop_intrinsics, import_rosbags
from datamodules.validate import validate_dataset_dir
from weaklfd.errors import DatasetError
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.schema import JOINT_NAMES, task_schema

ROS1, ROS2 = get_typestore(Stores.ROS1_NOETIC), get_typestore(Stores.ROS2_HUMBLE)
IMAGE_TOPIC = "/head_mount_kinect2/qhd/image_color_rect"
INFO_TOPIC = "/head_mount_kinect2/qhd/camera_info"
# other joints of the PR2's /joint_states, interleaved with the arm's in another order
OTHER = {"torso_lift_joint": 0.3, "head_pan_joint": -0.2, "head_tilt_joint": 1.1, "l_shoulder_pan_joint": 0.5,
         "r_gripper_joint": 0.04}
ORDER = ("head_pan_joint", "r_wrist_roll_joint", "l_shoulder_pan_joint", "r_elbow_flex_joint", "torso_lift_joint",
         "r_shoulder_pan_joint", "r_forearm_roll_joint", "head_tilt_joint", "r_upper_arm_roll_joint",
         "r_gripper_joint", "r_wrist_flex_joint", "r_shoulder_lift_joint")
K128 = np.array([[150.0, 0, 60.0], [0, 152.0, 62.0], [0, 0, 1]])  # a recorded camera_info of the 128x128 frame


@pytest.fixture(scope="module")
def demos(dataset_dir):
    """One train demonstration per label of the simulated dabbing build, as numpy rows."""
    ds = datasets.Dataset.from_parquet(str(dataset_dir / "dabbing" / "train-00000-of-00001.parquet"),
                                       cache_dir=str(dataset_dir.parent / "rosbag-cache"))
    rows, first = [], {}
    for i, label in enumerate(ds["label"]):
        first.setdefault(label, i)
    for i in sorted(first.values()):
        row = ds[i]
        n = row["length"]
        rows.append({"positions": np.asarray(row["joint_positions"], np.float64)[:n],
                     "efforts": np.asarray(row["joint_efforts"], np.float64)[:n],
                     "image": np.asarray(row["image"].convert("RGB")), "label": ds.features["label"].int2str(row["label"])})
    return rows


def _header(ros, t_ns: int):
    stamp = ros.types["builtin_interfaces/msg/Time"](sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
    cls = ros.types["std_msgs/msg/Header"]
    return cls(seq=0, stamp=stamp, frame_id="") if ros is ROS1 else cls(stamp=stamp, frame_id="")


def joint_messages(demo, rate_hz: float = 10.0):
    """(t_ns, names, positions, efforts) at ``rate_hz``, linear between the demo's 10 Hz steps."""
    n = len(demo["positions"])
    count = int(round((n - 1) * rate_hz / 10.0)) + 1
    t = np.arange(count) / rate_hz  # s
    grid = np.arange(n) / 10.0
    pos = np.stack([np.interp(t, grid, demo["positions"][:, j]) for j in range(7)], 1)
    eff = np.stack([np.interp(t, grid, demo["efforts"][:, j]) for j in range(7)], 1)
    out = []
    for k in range(count):
        value = {**OTHER, **dict(zip(JOINT_NAMES, pos[k]))}
        effort = {**{j: 0.0 for j in OTHER}, **dict(zip(JOINT_NAMES, eff[k]))}
        out.append((1_000_000_000 + int(round(t[k] * 1e9)), list(ORDER),
                    [value[j] for j in ORDER], [effort[j] for j in ORDER]))
    return out


def write_bag(path, ros, joints, image=None, compressed=False, k=None, image_topic=IMAGE_TOPIC, stamp_headers=True,
              encoding="bgr8", joint_topic="/joint_states", info_topic=INFO_TOPIC):
    """A ROS 1 ``.bag`` (ros=ROS1) or a ROS 2 bag folder (ros=ROS2) with joint_states, an image and camera_info."""
    writer = Writer1(path) if ros is ROS1 else Writer2(path, version=9)
    serialize = ros.serialize_ros1 if ros is ROS1 else ros.serialize_cdr
    with writer:
        def put(topic, msgtype, msg, t_ns, conns):
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ros)
            writer.write(conns[topic], t_ns, serialize(msg, msgtype))

        conns: dict = {}
        joint_conn = writer.add_connection(joint_topic, "sensor_msgs/msg/JointState", typestore=ros)
        for t_ns, names, pos, eff, *stamp in joints:  # stamp: a header stamp other than the receive time
            msg = ros.types["sensor_msgs/msg/JointState"](
                header=_header(ros, (stamp[0] if stamp else t_ns) if stamp_headers else 0), name=names, position=np.asarray(pos, np.float64),
                velocity=np.zeros(0), effort=np.asarray(eff, np.float64))
            writer.write(joint_conn, t_ns, serialize(msg, "sensor_msgs/msg/JointState"))
        t0 = joints[0][0] if joints else 1_000_000_000
        if image is not None:
            height, width = image.shape[:2]
            if compressed:
                ok, buf = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])
                msg = ros.types["sensor_msgs/msg/CompressedImage"](header=_header(ros, t0), format="jpeg", data=buf.ravel())
                put(image_topic + "/compressed", "sensor_msgs/msg/CompressedImage", msg, t0, conns)
            else:
                pixels = image[..., ::-1] if encoding == "bgr8" else image
                msg = ros.types["sensor_msgs/msg/Image"](header=_header(ros, t0), height=height, width=width, encoding=encoding,
                                                         is_bigendian=0, step=3 * width, data=np.ascontiguousarray(pixels).ravel())
                put(image_topic, "sensor_msgs/msg/Image", msg, t0, conns)
            if k is not None:
                roi = ros.types["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
                p = np.hstack([k, np.zeros((3, 1))]).ravel()
                fields = dict(header=_header(ros, t0), height=height, width=width, distortion_model="plumb_bob",
                              binning_x=0, binning_y=0, roi=roi)
                if ros is ROS1:
                    fields.update(D=np.zeros(5), K=k.ravel(), R=np.eye(3).ravel(), P=p)
                else:
                    fields.update(d=np.zeros(5), k=k.ravel(), r=np.eye(3).ravel(), p=p)
                put(info_topic, "sensor_msgs/msg/CameraInfo", ros.types["sensor_msgs/msg/CameraInfo"](**fields), t0, conns)


def widen(image, margin: int, seed: int = 0):
    """The 128x128 frame with random columns either side: a wider recording whose centred square is the frame."""
    rng = np.random.default_rng(seed)
    side = rng.integers(0, 255, (image.shape[0], margin, 3), dtype=np.uint8)
    return np.concatenate([side, image, side[:, ::-1]], axis=1)


def labels_csv(path, rows):
    path.write_text("recording,label,split\n" + "".join(f"{r},{lab},{s}\n" for r, lab, s in rows))
    return path


def load(out, split="train"):
    return datasets.load_dataset(str(out), "dabbing", split=split, cache_dir=str(out.parent / "cache")).with_format("numpy")


def test_ros1_and_ros2_bags_import_like_the_build(demos, tmp_path):
    bags = tmp_path / "bags"
    bags.mkdir()
    # ROS 1, 10 Hz, rgb8 at 128x128, camera_info
    write_bag(bags / "a.bag", ROS1, joint_messages(demos[0]), demos[0]["image"], k=K128, encoding="rgb8")
    # ROS 2, 30 Hz, bgr8 200x128 (cropped to the centred square), camera_info of the wider frame
    wide_k = K128 + np.array([[0, 0, 36.0], [0, 0, 0], [0, 0, 0]])
    write_bag(bags / "b", ROS2, joint_messages(demos[1], rate_hz=30.0), widen(demos[1]["image"], 36), k=wide_k)
    # ROS 2, 10 Hz, header stamps zero (receive times used), held out as test
    write_bag(bags / "c", ROS2, joint_messages(demos[2]), demos[2]["image"], k=K128, stamp_headers=False)
    labels = labels_csv(tmp_path / "labels.csv", [("b", demos[1]["label"], "train"), ("a", demos[0]["label"], ""),
                                                   ("c", demos[2]["label"], "test")])
    out = import_rosbags(bags, "dabbing", labels, tmp_path / "bag-lfd")
    validate_dataset_dir(out)
    train, test = load(out), load(out, "test")
    assert list(train["demo_id"]) == [0, 1] and list(test["demo_id"]) == [2]
    for row, demo in [(train[0], demos[0]), (train[1], demos[1]), (test[0], demos[2])]:
        n = len(demo["positions"])
        assert row["length"] == n
        np.testing.assert_allclose(row["joint_positions"][:n], demo["positions"], atol=1e-5)
        np.testing.assert_allclose(row["joint_efforts"][:n], demo["efforts"], atol=1e-4)
        np.testing.assert_array_equal(row["joint_positions"][n:], np.repeat(row["joint_positions"][n - 1:n], 240 - n, 0))
        np.testing.assert_array_equal(row["image"], demo["image"])  # raw frames: exact, also after the crop
        assert load_label(out, row) == demo["label"]
        assert np.isnan(row["sim_peak_force_n"]) and row["sim_label_force"] == -1
    meta = json.loads((out / "dabbing" / "robot.json").read_text())
    cam = meta["camera"]
    assert meta["source"] == "imported" and meta["sampling_rate_hz"] == 10.0
    assert (cam["fx"], cam["fy"], cam["cx"], cam["cy"]) == (150.0, 152.0, 60.0, 62.0)
    assert cam["native"]["crop_xywh"] == [0, 0, 128, 128] and "camera_info" in meta["camera_source"]
    assert meta["head"] == {"pan_rad": -0.2, "tilt_rad": 1.1} and meta["torso_lift_m"] == 0.3
    assert crop_intrinsics(wide_k, (36, 0, 128, 128)) == (150.0, 152.0, 60.0, 62.0)


def load_label(out, row):
    return load(out).features["label"].int2str(int(row["label"]))


def test_compressed_image_without_camera_info_gets_the_default_camera(demos, tmp_path):
    # a 640x480 JPEG of the frame: crop 480x480, resized back to 128x128
    big = cv2.resize(demos[3]["image"], (480, 480), interpolation=cv2.INTER_CUBIC)
    write_bag(tmp_path / "d", ROS2, joint_messages(demos[3], rate_hz=25.0), widen(big, 80), compressed=True)
    labels = labels_csv(tmp_path / "labels.csv", [("d", demos[3]["label"], "train")])
    out = import_rosbags(tmp_path / "d", "dabbing", labels, tmp_path / "bag-lfd")
    row = load(out)[0]
    n, x = len(demos[3]["positions"]), demos[3]["positions"]
    # 25 Hz samples miss the 10 Hz steps: re-interpolating the piecewise-linear path is off by at most
    # 0.1 of a step's change of slope (a kink at t, samples 0.02 s either side)
    bound = 0.1 * np.abs(np.diff(x, 2, axis=0)).max(axis=0) + 1e-5  # (J,)
    assert (np.abs(row["joint_positions"][:n] - x) <= bound).all()
    assert np.abs(row["joint_positions"][:n] - x).max() > 1e-6  # resampled, not copied
    assert np.abs(row["image"].astype(int) - demos[3]["image"]).mean() < 4  # JPEG and two resizes
    meta = json.loads((out / "dabbing" / "robot.json").read_text())
    default = Kinect2Camera()
    assert meta["camera_source"] == DEFAULTS_SOURCE
    assert (meta["camera"]["fx"], meta["camera"]["cx"]) == (default.fx, default.cx)
    assert meta["camera"]["native"]["crop_xywh"] == [80, 0, 480, 480]
    assert f"dabbing: camera intrinsics: {DEFAULTS_SOURCE}." in (out / "README.md").read_text()  # the card says so


def test_other_topics_are_named_and_a_named_camera_info_must_exist(demos, tmp_path):
    bag = tmp_path / "bags" / "kinect1.bag"
    bag.parent.mkdir()
    write_bag(bag, ROS1, joint_messages(demos[4]), demos[4]["image"], k=K128, joint_topic="/robot/joint_states",
              image_topic="/kinect_head/rgb/image_color", info_topic="/kinect_head/rgb/info")
    labels = labels_csv(tmp_path / "labels.csv", [("kinect1", demos[4]["label"], "train")])
    topics = dict(joint_topic="/robot/joint_states", image_topic="/kinect_head/rgb/image_color")
    with pytest.raises(DatasetError, match=r"kinect1.bag: no sensor_msgs/msg/CameraInfo topic /kinect_head/rgb/camera_info$"):
        import_rosbags(bag, "dabbing", labels, tmp_path / "out", **topics, camera_info_topic="/kinect_head/rgb/camera_info")
    with pytest.raises(DatasetError, match=r"kinect1.bag: no sensor_msgs/msg/JointState topic /joint_states"):
        import_rosbags(bag, "dabbing", labels, tmp_path / "out", image_topic=topics["image_topic"])
    assert not (tmp_path / "out").exists()
    out = import_rosbags(bag, "dabbing", labels, tmp_path / "out", **topics, camera_info_topic="/kinect_head/rgb/info")
    meta = json.loads((out / "dabbing" / "robot.json").read_text())
    assert meta["camera"]["fx"] == 150.0 and "/kinect_head/rgb/info" in meta["camera_source"]
    np.testing.assert_array_equal(load(out)[0]["image"], demos[4]["image"])


def test_imported_bags_train_with_the_default_recipe_and_evaluate(demos, tmp_path):
    from weaklfd.cli import main

    bags = tmp_path / "bags"
    bags.mkdir()
    for i, demo in enumerate(demos):  # every label in train (its Gaussian is fitted), two scenes again as test
        write_bag(bags / f"demo{i}.bag", ROS1, joint_messages(demo), demo["image"], k=K128)
    for i in (3, 8):
        write_bag(bags / f"held{i}.bag", ROS1, joint_messages(demos[i]), demos[i]["image"], k=K128)
    rows = [(f"demo{i}", d["label"], "train") for i, d in enumerate(demos)] + [(f"held{i}", demos[i]["label"], "test") for i in (3, 8)]
    out = import_rosbags(bags, "dabbing", labels_csv(tmp_path / "labels.csv", rows), tmp_path / "bag-lfd")
    # the default dabbing recipe (its scene augmentation warps through the robot.json written from camera_info)
    assert fit(RECIPES / "vae_weak.yaml", out, tmp_path / "runs", "--trainer.max_epochs", "1",
               "--trainer.limit_train_batches", "2", "--trainer.limit_val_batches", "1", "--trainer.enable_progress_bar", "false") == 0
    (ckpt,) = (tmp_path / "runs").glob("vae_weak/version_0/checkpoints/last.ckpt")
    assert main(["evaluate", "--ckpt", str(ckpt), "--data", str(out), "--num", "2", "--quiet", "--out", str(tmp_path / "eval")]) == 0
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert metrics["scenes"] == 2 and set(metrics["single"]) == set(task_schema("dabbing").labels)
    # no simulator factors in a recording: the disentanglement scores are undefined (null), not 0 or 1
    assert all(metrics["disentanglement"][k] is None for k in ("mig", "sap", "dci_disentanglement", "dci_informativeness"))


def _short(demo, steps=20):
    return {**demo, "positions": demo["positions"][:steps], "efforts": demo["efforts"][:steps]}


def _bad(case, demo, tmp_path):
    """Writes a bad recording (or labels) for ``case``; returns (source, labels CSV, text the error must name)."""
    joints, image = joint_messages(_short(demo)), demo["image"]
    bag, labels, expect = tmp_path / "bags" / "rec.bag", [("rec", demo["label"], "train")], "rec.bag"
    bag.parent.mkdir()
    if case == "no arm joints":
        joints = [(t, ["head_pan_joint"], [0.0], [0.0]) for t, *_ in joints]
        write_bag(bag, ROS1, joints, image)
        expect = "rec.bag: no message on the joint topic names the right-arm joints"
    elif case == "no image topic":
        write_bag(bag, ROS1, joints, image, image_topic="/wide_stereo/left/image_rect_color")
        expect = "rec.bag: no image topic /head_mount_kinect2/qhd/image_color_rect"
    elif case == "one message":
        write_bag(bag, ROS1, joints[:1], image)
        expect = "rec.bag: 1 joint message(s); a demonstration needs at least 2"
    elif case == "empty":
        write_bag(bag, ROS1, [], image)
        expect = "rec.bag: the joint topic /joint_states holds no message"
    elif case == "unsorted stamps":
        joints[3], joints[4] = (*joints[3], joints[4][0]), (*joints[4], joints[3][0])  # received in order, stamped not
        write_bag(bag, ROS1, joints, image)
        expect = "rec.bag: joint message 4's time stamp is earlier than the one before"
    elif case == "duplicated stamps":
        joints[4] = (joints[3][0], *joints[4][1:])
        write_bag(bag, ROS1, joints, image)
        expect = "rec.bag: joint message 4's time stamp repeats the one before"
    elif case == "too long":
        joints = [(t + (t - joints[0][0]) * 20, *rest) for t, *rest in joints]  # 20 steps over 38 s
        write_bag(bag, ROS1, joints, image)
        expect = "rec.bag: the demonstration lasts 39.90 s, more than the 240 steps"
    elif case == "label file names another bag":
        write_bag(bag, ROS1, joints, image)
        labels.append(("missing", demo["label"], "train"))
        expect = "'missing' is not among the bags"
    elif case == "bag without a label":
        write_bag(bag, ROS1, joints, image)
        write_bag(bag.parent / "other", ROS2, joints, image)
        expect = "no label for recording 'other'"
    elif case == "label outside the vocabulary":
        write_bag(bag, ROS1, joints, image)
        labels = [("rec", "gentle", "train")]
        expect = "unknown dabbing label 'gentle'"
    elif case == "corrupt bag":
        write_bag(bag, ROS1, joints, image)
        data = bag.read_bytes()
        bag.write_bytes(data[: len(data) // 2])
        expect = "rec.bag: not a readable ROS bag"
    elif case == "not a bag":
        bag.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 8)
        expect = "rec.bag: not a readable ROS bag"
    elif case == "corrupt ROS 2 bag":
        bag = bag.parent / "rec"
        write_bag(bag, ROS2, joints, image)
        (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
        expect = "rec: not a readable ROS bag"
    elif case == "two cameras":
        write_bag(bag, ROS1, joints, image, k=K128)
        write_bag(bag.parent / "zz.bag", ROS1, joints, image)  # no camera_info: the default camera
        labels.append(("zz", demo["label"], "train"))
        expect = "zz.bag: camera intrinsics (fx, fy, cx, cy) none differ from recording rec's 150, 152, 60, 62"
    return bag.parent, labels_csv(tmp_path / "labels.csv", labels), expect


BAD = ["no arm joints", "no image topic", "one message", "empty", "unsorted stamps", "duplicated stamps", "too long",
       "label file names another bag", "bag without a label", "label outside the vocabulary", "corrupt bag",
       "not a bag", "corrupt ROS 2 bag", "two cameras"]


@pytest.mark.parametrize("case", BAD)
def test_a_bad_recording_is_one_error_and_writes_nothing(case, demos, tmp_path):
    source, labels, expect = _bad(case, demos[0], tmp_path)
    out = tmp_path / "bag-lfd"
    with pytest.raises(DatasetError) as err:
        import_rosbags(source, "dabbing", labels, out)
    message = str(err.value)
    assert "\n" not in message and expect in message, message
    assert not out.exists() and not list(tmp_path.glob("bag-lfd*"))
