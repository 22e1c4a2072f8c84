"""The force the tool applies, solved from a trajectory's joint efforts through the arm's own model.

tau = gravity(q) - counterbalance(q) + J_v(q)^T f, from the PR2 right arm's URDF (link masses, Jacobian) and
its counterbalance: what is left of the efforts after the pose's share is the press itself, the same in every
scene. Used by :class:`~weaklfd.losses.PressTransport`. On simulated data this is the simulator's own effort
model (``weaklfd.sim.demonstrations``); a real PR2's differ (spring calibration, friction, cable forces).
"""

from __future__ import annotations

import torch

from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.robot.kinematics import ARM_JOINTS, GRAVITY, Counterbalance, PR2Arm

FORCE_SCALE_N = 20.0  # N per unit in which the press-transport error is measured: presses are ~6-44 N


class PhysicsEfforts:
    """The PR2 right arm's torque model, solved for the contact force.

    Args:
        force_scale: N per unit of the force error.
        counterbalance: the arm's spring counterbalance (PR2 default), None for none.

    Example:
        >>> phys = PhysicsEfforts()
        >>> f = phys.contact_force(torch.full((2, 5, 7), -0.5), torch.zeros(2, 5, 7))
        >>> tuple(f.shape)
        (2, 5, 3)
    """

    def __init__(self, force_scale: float = FORCE_SCALE_N, counterbalance: Counterbalance | None = Counterbalance()):
        self.arm = PR2Arm(dtype=torch.float32)  # torso lift does not change torques: base_link is a translation
        self._serial = SerialArmKinematics(self.arm)
        self.force_scale = force_scale
        self.counterbalance = counterbalance

    def statics(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(N, 7) rad -> the pose's own efforts gravity(q) - counterbalance(q) (N, 7) N m and the linear Jacobian J_v
        (N, 3, 7): ``arm.motor_torques(q, 0.0, None, counterbalance)`` and ``arm.jacobian(q)[:, :3]`` to float
        rounding, in closed form along the arm's serial path (:meth:`~weaklfd.robot.fast_fk.SerialArmKinematics.statics`)
        instead of through pytorch-kinematics' tree (about 6x faster; a test checks the two agree)."""
        flat = torch.as_tensor(q, dtype=self.arm.dtype).reshape(-1, len(ARM_JOINTS))
        links, jac_v = self._serial.statics(flat, self.arm.bodies, GRAVITY)
        rest = links
        if self.counterbalance is not None:
            mask = torch.zeros(len(ARM_JOINTS), dtype=self.arm.dtype)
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
