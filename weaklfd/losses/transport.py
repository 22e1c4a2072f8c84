"""The dab, the press and the pour moved to another scene (not in the paper).

Each demonstration's posterior mean is decoded with another demonstration's image code (a random permutation
of the batch, which may leave a row its own). With one demonstration per scene the decoder could take where and
how hard a demonstration pressed from which scene it is in; these terms ask c to carry both. The image code is
detached everywhere here, in the posterior too: with that path open the scene loss stalled.

With ``swap: each`` the decode also takes every axis of c that is not spatial (dabbing: force, duration, speed;
pouring: side, amount) from another row, its own donor per axis: the dab or the cup must still come from the row's
own spatial axes, and each part of the press or the pour from its own axis' donor, so no concept may be read from
another's axis, and the decoder learns combinations no single demonstration shows.
"""

from __future__ import annotations

import hashlib
import math
import weakref

import torch

from weaklfd.errors import ConfigError
from weaklfd.losses.base import LossTerm, Step
from weaklfd.metrics.heuristics import DabbingThresholds, press_signals
from weaklfd.metrics.points import SPATIAL
from weaklfd.nn.losses import dab_landmarks, pour_landmarks, pour_manner, pour_stretch, soft_extreme_times, soft_held_fraction
from weaklfd.nn.physics import PhysicsEfforts
from weaklfd.robot.camera import Kinect2Camera
from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.schema import LANDMARKS, N_JOINTS, TRAJECTORY


class _LatestCode:
    """The trajectory encoder's latest output and (weakly) its input: the step's transport terms reuse the code the
    forward pass made of the batch instead of encoding it again. Never copied or pickled with the module."""

    __slots__ = ("source", "code")

    def __init__(self, source: torch.Tensor | None = None, code: torch.Tensor | None = None):
        self.source, self.code = (None if source is None else weakref.ref(source)), code

    def of(self, trajectory: torch.Tensor) -> torch.Tensor | None:
        """The code if it was made of this very tensor, else None."""
        return self.code if self.source is not None and self.source() is trajectory else None

    def __deepcopy__(self, memo):
        return _LatestCode()

    def __reduce__(self):
        return (_LatestCode, ())


def _keep_code(module, inputs, output) -> None:  # a forward hook (module level, so a module with it pickles)
    module._latest_code = _LatestCode(inputs[0], output)


def keep_trajectory_codes(net) -> None:
    """Let :func:`transported` reuse the step's trajectory code (registered once per network)."""
    encoder = net.trajectory_encoder
    if _keep_code not in encoder._forward_hooks.values():
        encoder.register_forward_hook(_keep_code)


def _posterior_mean(net, i: torch.Tensor, trajectory: torch.Tensor) -> torch.Tensor:
    """``net.posterior(i, trajectory)``'s mean, with the trajectory code of the step's forward pass when it is this
    trajectory's: the encoder is deterministic, so the same values, and the gradients through it the same sums."""
    latest = getattr(net.trajectory_encoder, "_latest_code", None)
    code = latest.of(trajectory) if latest is not None else None
    if code is None:
        return net.posterior(i, trajectory)[0]
    return net.posterior_mlp(torch.cat([i, code], dim=-1))[0]  # as WeakLabelNet.posterior: [i; tau]


class RowMemo:
    """Row by row results of a pure function of a batch's own trajectories (its dab, its force), kept by the rows'
    bytes: a DemoDataset's augmented copies are the same every epoch, so after the first each is looked up. Rows
    are independent in these functions (a row's result does not depend on the rest of its batch), so a looked-up
    row is bit for bit what computing it in the batch would give. Not state: a new module starts empty.

    Args:
        capacity: rows kept; past it the memo starts over (a dataset augmented anew every epoch never repeats).
    """

    def __init__(self, capacity: int = 65_536):
        self.capacity, self.rows = capacity, {}

    @staticmethod
    def _key(row: tuple[torch.Tensor, ...]) -> bytes:
        h = hashlib.blake2b(digest_size=16)
        for x in row:
            h.update(str((x.dtype, tuple(x.shape))).encode())
            h.update(x.detach().cpu().contiguous().numpy().tobytes())
        return h.digest()

    def __call__(self, fn, *tensors: torch.Tensor) -> torch.Tensor:
        """``fn(*tensors)`` (each (B, ...), no gradient), computing only the rows not seen before."""
        keys = [self._key(row) for row in zip(*tensors)]
        if len(self.rows) + len(keys) > self.capacity:
            self.rows.clear()
        missing = [b for b, k in enumerate(keys) if k not in self.rows]
        if missing:
            for b, value in zip(missing, fn(*(t[missing] for t in tensors))):
                self.rows[keys[b]] = value.detach()
        return torch.stack([self.rows[k] for k in keys])


