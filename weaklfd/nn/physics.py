"""Joint efforts from the arm's own model: gravity - counterbalance + J_v(q)^T f.

Used by ``scene_to_efforts: physics`` (:class:`weaklfd.module.WeakLabelModule`): the decoder gives
the joint positions and the force the tool applies, and the 7 efforts follow from the PR2 right arm's
URDF (link masses, Jacobian) and its counterbalance, instead of being decoded freely. Where the arm
stands, the pose, then no longer has to be learned as part of the effort channels: a press is the
force profile alone, the same in every scene.

On simulated data this is the simulator's own effort model (``weaklfd.sim.demonstrations``), so the
decoder is told the exact torque model; a real PR2's differ (spring calibration, friction, cable
forces), which an optional residual channel per joint can absorb.
"""

from __future__ import annotations

import torch

from weaklfd.robot.kinematics import Counterbalance, PR2Arm
from weaklfd.schema import N_JOINTS

FORCE_SCALE_N = 20.0  # N per unit of the decoder's force channels: presses are ~6-44 N
FORCE_CHANNELS = 3  # x, y, z of the force the tool applies, base_link axes


class PhysicsEfforts:
    """Normalised joint positions and force channels -> normalised joint efforts.

    Positions and efforts are normalised per channel to [-1, 1] by the data's ranges (the module's
    ``channel_min`` / ``channel_max``). The torques are computed on the CPU in float32 with the joint
    positions detached: the positions learn from their own error, the force from the efforts'.

    Args:
        force_scale: N per unit of the force channels.
        counterbalance: the arm's spring counterbalance (PR2 default), None for none.

    Example:
        >>> phys = PhysicsEfforts()
        >>> lo, hi = -torch.ones(14) * 3, torch.ones(14) * 3
        >>> out = phys(torch.zeros(2, 5, 7), torch.zeros(2, 5, 3), lo, hi)
        >>> tuple(out.shape)
        (2, 5, 7)
    """

    def __init__(self, force_scale: float = FORCE_SCALE_N, counterbalance: Counterbalance | None = Counterbalance()):
        self.arm = PR2Arm(dtype=torch.float32)  # torso lift does not change torques: base_link is a translation
        self.force_scale = force_scale
        self.counterbalance = counterbalance

    def torques(self, q: torch.Tensor, force: torch.Tensor) -> torch.Tensor:
        """(B, T, 7) rad, (B, T, 3) N -> (B, T, 7) N m."""
        tau = self.arm.motor_torques(q.detach().float().cpu(), 0.0, force.float().cpu(), self.counterbalance)
        return tau.to(device=force.device, dtype=force.dtype)

    def contact_force(self, q: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
        """(B, T, 7) rad, (B, T, 7) N m -> (B, T, 3) N: the force the tool applies, the least-squares f of
        tau = gravity(q) - counterbalance(q) + J_v(q)^T f at every step (7 equations, 3 unknowns). Linear
        and differentiable in tau; q enters without gradient. What is left, the pose's share of the
        efforts, is where the arm stands, which differs from scene to scene; f is the press itself."""
        with torch.no_grad():
            qf = q.detach().float().cpu()
            rest = self.arm.motor_torques(qf, 0.0, None, self.counterbalance)  # (B, T, 7)
            jac_v = self.arm.jacobian(qf)[..., :3, :]  # (B, T, 3, 7)
            solve = torch.linalg.solve(jac_v @ jac_v.mT, jac_v)  # (J_v J_v^T)^-1 J_v: the normal equations, 3 x 3
        return torch.einsum("...ij,...j->...i", solve.to(tau), tau - rest.to(tau))

    def __call__(self, positions: torch.Tensor, force: torch.Tensor, lo: torch.Tensor, hi: torch.Tensor) -> torch.Tensor:
        """(B, T, 7) normalised positions, (B, T, 3) force channels, (14,) channel ranges -> (B, T, 7) normalised efforts."""
        span = hi - lo
        q = (positions + 1.0) / 2.0 * span[:N_JOINTS] + lo[:N_JOINTS]  # (B, T, 7) rad
        tau = self.torques(q, force * self.force_scale)
        return 2.0 * (tau - lo[N_JOINTS:]) / span[N_JOINTS:] - 1.0
