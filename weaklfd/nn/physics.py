"""The force the tool applies, solved from a trajectory's joint efforts through the arm's own model.

tau = gravity(q) - counterbalance(q) + J_v(q)^T f, from the PR2 right arm's URDF (link masses, Jacobian) and
its counterbalance: what is left of the efforts after the pose's share is the press itself, the same in every
scene. Used by :class:`~weaklfd.losses.PressTransport`. On simulated data this is the simulator's own effort
model (``weaklfd.sim.demonstrations``); a real PR2's differ (spring calibration, friction, cable forces).
"""

from __future__ import annotations

import torch

from pytorch_kinematics.chain import _FKAnalyticalBackward

from weaklfd.robot.kinematics import ARM_JOINTS, GRAVITY, TOOL_FRAME, Counterbalance, PR2Arm

FORCE_SCALE_N = 20.0  # N per unit in which the press-transport error is measured: presses are ~6-44 N


class PhysicsEfforts:
    """The PR2 right arm's torque model, solved for the contact force.

    Args:
        force_scale: N per unit of the force error.
        counterbalance: the arm's spring counterbalance (PR2 default), None for none.

    Example:
        >>> phys = PhysicsEfforts()
        >>> f = phys.contact_force(torch.zeros(2, 5, 7), torch.zeros(2, 5, 7))
        >>> tuple(f.shape)
        (2, 5, 3)
    """

    def __init__(self, force_scale: float = FORCE_SCALE_N, counterbalance: Counterbalance | None = Counterbalance()):
        self.arm = PR2Arm(dtype=torch.float32)  # torso lift does not change torques: base_link is a translation
        self.force_scale = force_scale
        self.counterbalance = counterbalance

    def statics(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(N, 7) rad -> the pose's own efforts gravity(q) - counterbalance(q) (N, 7) N m and the linear Jacobian J_v
        (N, 3, 7): bit for bit ``arm.motor_torques(q, 0.0, None, counterbalance)`` and ``arm.jacobian(q)[:, :3]``, from
        one pass of pytorch-kinematics' forward kinematics where those two make one each (~0.6x the time)."""
        arm, chain = self.arm, self.arm.chain
        flat = torch.as_tensor(q, dtype=arm.dtype).reshape(-1, len(ARM_JOINTS))
        transforms = chain.forward_kinematics_tensor(flat)  # (frames, N, 4, 4); flat has no gradient
        jac_v = chain.jacobian_tensor(flat, all_transforms=transforms)[:, :3, :]  # as PR2Arm.jacobian
        # as PR2Arm.gravity_torques: the same transforms, the same analytical backward, the same potential
        payload = torch.as_tensor(0.0, dtype=arm.dtype).expand(flat.shape[:-1]).reshape(-1)
        with torch.enable_grad():
            qv = flat.detach().requires_grad_(True)
            attached = _FKAnalyticalBackward.apply(qv, transforms, chain._dof_frame_indices, chain._dof_ancestor_mask,
                                                   chain._dof_is_revolute, chain.axes)
            frames = {chain.idx_to_frame[fi.item()]: attached[fi] for fi in chain.get_all_frame_indices()}
            height = payload * frames[TOOL_FRAME][:, 2, 3]  # (N,) kg m
            for body in arm.bodies:
                m = frames[body.frame]  # (N, 4, 4)
                com = torch.tensor(body.com, dtype=arm.dtype)
                height = height + body.mass * (m[:, 2, :3] @ com + m[:, 2, 3])
            (links,) = torch.autograd.grad(GRAVITY * height.sum(), qv)
        rest = links  # as PR2Arm.motor_torques with no payload and no force
        if self.counterbalance is not None:
            mask = torch.zeros(len(ARM_JOINTS), dtype=arm.dtype)
            mask[list(self.counterbalance.joints)] = self.counterbalance.fraction
            rest = rest - links * mask
        return rest, jac_v

    def contact_force(self, q: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
        """(B, T, 7) rad, (B, T, 7) N m -> (B, T, 3) N: the force the tool applies, the least-squares f of
        tau = gravity(q) - counterbalance(q) + J_v(q)^T f at every step (7 equations, 3 unknowns). Linear
        and differentiable in tau; q enters without gradient. What is left, the pose's share of the
        efforts, is where the arm stands, which differs from scene to scene; f is the press itself."""
        with torch.no_grad():
            qf = q.detach().float().cpu()
            rest, jac_v = self.statics(qf)  # (N, 7), (N, 3, 7)
            rest, jac_v = rest.reshape(qf.shape), jac_v.reshape(*qf.shape[:-1], 3, qf.shape[-1])  # (B, T, 7), (B, T, 3, 7)
            solve = torch.linalg.solve(jac_v @ jac_v.mT, jac_v)  # (J_v J_v^T)^-1 J_v: the normal equations, 3 x 3
        return torch.einsum("...ij,...j->...i", solve.to(tau), tau - rest.to(tau))
