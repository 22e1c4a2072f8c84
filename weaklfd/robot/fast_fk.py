"""Forward kinematics of the arm's serial path only, for judging many trajectories at once.

``PR2Arm.tool_pose`` goes through pytorch-kinematics' ``forward_kinematics``, which composes 4x4
matrices for every frame of the tree below the torso (head, camera and gripper fingers included).
The evaluation only needs the tool frame, so :class:`SerialArmKinematics` reads the same chain's
frames on the path torso -> tool once and composes just those: fixed frames are folded into
constant offsets, each revolute joint is ``A + sin(q) B + (1 - cos(q)) C`` (Rodrigues with the
offset pre-multiplied), rotation and translation are kept apart. Same numbers as pytorch-kinematics
to float64 rounding (a test checks it), several times faster.

It offers the two methods the heuristics call (``tool_pose``, ``tool_position``), so it can be
passed as ``arm`` to :class:`~weaklfd.metrics.HeuristicLabeler`.
"""

from __future__ import annotations

import torch

from weaklfd.robot.kinematics import ARM_JOINTS, ROOT_LINK, TOOL_FRAME, PR2Arm


def _path(frame, target: str) -> list | None:
    """Frames from ``frame`` down to the frame named ``target`` (inclusive), or None."""
    if frame.name.strip() == target:
        return [frame]
    for child in frame.children:
        rest = _path(child, target)
        if rest is not None:
            return [frame, *rest]
    return None


def _matrix(transform, dtype) -> torch.Tensor:
    return torch.eye(4, dtype=dtype) if transform is None else transform.get_matrix()[0].to(dtype)


