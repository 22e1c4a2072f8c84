"""Simulated pouring demonstrations: carry a held container above a cup, tilt it by wrist roll, return.

The container is held upright along the tool z axis. Pouring sideways, the gripper points forward
(+x) and the container stands beside the cup; pouring from behind, the gripper points across the
table (+y, turned before the carry) and the container stands behind the cup (+x), tipping towards
the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaklfd.schema import POURING
from weaklfd.sim.labels import true_labels
from weaklfd.sim.motion import min_jerk, poses, rotation_about, rotation_from_axes, smooth_jitter
from weaklfd.sim.scene import Scene
from weaklfd.sim.variability import check_variability, resample, slow_drift, time_warp, truncated_normal

Range = tuple[float, float]
Normal = tuple[float, float, float, float]  # mean, std, lower, upper
MAX_STEPS = 240
UPRIGHT_FORWARD = rotation_from_axes((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class PouringConfig:
    """Every constant of the pouring simulator.

    ``Range`` entries are drawn uniformly by the clean demonstrator; ``realistic_*`` entries (a
    ``Normal`` is mean, std, lower, upper of a truncated normal) by the realistic one.

    Args:
        home: tool start and end position (m, base_link), before a jitter of ``home_jitter`` (m).
        pour_height: tool height above the table while pouring (m).
        offset: horizontal distance of the tool from the target cup's centre (m).
        azimuth_spread: random spread of the offset direction around its nominal one (rad).
        full_tilt, partial_tilt: peak tilt from upright (rad).
        carry, pour: step counts of the carry and of the tilted hold.
        tilt_in, tilt_out, back: step counts of tilting, un-tilting and returning.
        container_kg: empty container; liquid_kg: its content at the start.
        poured_fraction_full, poured_fraction_partial: share of the liquid poured out.
        jitter: amplitude of the teleoperator's hand wobble (m).
        yaw_std: rad, realistic: error of the gripper's heading about vertical (sideways: along x,
            behind: along y).
        hesitation_p, hesitation_steps: chance and length of a pause above the cup before tilting.
        warp: strength of the speed variation within a demonstration (time warp).
        drift: m, slow drift of the path; tremor: rad, tremor of the tilt.
    """

    home: tuple[float, float, float] = (0.55, -0.30, 0.90)
    home_jitter: float = 0.01
    pour_height: float = 0.20
    offset: Range = (0.06, 0.08)
    azimuth_spread: float = 0.2
    full_tilt: Range = (1.95, 2.35)
    partial_tilt: Range = (0.80, 1.20)
    carry: Range = (30, 45)
    pour: Range = (20, 40)
    tilt_in: Range = (22, 30)
    tilt_out: Range = (22, 28)
    back: Range = (25, 35)
    container_kg: float = 0.15
    liquid_kg: float = 0.25
    poured_fraction_full: float = 0.9
    poured_fraction_partial: float = 0.4
    jitter: float = 0.002
    realistic_home_jitter: float = 0.015
    realistic_offset: Normal = (0.07, 0.012, 0.04, 0.09)
    realistic_azimuth_std: float = 0.15
    realistic_full_tilt: Normal = (2.05, 0.27, 1.2, 2.6)
    realistic_partial_tilt: Normal = (1.05, 0.27, 0.4, 1.9)
    realistic_carry: Range = (25, 50)
    realistic_pour: Range = (15, 45)
    realistic_tilt_in: Range = (22, 34)
    realistic_tilt_out: Range = (22, 30)
    realistic_back: Range = (22, 38)
    yaw_std: float = 0.1
    hesitation_p: float = 0.35
    hesitation_steps: Range = (4, 16)
    warp: float = 0.25
    drift: float = 0.01
    tremor: float = 0.03


def sample_factors(
    rng: np.random.Generator, label: str, cfg: PouringConfig = PouringConfig(), variability: str = "clean",
    truth: dict | None = None,
) -> tuple[dict, dict]:
    """Hidden factors of one pouring demonstration given its weak label (see dabbing.sample_factors)."""
    drawn = true_labels(POURING, label, rng)
    truth = drawn if truth is None else truth
    clean = check_variability(variability) == "clean"
    if truth["side"] == "behind":
        azimuth = 0.0
    else:  # beside the cup, on its left or its right
        azimuth = np.pi / 2 * (1 if rng.random() < 0.5 else -1)
    full = truth["amount"] == "fully"
    if clean:
        factors = {
            "pour_offset_m": float(rng.uniform(*cfg.offset)),
            "pour_azimuth_rad": float(azimuth + rng.uniform(-cfg.azimuth_spread, cfg.azimuth_spread)),
            "tilt_rad": float(rng.uniform(*(cfg.full_tilt if full else cfg.partial_tilt))),
            "carry_steps": float(rng.integers(cfg.carry[0], cfg.carry[1] + 1)),
            "pour_steps": float(rng.integers(cfg.pour[0], cfg.pour[1] + 1)),
        }
    else:
        factors = {
            "pour_offset_m": truncated_normal(rng, *cfg.realistic_offset),
            "pour_azimuth_rad": float(azimuth + rng.normal(0.0, cfg.realistic_azimuth_std)),
            "tilt_rad": truncated_normal(rng, *(cfg.realistic_full_tilt if full else cfg.realistic_partial_tilt)),
            "carry_steps": float(rng.integers(cfg.realistic_carry[0], cfg.realistic_carry[1] + 1)),
            "pour_steps": float(rng.integers(cfg.realistic_pour[0], cfg.realistic_pour[1] + 1)),
        }
    return factors, truth


def plan(
    scene: Scene, factors: dict, truth: dict, rng: np.random.Generator, cfg: PouringConfig = PouringConfig(),
    variability: str = "clean",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One pouring demonstration: upright tool poses (L, 4, 4), wrist-roll tilt (L,) rad, payload (L,) kg.

    The tilt is a rotation about the tool x axis, which is the wrist-roll axis: the tilted pose is the
    upright pose's IK solution with the tilt added to r_wrist_roll_joint, exactly.
    """
    cup = np.asarray(scene.objects[0 if truth["cup"] == "red_cup" else 1].center)
    az = factors["pour_azimuth_rad"]
    direction = np.array([np.cos(az), np.sin(az), 0.0])
    spot = np.array([cup[0], cup[1], scene.table_z + cfg.pour_height]) + factors["pour_offset_m"] * direction
    clean = check_variability(variability) == "clean"
    home = np.asarray(cfg.home) + rng.uniform(-1, 1, size=3) * (cfg.home_jitter if clean else cfg.realistic_home_jitter)
    # from behind the cup the demonstrator holds the container with the gripper across the table
    # from the start: turning it on the way passes the wrist through flex 0 and off its limits
    yaw = 0.0 if clean else float(rng.normal(0.0, cfg.yaw_std))  # the hand's heading is never exact
    base = rotation_about((0, 0, 1), (np.pi / 2 if truth["side"] == "behind" else 0.0) + yaw) @ UPRIGHT_FORWARD
    # tip the container's top (tool z) towards the cup, which lies along -direction; a positive
    # wrist roll turns tool z towards (tool x) cross (tool z)
    sign = 1.0 if np.dot(np.cross(base[:, 0], base[:, 2]), -direction) > 0 else -1.0

    n_carry, n_pour = int(factors["carry_steps"]), int(factors["pour_steps"])
    phases = (cfg.tilt_in, cfg.tilt_out, cfg.back) if clean else (
        cfg.realistic_tilt_in, cfg.realistic_tilt_out, cfg.realistic_back)
    n_in, n_out, n_back = (int(rng.integers(lo, hi + 1)) for lo, hi in phases)
    pause = 0
    if not clean and rng.random() < cfg.hesitation_p:
        pause = int(rng.integers(cfg.hesitation_steps[0], cfg.hesitation_steps[1] + 1))
    pause = max(0, min(pause, MAX_STEPS - (n_carry + n_in + n_pour + n_out + n_back)))
    tilt = factors["tilt_rad"] * sign
    angle = np.concatenate(
        [
            np.zeros(n_carry + pause),
            min_jerk(np.zeros(1), np.full(1, tilt), n_in + 1)[1:, 0],
            np.full(n_pour, tilt),
            min_jerk(np.full(1, tilt), np.zeros(1), n_out + 1)[1:, 0],
            np.zeros(n_back),
        ]
    )
    hold = np.repeat(spot[None], pause + n_in + n_pour + n_out, axis=0)
    path = np.concatenate([min_jerk(home, spot, n_carry), hold, min_jerk(spot, home, n_back + 1)[1:]])
    path += smooth_jitter(rng, len(path), 3, cfg.jitter)

    poured = cfg.poured_fraction_full if truth["amount"] == "fully" else cfg.poured_fraction_partial
    flow = np.concatenate([np.zeros(n_carry + pause + n_in), np.linspace(0, 1, n_pour), np.ones(n_out + n_back)])
    payload = cfg.container_kg + cfg.liquid_kg * (1.0 - poured * flow)
    if not clean:
        path += slow_drift(rng, len(path), 3, cfg.drift)
        angle = angle + np.sign(tilt) * smooth_jitter(rng, len(angle), 1, cfg.tremor, cycles=6.0)[:, 0] * (angle != 0)
        at = time_warp(rng, len(path), cfg.warp)  # speed that varies within the demonstration
        path, angle, payload = resample(path, at), resample(angle, at), resample(payload, at)
    assert len(path) <= MAX_STEPS, len(path)
    return poses(path, base), angle, payload
