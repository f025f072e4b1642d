"""The robot's sphere set for collision: arm link spheres plus the hand's spheres.

Arm spheres on frames that no joint moves (the base link) are left out: their clearance
is the same for every configuration, contributes no gradient, and a base standing on a
table would otherwise pin d at a constant negative value. Hand spheres are given in the
hand base frame (they depend on the hand joints, not on the arm) and ride on the wrist
frame of the arm.
"""

from __future__ import annotations

import torch

from armaware_ros.kinematics.arm import ArmModel
from armaware_ros.kinematics.tree import FkResult, rotate


class RobotSpheres:
    def __init__(self, arm: ArmModel):
        if arm.spheres is None:
            raise ValueError(f"arm '{arm.name}' was loaded without its sphere model")
        self.arm = arm
        moving = arm.tree.ancestors[arm.spheres.frame].any(dim=1)
        self.arm_frame = arm.spheres.frame[moving]
        self.arm_centre = arm.spheres.centre[moving]
        arm_radius = arm.spheres.radius[moving]
        self.num_arm = int(moving.sum())
        self.num_hand = len(arm.hand.spheres) if arm.hand is not None else 0
        hand_radius = arm.hand.spheres.radius if arm.hand is not None else torch.zeros(0, dtype=torch.float64)
        self.radius = torch.cat([arm_radius, hand_radius])
        self.frame = torch.cat([self.arm_frame, torch.full((self.num_hand,), arm.wrist_frame, dtype=torch.long)])

    def __len__(self) -> int:
        return self.num_arm + self.num_hand

    def hand_centres(self, q_hand: torch.Tensor | None, dtype: torch.dtype) -> torch.Tensor:
        """(B, S_h, 3) or (S_h, 3) hand sphere centres in the hand base frame."""
        if self.arm.hand is None:
            return torch.zeros(0, 3, dtype=dtype)
        return self.arm.hand.sphere_centres(q_hand, dtype=dtype)

    def world_centres(self, fk: FkResult, hand_local: torch.Tensor) -> torch.Tensor:
        """fk with batch shape (B, K) (or (B,)), hand_local (B, S_h, 3) or (S_h, 3) -> (B, K, S, 3)."""
        R = fk.R[..., self.arm_frame, :, :]
        arm = (R @ self.arm_centre.to(R).unsqueeze(-1)).squeeze(-1) + fk.p[..., self.arm_frame, :]
        Rw = fk.R[..., self.arm.wrist_frame, :, :]
        pw = fk.p[..., self.arm.wrist_frame, :]
        extra_dims = Rw.dim() - 2 - (hand_local.dim() - 2)  # broadcast hand centres over K
        local = hand_local.to(Rw).reshape(*hand_local.shape[:-2], *([1] * max(extra_dims, 0)), *hand_local.shape[-2:])
        hand = torch.einsum("...ij,...sj->...si", Rw, local) + pw.unsqueeze(-2)
        return torch.cat([arm, hand], dim=-2)

    def local_table(self, hand_local: torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
        """(B', S, 3) centres of all spheres in their own frames; B' = 1 when the hand pose is shared."""
        hand_local = hand_local.to(dtype)
        if hand_local.dim() == 2:
            hand_local = hand_local.unsqueeze(0)
        arm = self.arm_centre.to(dtype).expand(hand_local.shape[0], -1, -1)
        return torch.cat([arm, hand_local], dim=1)

    def sphere_centre(self, fk: FkResult, hand_local: torch.Tensor, sphere: torch.Tensor,
                      fusible: bool = False) -> torch.Tensor:
        """World centre (B, 3) of sphere[b] for a batch fk (B, ...) of single configurations
        (fusible: the rotation as an elementwise sum, for torch.compile)."""
        table = self.local_table(hand_local, fk.R.dtype)
        b = torch.arange(sphere.shape[0])
        rows = b if table.shape[0] > 1 else torch.zeros_like(sphere)
        s = sphere.clamp_min(0)
        f = self.frame[s]
        return rotate(fk.R[b, f], table[rows, s], fusible) + fk.p[b, f]
