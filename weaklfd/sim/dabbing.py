"""Simulated dabbing demonstrations: approach, descend, press with a force profile, release, retract.

A demonstration is planned as a tool path (poses in base_link) and a contact-force profile; the
dataset code solves the path by IK and turns force into joint efforts (gravity - counterbalance +
J^T F + noise). The hidden factors are sampled per label so that every group's ground-truth label is
known. ``variability`` (:mod:`weaklfd.sim.variability`) picks tidy (``clean``) or human-like
(``realistic``) demonstrators.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from weaklfd.schema import DABBING
from weaklfd.sim.labels import true_labels
from weaklfd.sim.motion import min_jerk, poses, rotation_from_axes, smooth_jitter
from weaklfd.sim.scene import Scene
from weaklfd.sim.variability import check_variability, resample, slow_drift, time_warp, truncated_normal

Range = tuple[float, float]
Normal = tuple[float, float, float, float]  # mean, std, lower, upper
TOOL_DOWN = rotation_from_axes((0.0, 0.0, -1.0), (1.0, 0.0, 0.0))  # gripper pointing at the table
MAX_STEPS = 240


@dataclass(frozen=True)
class DabbingConfig:
    """Every constant of the dabbing simulator.

    ``Range`` entries are drawn uniformly by the clean demonstrator, ``Normal`` entries (mean, std,
    lower, upper: a truncated normal) by the realistic one.

    Args:
        sponge_z: tool-frame height above the table at first contact (m): the sponge thickness.
        sponge_stiffness: N/m; the tool sinks force / stiffness into the sponge while pressing.
        hover: height of the approach point above the contact point (m).
        home: tool start position (m, base_link), before a random jitter of ``home_jitter`` (m).
        offset: |dab offset| from the cube centre along y (left/right) and x (front/behind) (m).
        soft_force, hard_force: peak normal force (N). The arm can push 42 N at every workspace pose
            within its effort limits (shoulder lift ~0.2-0.65 N m per N, upper-arm roll ~0.3).
        short_hold, long_hold: steps the force stays near its peak.
        fast_rise, slow_rise: steps from contact to peak force (the ramp is convex: force ~ s^2).
        approach, descend, release, retract: step counts of the free-motion phases.
        hold_decay: fraction the force relaxes over the hold (keeps the peak at the end of the ramp).
        jitter: amplitude of the teleoperator's hand wobble in x/y (m).
        realistic_*: the realistic demonstrator's versions of the entries above.
        hesitation_p, hesitation_steps: chance and length of a pause above the cube before descending.
        warp: strength of the speed variation within a demonstration (time warp).
        drift: m, slow drift of the path in x/y; press_tilt: rad, slow drift of the press direction
            away from vertical; tremor: relative force tremor.
    """

    sponge_z: float = 0.02
    sponge_stiffness: float = 4000.0
    hover: float = 0.08
    home: tuple[float, float, float] = (0.46, -0.34, 0.92)
    home_jitter: float = 0.01
    offset: Range = (0.045, 0.07)
    soft_force: Range = (14.0, 20.0)
    hard_force: Range = (38.0, 44.0)
    short_hold: Range = (6, 20)
    long_hold: Range = (66, 80)
    fast_rise: Range = (8, 18)
    slow_rise: Range = (56, 74)
    approach: Range = (24, 32)
    descend: Range = (8, 12)
    release: Range = (6, 10)
    retract: Range = (15, 20)
    hold_decay: float = 0.10
    jitter: float = 0.002
    realistic_home_jitter: float = 0.025
    realistic_offset: Normal = (0.055, 0.022, 0.0, 0.10)
    realistic_soft_force: Normal = (15.0, 4.5, 6.0, 30.0)
    realistic_hard_force: Normal = (40.5, 3.0, 26.0, 44.0)
    realistic_short_hold: Normal = (15.0, 8.0, 2.0, 60.0)
    realistic_long_hold: Normal = (72.0, 10.0, 35.0, 90.0)
    realistic_fast_rise: Normal = (13.0, 6.0, 4.0, 50.0)
    realistic_slow_rise: Normal = (64.0, 10.0, 30.0, 85.0)
    realistic_approach: Range = (20, 38)
    realistic_descend: Range = (7, 14)
    realistic_release: Range = (5, 12)
    realistic_retract: Range = (12, 22)
    hesitation_p: float = 0.35
    hesitation_steps: Range = (4, 16)
    warp: float = 0.25
    drift: float = 0.01
    press_tilt: float = 0.12
    tremor: float = 0.05


def sample_factors(
    rng: np.random.Generator, label: str, cfg: DabbingConfig = DabbingConfig(), variability: str = "clean",
    truth: dict | None = None,
) -> tuple[dict, dict]:
    """Hidden factors of one demonstration given its weak label.

    The labelled group's factor is drawn for that label; every other group's true label is drawn at
    random first (or taken from ``truth``, a balanced design's row: the random draw is still made, so
    the rest of the stream is unchanged), then its factor for that label.

    Returns:
        (factors keyed by schema factor name, true label per group name).
    """
    drawn = true_labels(DABBING, label, rng)
    truth = drawn if truth is None else truth
    clean = check_variability(variability) == "clean"

    def draw(name: str, integer: bool = False) -> float:
        if clean:
            lo, hi = getattr(cfg, name)
            return float(rng.integers(lo, hi + 1)) if integer else float(rng.uniform(lo, hi))
        x = truncated_normal(rng, *getattr(cfg, "realistic_" + name))
        return float(round(x)) if integer else x

    factors = {
        # +y is the robot's left, which the head camera shows on the image's left
        "offset_lateral_m": draw("offset") * (1 if truth["lateral"] == "left" else -1),
        # +x is away from the robot, which is behind the cube as the robot sees it
        "offset_depth_m": draw("offset") * (1 if truth["depth"] == "behind" else -1),
        "peak_force_n": draw("soft_force" if truth["force"] == "soft" else "hard_force"),
        "hold_steps": draw("short_hold" if truth["duration"] == "short" else "long_hold", integer=True),
        "rise_steps": draw("fast_rise" if truth["speed"] == "fast" else "slow_rise", integer=True),
    }
    return factors, truth


def plan(
    scene: Scene, factors: dict, rng: np.random.Generator, cfg: DabbingConfig = DabbingConfig(), variability: str = "clean"
) -> tuple[np.ndarray, np.ndarray]:
    """Tool poses (L, 4, 4) and the force the tool applies (L, 3) N, base_link, of one demonstration (L <= 240)."""
    clean = check_variability(variability) == "clean"
    pick = (lambda name: getattr(cfg, name)) if clean else (lambda name: getattr(cfg, "realistic_" + name))
    cube = np.asarray(scene.objects[0].center)
    contact = np.array(
        [cube[0] + factors["offset_depth_m"], cube[1] + factors["offset_lateral_m"], scene.table_z + cfg.sponge_z]
    )
    above = contact + np.array([0.0, 0.0, cfg.hover])
    home = np.asarray(cfg.home) + rng.uniform(-1, 1, size=3) * (cfg.home_jitter if clean else cfg.realistic_home_jitter)
    n_approach, n_descend = (int(rng.integers(lo, hi + 1)) for lo, hi in (pick("approach"), pick("descend")))
    n_release, n_retract = (int(rng.integers(lo, hi + 1)) for lo, hi in (pick("release"), pick("retract")))
    rise, hold = int(factors["rise_steps"]), int(factors["hold_steps"])
    pause = 0
    if not clean and rng.random() < cfg.hesitation_p:
        pause = int(rng.integers(cfg.hesitation_steps[0], cfg.hesitation_steps[1] + 1))
    # everything must fit in 240 steps: the hesitation, then the free motions, give way first
    press_len = rise + hold + n_release
    spare = MAX_STEPS - (press_len + n_approach + n_descend - 1 + n_retract + pause)
    if spare < 0:
        pause = max(0, pause + spare)
        spare = MAX_STEPS - (press_len + n_approach + n_descend - 1 + n_retract + pause)
    if spare < 0:
        n_approach = max(14, n_approach + spare)
        spare = MAX_STEPS - (press_len + n_approach + n_descend - 1 + n_retract + pause)
    if spare < 0:
        n_retract = max(8, n_retract + spare)

    peak = factors["peak_force_n"]
    ramp = peak * np.linspace(0.0, 1.0, rise + 1)[1:] ** 2  # convex: builds up, steepest at the peak
    relax = peak * (1.0 - cfg.hold_decay * np.linspace(0.0, 1.0, hold))
    release = relax[-1] * np.linspace(1.0, 0.0, n_release + 1)[1:]
    force_press = np.concatenate([ramp, relax, release])  # (P,)
    if not clean:  # a hand's tremor on the press, smooth and proportional to the force
        force_press = force_press * (1.0 + smooth_jitter(rng, len(force_press), 1, cfg.tremor, cycles=6.0)[:, 0])

    press = np.repeat(contact[None], len(force_press), axis=0)
    press[:, 2] -= force_press / cfg.sponge_stiffness  # the sponge gives way under the press
    hover_path = [min_jerk(home, above, n_approach)]
    if pause:
        hover_path.append(np.repeat(above[None], pause, axis=0))  # the demonstrator hesitates above the cube
    path = np.concatenate(
        hover_path
        + [
            min_jerk(above, contact, n_descend)[1:],
            press,
            min_jerk(press[-1], above + np.array([0.0, 0.0, 0.04]), n_retract + 1)[1:],
        ]
    )
    normal = np.concatenate([np.zeros(n_approach + pause + n_descend - 1), force_press, np.zeros(n_retract)])
    path[:, :2] += smooth_jitter(rng, len(path), 2, cfg.jitter)
    direction = np.tile([0.0, 0.0, -1.0], (len(path), 1))
    if not clean:
        path[:, :2] += slow_drift(rng, len(path), 2, cfg.drift)
        # the press direction drifts away from vertical: a slowly turning tilt of the pushing force
        tilt = slow_drift(rng, len(path), 2, cfg.press_tilt)
        direction = np.concatenate([np.sin(tilt), -np.ones((len(path), 1))], axis=1)
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        at = time_warp(rng, len(path), cfg.warp)  # speed that varies within the demonstration
        path, normal, direction = resample(path, at), resample(normal, at), resample(direction, at)
    assert len(path) <= MAX_STEPS, len(path)
    return poses(path, TOOL_DOWN), normal[:, None] * direction