def swapped_groups(net) -> list:
    """The groups whose axes a swapped decode takes from donors: the task's groups that are not spatial (dabbing:
    force, duration, speed; pouring: side, amount), in axis order."""
    return [g for g in net.schema.groups if g.modality != SPATIAL]


def swapped_axes(net) -> list[int]:
    """The latent axes of :func:`swapped_groups`."""
    return [g.axis for g in swapped_groups(net)]


SWAPS = ("none", "each")  # where the transported decode takes c's non-spatial axes from (module docstring)


def transported(step: Step, swap: str = "none", rows: int | None = None) -> dict:
    """The decode the terms read, once per step, form and ``rows``: the batch's first ``rows`` rows (None: all; the
    batch is shuffled, so they are a random part of it) decoded, ``perm`` ((R,): the scene each is decoded in, any
    of the batch's), ``donors`` ((R, E): the row, any of the batch's, whose value of each of
    :func:`swapped_axes` was decoded; the row itself for ``none``, a permutation per axis for ``each``), the decoded
    trajectory normalised (``decoded``) and in radians and newton metres (``positions``/``efforts``), and the
    batch's own trajectories, every row (``own_positions``/``own_efforts``). Fewer rows draw the same
    permutations and keep their first ``rows`` entries, so those rows decode as they would in the whole batch."""
    key = f"transported_{swap}" if rows is None else f"transported_{swap}_{rows}"
    if key not in step.cache:
        net, batch = step.net, step.batch
        i = step.out["i"].detach()
        c = _posterior_mean(net, i, batch[TRAJECTORY])
        n = len(c) if rows is None else min(rows, len(c))
        perm = torch.randperm(len(c), generator=step.noise("transport")).to(c.device)[:n]
        axes = swapped_axes(net)
        donors = torch.arange(n, device=c.device)[:, None].repeat(1, len(axes))
        decoded = c[:n]
        if swap == "each":
            noise = step.noise("transport_donor")
            donors = torch.stack([torch.randperm(len(c), generator=noise) for _ in axes], dim=1).to(c.device)[:n]
            decoded = c[:n].clone()
            for k, a in enumerate(axes):
                decoded[:, a] = c[donors[:, k], a]
        normalized = net.decode(decoded, i[perm])
        positions, efforts = net.denormalize(normalized)
        own_positions, own_efforts = net.denormalize(batch[TRAJECTORY])
        step.cache[key] = {"c": c, "perm": perm, "donors": donors, "decoded": normalized, "positions": positions,
                           "efforts": efforts, "own_positions": own_positions, "own_efforts": own_efforts}
    return step.cache[key]


def moved_point_error(made: torch.Tensor, own: torch.Tensor, here: torch.Tensor, there: torch.Tensor, c: torch.Tensor):
    """The squared error (landmark units, summed over u and v) of ``made`` (B, 2) against the row's ``own`` point
    moved with its landmark from ``here`` to ``there`` (B, 2 each), averaged over the rows whose landmarks were both
    found (0, with ``c``'s graph, if none); elsewhere no target and no NaN gradient."""
    target = own - here + there
    found = torch.isfinite(target).all(-1)
    err = (made - torch.where(found[:, None], target, made.detach())).pow(2).sum(-1)
    return err[found].mean() if found.any() else c.sum() * 0.0


def _swap(term: str, value, name: str = "swap_efforts") -> str:
    if value not in SWAPS:
        raise ConfigError(f"{term}: {name} must be one of {', '.join(SWAPS)}, got {value!r}")
    return value


def _rows(term: str, value) -> int | None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 2):
        raise ConfigError(f"{term}: rows must be an integer >= 2 or null (every row), got {value!r}")
    return value