class SerialArmKinematics:
    """Tool-frame forward kinematics of the PR2 right arm along its serial path.

    Args:
        arm: the PR2Arm whose chain and torso offset are used (a default one if None).
        chunk: configurations composed at once (bounds the temporary memory).
    """

    def __init__(self, arm: PR2Arm | None = None, chunk: int = 262_144):
        arm = arm or PR2Arm()
        self.dtype, self.torso_offset, self.chunk = arm.dtype, arm.torso_offset, chunk
        path = _path(arm.chain.find_frame(ROOT_LINK), TOOL_FRAME)
        if path is None:
            raise ValueError(f"no path from {ROOT_LINK} to {TOOL_FRAME} in the chain")
        eye = torch.eye(4, dtype=self.dtype)
        pending = eye.clone()  # product of the fixed offsets since the last joint
        self.a, self.b, self.c, self.t, self._axis = [], [], [], [], []  # per joint: 3x3 A, B, C, (3,) translation, axis
        names = []
        for frame in path:
            offset = _matrix(frame.link.offset, self.dtype) @ _matrix(frame.joint.offset, self.dtype)
            pending = pending @ offset
            if frame.joint.joint_type == "fixed":
                continue
            if frame.joint.joint_type != "revolute":
                raise ValueError(f"joint {frame.joint.name} is {frame.joint.joint_type}; only revolute joints are supported")
            axis = torch.as_tensor(frame.joint.axis, dtype=self.dtype).flatten()
            axis = axis / axis.norm()
            k = torch.tensor([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]], dtype=self.dtype)
            rot = pending[:3, :3]
            self._axis.append(rot @ axis)  # the axis in the frame before the joint's offset
            self.a.append(rot)
            self.b.append(rot @ k)
            self.c.append(rot @ k @ k)
            self.t.append(pending[:3, 3])
            names.append(frame.joint.name)
            pending = eye.clone()
        if tuple(names) != ARM_JOINTS:
            raise ValueError(f"the chain's joints {names} are not the arm's {ARM_JOINTS}")
        self.tail = pending  # fixed offsets after the last joint (wrist roll -> tool frame)
        self.givens = self._givens_axes(path)
        self.abc = [torch.cat([a, b, c], dim=1) for a, b, c in zip(self.a, self.b, self.c)]  # (3, 9) each

    def _givens_axes(self, path) -> list[tuple[int, float]] | None:
        """(axis index, sign) per joint when no offset rotates and every axis is +-x, y or z; else None."""
        eye, out = torch.eye(3, dtype=self.dtype), []
        for a in self.a:
            if not torch.allclose(a, eye, atol=0.0, rtol=0.0):
                return None
        for frame in (f for f in path if f.joint.joint_type != "fixed"):
            axis = torch.as_tensor(frame.joint.axis, dtype=self.dtype).flatten()
            axis = axis / axis.norm()
            k = int(axis.abs().argmax())
            if float(axis.abs()[k]) != 1.0:
                return None
            out.append((k, float(axis[k])))
        return out

    def _compose(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(N, 7) -> rotation (N, 3, 3) and translation (N, 3) of the tool in base_link."""
        if self.givens is not None:
            return self._compose_givens(q)
        n = len(q)
        s, c1 = torch.sin(q), 1.0 - torch.cos(q)  # (N, 7)
        rot = torch.eye(3, dtype=self.dtype).expand(n, 3, 3).contiguous()
        pos = self.torso_offset.expand(n, 3)
        for j in range(q.shape[1]):
            pos = pos + (rot.reshape(3 * n, 3) @ self.t[j]).reshape(n, 3)  # this joint's origin
            # rot @ (A + sin q B + (1 - cos q) C) as one (3N, 3) x (3, 9) product, then a weighted sum
            abc = torch.einsum("ni,ij->nj", rot.reshape(3 * n, 3), self.abc[j]).reshape(n, 3, 3, 3)  # (N, 3, [A B C], 3)
            rot = abc[:, :, 0] + s[:, j, None, None] * abc[:, :, 1] + c1[:, j, None, None] * abc[:, :, 2]
        pos = pos + (rot.reshape(3 * n, 3) @ self.tail[:3, 3]).reshape(n, 3)
        rot = (rot.reshape(3 * n, 3) @ self.tail[:3, :3]).reshape(n, 3, 3)
        return rot, pos

    def _compose_givens(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The same for a chain whose offsets do not rotate and whose axes are +-x, y or z (the PR2
        arm's): each joint turns two columns of the rotation, a plane (Givens) rotation."""
        n = len(q)
        s, c = torch.sin(q), torch.cos(q)  # (N, 7)
        eye = torch.eye(3, dtype=self.dtype)
        cols = [eye[:, k].expand(n, 3) for k in range(3)]  # columns of the rotation, (N, 3) each
        pos = self.torso_offset.expand(n, 3)
        for j, (k, sign) in enumerate(self.givens):
            for axis, length in enumerate(self.t[j].tolist()):
                if length:
                    pos = pos + length * cols[axis]
            a, b = (k + 1) % 3, (k + 2) % 3
            sj, cj = sign * s[:, j, None], c[:, j, None]
            cols[a], cols[b] = cj * cols[a] + sj * cols[b], cj * cols[b] - sj * cols[a]
        rot = torch.stack(cols, dim=-1)  # (N, 3, 3)
        pos = pos + (rot.reshape(3 * n, 3) @ self.tail[:3, 3]).reshape(n, 3)
        rot = (rot.reshape(3 * n, 3) @ self.tail[:3, :3]).reshape(n, 3, 3)
        return rot, pos

    def tool_pose(self, q: torch.Tensor) -> torch.Tensor:
        """(..., 7) joint values -> (..., 4, 4) pose of the tool frame in base_link."""
        q = torch.as_tensor(q, dtype=self.dtype)
        batch = q.shape[:-1]
        flat = q.reshape(-1, q.shape[-1])
        out = torch.zeros(len(flat), 4, 4, dtype=self.dtype)
        out[:, 3, 3] = 1.0
        for start in range(0, len(flat), self.chunk):
            rot, pos = self._compose(flat[start : start + self.chunk])
            out[start : start + self.chunk, :3, :3] = rot
            out[start : start + self.chunk, :3, 3] = pos
        return out.reshape(*batch, 4, 4)

    def tool_position(self, q: torch.Tensor) -> torch.Tensor:
        """(..., 7) joint values -> (..., 3) tool position in base_link (m)."""
        q = torch.as_tensor(q, dtype=self.dtype)
        batch = q.shape[:-1]
        flat = q.reshape(-1, q.shape[-1])
        parts = [self._compose(flat[s : s + self.chunk])[1] for s in range(0, len(flat), self.chunk)]
        return torch.cat(parts).reshape(*batch, 3) if parts else flat.new_zeros(*batch, 3)

    def statics(self, q: torch.Tensor, bodies, gravity: float) -> tuple[torch.Tensor, torch.Tensor]:
        """(N, 7) -> gravity torques G(q) (N, 7) N m of ``bodies`` (``PR2Arm.bodies``: one lumped body per joint,
        in that joint's child frame) and the tool's linear Jacobian J_v (N, 3, 7), from one pass along the path.

        Each joint j turns about its axis z_j through its origin p_j: J_v[:, j] = z_j x (p_tool - p_j), and
        G_j = g (z_j x sum_{k >= j} m_k (c_k - p_j))_z, c_k body k's centre of mass: the gradient of the
        potential energy that ``PR2Arm.gravity_torques`` takes by autograd, in closed form.
        """
        if len(bodies) != len(self.t) or [b.n_joints for b in bodies] != list(range(1, len(self.t) + 1)):
            raise ValueError("statics needs one body per joint, in joint order")
        n = len(q)
        s, c1 = torch.sin(q), 1.0 - torch.cos(q)
        rot = torch.eye(3, dtype=self.dtype).expand(n, 3, 3).contiguous()
        pos = self.torso_offset.expand(n, 3)
        origins, axes, coms = [], [], []
        for j in range(q.shape[1]):
            pos = pos + (rot.reshape(3 * n, 3) @ self.t[j]).reshape(n, 3)
            axes.append(rot @ self._axis[j])  # the joint's axis in base_link: the offsets before it turn it
            abc = torch.einsum("ni,ij->nj", rot.reshape(3 * n, 3), self.abc[j]).reshape(n, 3, 3, 3)
            rot = abc[:, :, 0] + s[:, j, None, None] * abc[:, :, 1] + c1[:, j, None, None] * abc[:, :, 2]
            origins.append(pos)
            coms.append(pos + rot @ torch.as_tensor(bodies[j].com, dtype=self.dtype))
        tool = pos + (rot.reshape(3 * n, 3) @ self.tail[:3, 3]).reshape(n, 3)
        p, z = torch.stack(origins, dim=-1), torch.stack(axes, dim=-1)  # (N, 3, 7)
        mass = torch.tensor([b.mass for b in bodies], dtype=self.dtype)
        below = (torch.stack(coms, dim=-1) * mass).flip(-1).cumsum(-1).flip(-1)  # (N, 3, 7): sum_{k >= j} m_k c_k
        moment = below - mass.flip(0).cumsum(0).flip(0) * p  # sum_{k >= j} m_k (c_k - p_j)
        jac_v = torch.linalg.cross(z, tool[..., None] - p, dim=1)
        torques = gravity * torch.linalg.cross(z, moment, dim=1)[:, 2]
        return torques, jac_v
