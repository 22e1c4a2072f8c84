"""A fixed set of held-out scenes that covers the whole workspace, up to its corners.

The dataset's test split is a handful of random scenes; these are laid out on a grid instead, so a
model can be judged everywhere the objects may stand (:mod:`weaklfd.metrics.workspace`). They are
never used in training: their ids are ``900000 + k`` (k: the grid index), far above any dataset
scene id, and so is the table texture's random stream ``np.random.default_rng([seed, 900000 + k])``.

- dabbing: the red cube at every point of a 6 x 6 grid over ``DABBING_SCENE``'s x range x y range,
  end points included (so its four corners); k = 6 * ix + iy, 36 grid points.
- pouring: each cup's x on a 3-point grid over ``POURING_SCENE``'s x range (min, middle, max) and its
  y on a 9-point grid over the y range (0.0425 m steps), end points included; every (red x, blue x,
  red y, blue y), k counting them in that loop order, whose cups are at least ``min_separation``
  apart: 124 grid points, both orders of the cups alike. With a 0.22 m separation in a 0.34 m y range
  no cup can stand in the middle of it, and 9 y points (not 5) are needed for 30 scenes to survive
  the drop below.

Each scene is drawn as the dataset's first frames are (:func:`weaklfd.sim.scene.render` with
``default_camera()``), with the arm at the task's nominal start pose (pouring: the sideways start,
holding the container), without the margin below. A grid point where that arm at any start pose,
thickened by ``START_MARGIN`` as the dataset's scene sampler checks it, would hide more than
``MAX_HIDDEN`` of an object is dropped (its k stays unused), as the dataset never shows such a
scene. With the default ranges that drops 5 dabbing points under the gripper, (x, y) = (0.50, 0.54,
0.58 or 0.62, -0.40) and (0.54, -0.352), so the corner (0.62, -0.40) is not there (54-100 % hidden),
the other three are: 31 dabbing scenes. Pouring loses every point with a cup at the y minimum
(-0.28 m, 61-65 % hidden by the sideways arm; the next y, -0.2375 m, about a quarter): 66 pouring scenes, their cup y from -0.2375 to -0.1525 m and from
-0.025 to 0.06 m, 33 in each order of the cups.

The result is cached per (task, seed) in the process. On one thread of a busy 2-core machine the
first ``workspace_scenes("dabbing")`` took 0.35 s and ``("pouring")`` 0.9 s (start-pose IK included),
after 2.4 s to import this module (the simulator and the arm's kinematics), a cached call 10 us. The
same call gives the same bytes, cached or not.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import itertools
from dataclasses import dataclass

import numpy as np
import torch

from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import task_schema
from weaklfd.sim.demonstrations import (
    DABBING_SCENE,
    MAX_HIDDEN,
    POURING_SCENE,
    START_MARGIN,
    _nominal_start_arms,
    default_camera,
)
from weaklfd.sim.scene import (
    Scene,
    SceneObject,
    hidden_fraction,
    object_pixels,
    render,
    sample_dabbing_scene,
    sample_pouring_scene,
)

WORKSPACE_ID_BASE = 900000  # scene ids and texture streams start here, far above any dataset scene id
DABBING_GRID = 6  # points per axis of the dabbing grid
POURING_GRID_X = 3  # x points per cup
POURING_GRID_Y = 9  # y points per cup


@dataclass(frozen=True)
class WorkspaceScene:
    """One workspace scene; its arrays are read-only.

    Attributes:
        scene_id: ``900000 + k``, k the grid index.
        image: (H, W, 3) uint8 RGB first frame, arm drawn in.
        objects_xyz: (n_objects, 3) object centres in base_link (m), in the schema's object order.
        object_px: (n_objects, 2) float32 true projected pixels (u, v) of those centres.
    """

    scene_id: int
    image: np.ndarray
    objects_xyz: np.ndarray
    object_px: np.ndarray


def dabbing_placements() -> list[tuple[int, list[tuple[float, float]]]]:
    """[(k, [(x, y) of the cube])] of the dabbing grid, before any is dropped."""
    xs = np.linspace(*DABBING_SCENE["x_range"], DABBING_GRID)
    ys = np.linspace(*DABBING_SCENE["y_range"], DABBING_GRID)
    return [(k, [(float(x), float(y))]) for k, (x, y) in enumerate(itertools.product(xs, ys))]


def pouring_placements() -> list[tuple[int, list[tuple[float, float]]]]:
    """[(k, [(x, y) of the red cup, (x, y) of the blue cup])] of the pouring grid, before any is dropped."""
    xs = np.linspace(*POURING_SCENE["x_range"], POURING_GRID_X)
    ys = np.linspace(*POURING_SCENE["y_range"], POURING_GRID_Y)
    pairs = []
    for x_red, x_blue, y_red, y_blue in itertools.product(xs, xs, ys, ys):
        if np.hypot(x_red - x_blue, y_red - y_blue) >= POURING_SCENE["min_separation"]:
            pairs.append([(float(x_red), float(y_red)), (float(x_blue), float(y_blue))])
    return list(enumerate(pairs))


def _default(function, name: str):
    """A keyword's default: the dataset's sampler builds its objects with it (the scene configs never set it)."""
    return inspect.signature(function).parameters[name].default


def _scene(task: str, xy: list[tuple[float, float]]) -> Scene:
    """The Scene of one placement, built as ``sample_dabbing_scene`` / ``sample_pouring_scene`` do."""
    if task == "dabbing":
        (x, y), table_z, size = xy[0], DABBING_SCENE["table_z"], _default(sample_dabbing_scene, "cube_size")
        return Scene((SceneObject("cube", "red", (x, y, table_z + size / 2), size, size),), table_z)
    table_z, height = POURING_SCENE["table_z"], POURING_SCENE["cup_height"]
    diameter = _default(sample_pouring_scene, "cup_diameter")
    z = table_z + height / 2
    cups = tuple(SceneObject("cup", color, (x, y, z), diameter, height) for color, (x, y) in zip(("red", "blue"), xy))
    return Scene(cups, table_z)


def _build(task: str, seed: int) -> tuple[WorkspaceScene, ...]:
    """Render every grid point of the task the start arms leave visible (the uncached work)."""
    camera, arm = default_camera(), PR2Arm()
    thick = _nominal_start_arms(task, arm)  # dabbing: (home,); pouring: (sideways, behind)
    # the drawn arm is the (first) nominal start pose itself: the checked capsules less the margin they carry
    drawn = tuple(dataclasses.replace(c, radius_start=c.radius_start - START_MARGIN, radius_end=c.radius_end - START_MARGIN)
                  for c in thick[0])
    placements = dabbing_placements() if task == "dabbing" else pouring_placements()
    out = []
    for k, xy in placements:
        scene = _scene(task, xy)
        if any(hidden_fraction(scene, camera, capsules).max() > MAX_HIDDEN for capsules in thick):
            continue
        scene_id = WORKSPACE_ID_BASE + k
        image = render(dataclasses.replace(scene, arm=drawn), camera, np.random.default_rng([seed, scene_id]))
        xyz = np.array([o.center for o in scene.objects], dtype=np.float64)
        px = object_pixels(scene, camera)
        for a in (image, xyz, px):
            a.setflags(write=False)  # shared by every caller through the cache
        out.append(WorkspaceScene(scene_id, image, xyz, px))
    return tuple(out)


@functools.lru_cache(maxsize=8)
def _cached(task: str, seed: int) -> tuple[WorkspaceScene, ...]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # many tiny projection and IK ops: extra threads only contend
    try:
        return _build(task, seed)
    finally:
        torch.set_num_threads(threads)


def workspace_scenes(task: str, seed: int = 0) -> list[WorkspaceScene]:
    """The task's workspace scenes, in grid order (see the module docstring).

    Args:
        task: ``dabbing`` or ``pouring``.
        seed: seed of the table textures and lighting (the placements never change).

    Raises:
        ValueError: an unknown task, or a seed that is not a non-negative integer.
    """
    task_schema(task)  # ValueError listing the tasks
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return list(_cached(task, int(seed)))


workspace_scenes.cache_clear = _cached.cache_clear  # forget the rendered scenes (tests; memory)