class Transport(LossTerm):
    """weight * D: the squared error (landmark units, [-1, 1]; summed over u and v, averaged over the rows whose
    cubes were both found, 0 if none) of the transported trajectory's dab (the tool's lowest point, in the image)
    against the row's own dab moved with the cube: where the dab lies relative to the cube comes from c.

    Args:
        weight: the term's weight.
        swap_efforts: ``none`` or ``each``: where the decode takes c's effort axes from (module docstring); the
            dab's target is the row's own in both.
        rows: the batch's rows decoded in another scene (:func:`transported`; None: every row).
    """

    name = "transport"
    summary = "dab transported to another scene"
    tasks = ("dabbing",)

    def __init__(self, weight: float = 1.0, swap_efforts: str = "none", rows: int | None = None):
        super().__init__(weight)
        self.swap_efforts, self.rows = _swap("Transport", swap_efforts), _rows("Transport", rows)

    def init_args(self) -> dict:
        return {"weight": self.weight, "swap_efforts": self.swap_efforts} | ({} if self.rows is None else {"rows": self.rows})

    def setup(self, net) -> None:
        super().setup(net)
        keep_trajectory_codes(net)
        arm = PR2Arm(dtype=torch.float32)  # the dab's pixel as the heuristics find it (the default arm and camera)
        self._geometry = (arm, Kinect2Camera(), SerialArmKinematics(arm))
        self._own = RowMemo()  # the demonstration's own dab

    def forward(self, step: Step):
        if len(step.out["i"]) < 2:
            return [], {}
        t = transported(step, self.swap_efforts, self.rows)
        made = dab_landmarks(t["positions"], *self._geometry)
        n = len(made)
        with torch.no_grad():
            own = self._own(lambda positions: dab_landmarks(positions, *self._geometry), t["own_positions"][:n])
        cube = step.batch[LANDMARKS][:, 0].to(made)
        transport = moved_point_error(made, own, cube[:n], cube[t["perm"]], t["c"])
        return [self.weight * transport], {self.name: transport}


class PressTransport(LossTerm):
    """weight * F: the squared error (units of 20 N, summed over time and x, y, z, averaged over the batch) of
    the force the tool applies in the transported trajectory, solved from its efforts through the PR2 arm's
    torque model (:meth:`~weaklfd.nn.physics.PhysicsEfforts.contact_force`), against the demonstration's own.
    The efforts themselves differ from scene to scene with the pose; the force does not.

    Args:
        weight: the term's weight.
        swap_efforts: ``none`` (the row's own force over time is the target) or ``each`` (a donor per effort
            axis: the decoded press's features, each against its axis' donor's:
            the largest force (units of 20 N), the fraction of T the heuristics' press signals stay within the
            duration band of their peak (:func:`~weaklfd.nn.losses.soft_held_fraction`) and when they peak, as a
            fraction of T (:func:`~weaklfd.nn.losses.soft_extreme_times`), squared errors summed).
        temperature: the smooth count's and the smooth peak time's temperature (``each``), in normalised units.
        rows: the batch's rows decoded in another scene (:func:`transported`; None: every row); the donors are
            any of the batch's rows.
    """

    name = "press_transport"
    summary = "press transported to another scene"
    tasks = ("dabbing",)

    def __init__(self, weight: float = 1.0, swap_efforts: str = "none", temperature: float = 0.02, rows: int | None = None):
        super().__init__(weight)
        self.swap_efforts, self.rows = _swap("PressTransport", swap_efforts), _rows("PressTransport", rows)
        if not float(temperature) > 0:
            raise ConfigError(f"PressTransport: temperature must be > 0, got {temperature}")
        self.temperature = float(temperature)

    def init_args(self) -> dict:
        out = {"weight": self.weight, "swap_efforts": self.swap_efforts, "temperature": self.temperature}
        return out | ({} if self.rows is None else {"rows": self.rows})

    def setup(self, net) -> None:
        super().setup(net)
        keep_trajectory_codes(net)
        self._physics = PhysicsEfforts()
        self._own = RowMemo()  # the demonstration's own force

    def forward(self, step: Step):
        if len(step.out["i"]) < 2:
            return [], {}
        t = transported(step, self.swap_efforts, self.rows)
        with torch.no_grad():
            own_force = self._own(self._physics.contact_force, t["own_positions"], t["own_efforts"])
        force = self._physics.contact_force(t["positions"], t["efforts"])
        if self.swap_efforts == "each":
            press = self._feature_error(step, t, force, own_force)
        else:
            err = (force - own_force[: len(force)]) / self._physics.force_scale
            press = err.pow(2).sum(dim=(1, 2)).mean()
        return [self.weight * press], {self.name: press}

    def _feature_error(self, step: Step, t: dict, force: torch.Tensor, own_force: torch.Tensor) -> torch.Tensor:
        """The ``each`` form's squared feature errors, each against its own effort axis' donor, averaged over B."""
        donor = {g.name: t["donors"][:, k] for k, g in enumerate(swapped_groups(step.net))}
        band, scale = DabbingThresholds().band, self._physics.force_scale
        made, own = press_signals(t["decoded"][..., N_JOINTS:]), press_signals(step.batch[TRAJECTORY][..., N_JOINTS:])
        peak = force.norm(dim=-1).amax(dim=1) / scale
        held = soft_held_fraction(made, band, self.temperature)
        when = soft_extreme_times(made, self.temperature)[0]
        with torch.no_grad():
            own_peak = own_force.norm(dim=-1).amax(dim=1) / scale
            own_held = (own >= own.amax(dim=1, keepdim=True) - band).float().mean(dim=1)
            own_when = soft_extreme_times(own, self.temperature)[0]
        err = (peak - own_peak[donor["force"]]).pow(2) + (held - own_held[donor["duration"]]).pow(2).sum(-1)
        return (err + (when - own_when[donor["speed"]]).pow(2).sum(-1)).mean()


class PourTransport(LossTerm):
    """weight * D: as :class:`Transport` for pouring: the transported trajectory's pour point must lie where the
    row's own pour point lies relative to the cup it poured into (the nearer of the two, by colour), relative to
    the same-coloured cup of the other scene: which cup, and where at it, come from c.

    With ``swap_manner: each`` the decode takes c's side and amount axes each from a donor row (module docstring):
    the cup stays the row's own, the place at it becomes the side donor's, and ``manner_weight`` scores the manner
    as the heuristics read it (:func:`~weaklfd.nn.losses.pour_manner`): the held tilt (rad) against the amount
    donor's, the gripper's direction in the table plane against the side donor's, squared errors summed.

    The pour point and the manner are read in the pour as the heuristics find it, the tilt held for
    :attr:`~weaklfd.metrics.heuristics.PouringThresholds.hold_steps` steps (read at the single largest tilt, the
    decoder learnt to tip the container at the first step instead of pouring). ``upright_weight`` scores the held
    container's tilt over the first and last ``upright_steps`` steps, where every demonstration holds it upright (it
    carries and returns it): ``1 - cos(tilt)`` summed over those steps, averaged over the rows.

    Args:
        weight: the term's weight.
        rim_z: the cups' rim height (m, base_link), onto which the pour point is dropped (the simulator's 0.80).
        swap_manner: ``none`` or ``each``.
        manner_weight: the manner error's weight (0: not scored).
        upright_weight: the weight of the tilt at the start and the end (0: not scored).
        upright_steps: how many steps at each end are scored.
        rows: the batch's rows decoded in another scene (:func:`transported`; None: every row).
    """

    name = "pour_transport"
    summary = "pour transported to another scene"
    tasks = ("pouring",)

    def __init__(
        self, weight: float = 1.0, rim_z: float = 0.80, swap_manner: str = "none", manner_weight: float = 0.0,
        upright_weight: float = 0.0, upright_steps: int = 10, rows: int | None = None,
    ):
        super().__init__(weight)
        self.rows = _rows("PourTransport", rows)
        if isinstance(rim_z, bool) or not isinstance(rim_z, (int, float)) or not math.isfinite(rim_z):
            raise ConfigError(f"PourTransport: rim_z must be a finite number of metres, got {rim_z!r}")
        _swap("PourTransport", swap_manner, "swap_manner")
        if isinstance(manner_weight, bool) or not isinstance(manner_weight, (int, float)) or not manner_weight >= 0:
            raise ConfigError(f"PourTransport: manner_weight must be a number >= 0, got {manner_weight!r}")
        if isinstance(upright_weight, bool) or not isinstance(upright_weight, (int, float)) or not upright_weight >= 0:
            raise ConfigError(f"PourTransport: upright_weight must be a number >= 0, got {upright_weight!r}")
        if isinstance(upright_steps, bool) or not isinstance(upright_steps, int) or not 1 <= upright_steps <= 60:
            raise ConfigError(f"PourTransport: upright_steps must be an integer from 1 to 60, got {upright_steps!r}")
        self.rim_z, self.swap_manner, self.manner_weight = float(rim_z), swap_manner, float(manner_weight)
        self.upright_weight, self.upright_steps = float(upright_weight), upright_steps

    def init_args(self) -> dict:
        out = {"weight": self.weight, "rim_z": self.rim_z}
        if self.swap_manner != "none" or self.manner_weight:
            out.update(swap_manner=self.swap_manner, manner_weight=self.manner_weight)
        if self.upright_weight:
            out.update(upright_weight=self.upright_weight, upright_steps=self.upright_steps)
        return out | ({} if self.rows is None else {"rows": self.rows})

    def setup(self, net) -> None:
        super().setup(net)
        keep_trajectory_codes(net)
        arm = PR2Arm(dtype=torch.float32)
        self._geometry = (arm, Kinect2Camera())
        self._search = SerialArmKinematics(arm)
        self._own = RowMemo()  # the demonstration's own pour point
        self._own_manner = RowMemo()

    def _pour_point(self, positions: torch.Tensor, stretch=None) -> torch.Tensor:
        return pour_landmarks(positions, *self._geometry, self.rim_z, self._search, stretch)

    def _manner(self, positions: torch.Tensor, stretch=None) -> torch.Tensor:
        return pour_manner(positions, self._geometry[0], self._search, stretch)

    def forward(self, step: Step):
        if len(step.out["i"]) < 2:
            return [], {}
        t = transported(step, self.swap_manner, self.rows)
        stretch = pour_stretch(t["positions"], self._search)  # the decode's pour, found once for both readings
        made = self._pour_point(t["positions"], stretch)
        with torch.no_grad():
            own = self._own(self._pour_point, t["own_positions"])
        cups = step.batch[LANDMARKS].to(made)  # (B, 2, 2)
        side, amount = t["donors"].unbind(1)  # the donors of the side and amount axes
        poured = (own[:, None] - cups).norm(dim=-1).nan_to_num(float("inf")).argmin(dim=1)  # (B,) the cup it poured into
        # the side donor's place at its cup, moved to the cup of the row's colour in the other scene
        transport = moved_point_error(made, own[side], cups[side, poured[side]], cups[t["perm"], poured[: len(made)]], t["c"])
        parts, logs = [self.weight * transport], {self.name: transport}
        if self.manner_weight:
            with torch.no_grad():
                own_manner = self._own_manner(self._manner, t["own_positions"])
            target = torch.cat([own_manner[amount, :1], own_manner[side, 1:]], dim=1)  # tilt; gripper direction
            manner = (self._manner(t["positions"], stretch) - target).pow(2).sum(-1).mean()
            parts.append(self.manner_weight * manner)
            logs["pour_manner"] = manner
        if self.upright_weight:
            upright = held_tilt_at_ends(t["positions"], self._geometry[0], self.upright_steps)
            parts.append(self.upright_weight * upright)
            logs["pour_upright"] = upright
        return parts, logs


def held_tilt_at_ends(positions: torch.Tensor, arm, steps: int) -> torch.Tensor:
    """(B, T, 7) joint positions (rad) -> the held container's ``1 - cos(tilt)`` (0 upright, 2 upside down) summed
    over the first and the last ``steps`` steps, averaged over the rows; differentiable in the positions."""
    ends = torch.cat([positions[:, :steps], positions[:, -steps:]], dim=1)
    up = arm.tool_pose(ends)[..., 2, 2]  # (B, 2 steps): the container axis' (tool z) vertical component
    return (1.0 - up).sum(dim=1).mean()
