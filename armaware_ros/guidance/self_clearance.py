"""The robot against itself, on its sphere model: the smallest clearance between the spheres of
the link pairs an arm config names (`self_collision_pairs`), and its gradient in the joints.

The paper's constraints, and the issue's CFR, know the arm against the environment only. A q* can
fold the robot into itself: in the Panda's S4, 49 % of the guided grasps the issue calls feasible
have link 7 or the hand in link 5 (docs/results.md, "S4 calibration"). With
SamplerOptions.self_collision the clearance d_self of the named pairs joins f as a third hard term,
costed as the scene clearance is (softplus, kappa), so that q* avoids self-colliding IK branches and
the guidance steers the pose away where every branch collides.

    self_collision_pairs:            # in config/arms/<arm>.yaml
      - [panda_link5, panda_link7]   # arm links (the sphere file's names) or hand links
      - [panda_link5, palm_link]

A hand link's spheres ride on the arm's wrist frame at the hand joints of the evaluation. Only the
pairs named are checked: adjacent links, whose spheres overlap at every configuration, never are.
"""

from __future__ import annotations

import torch

from armaware_ros.kinematics.arm import ArmModel
from armaware_ros.kinematics.spheres import SphereModel
from armaware_ros.kinematics.tree import FkResult, rotate


class SelfClearance:
    """arm_spheres: the arm's spheres on moving frames (ArmConstraints' table), indices 0..A-1; the
    hand's spheres follow as A.. in the hand's sphere order."""

    def __init__(self, arm: ArmModel, arm_spheres: SphereModel, pairs: list[list[str]]):
        hand = arm.hand.spheres if arm.hand is not None else None
        self.num_arm = len(arm_spheres)
        self.wrist_frame = arm.wrist_frame

        def rows(link: str) -> list[int]:
            found = [i for i, name in enumerate(arm_spheres.link_names) if name == link]
            if hand is not None:
                found += [self.num_arm + i for i, name in enumerate(hand.link_names) if name == link]
            if not found:
                known = sorted(set(arm_spheres.link_names) | set(hand.link_names if hand is not None else []))
                raise ValueError(f"arm '{arm.name}': self_collision_pairs names '{link}', which has no spheres "
                                 f"(links with spheres: {known})")
            return found

        first, second, blocks = [], [], []
        for pair in pairs:
            if not isinstance(pair, (list, tuple)) or len(pair) != 2 or pair[0] == pair[1]:
                raise ValueError(f"arm '{arm.name}': each self_collision_pairs entry must name two different links, "
                                 f"got {pair!r}")
            a, b = rows(pair[0]), rows(pair[1])
            blocks.append((a, b))
            first += [i for i in a for _ in b]
            second += [j for _ in a for j in b]
        used = sorted(set(first) | set(second))  # the spheres any pair needs, computed once per evaluation
        at = {s: k for k, s in enumerate(used)}
        self.first = torch.tensor([at[i] for i in first], dtype=torch.long)
        self.second = torch.tensor([at[j] for j in second], dtype=torch.long)
        # Each entry's pairs are a full block, one link's spheres against the other's, flattened row by row
        # as first / second are: clearance() takes the block's distances by broadcasting, which gives the
        # same values as gathering every pair's two centres at less than half the time (744 pairs of the
        # Panda at 10000 configurations: 0.21 against 0.46 s; docs/results.md "Thirty-sixth session").
        self.blocks = [(torch.tensor([at[i] for i in a], dtype=torch.long),
                        torch.tensor([at[j] for j in b], dtype=torch.long)) for a, b in blocks]
        used_t = torch.tensor(used, dtype=torch.long)
        self.arm_rows = used_t[used_t < self.num_arm]
        self.hand_rows = used_t[used_t >= self.num_arm] - self.num_arm
        self.arm_frame = arm_spheres.frame[self.arm_rows]
        self.arm_centre = arm_spheres.centre[self.arm_rows]
        hand_radius = hand.radius[self.hand_rows] if hand is not None else torch.zeros(0, dtype=torch.float64)
        radius = torch.cat([arm_spheres.radius[self.arm_rows], hand_radius])
        self.reach = radius[self.first] + radius[self.second]  # (P,) r_i + r_j
        # each used sphere's frame, for the Jacobian at the closest pair
        self.frame = torch.cat([self.arm_frame, torch.full((len(self.hand_rows),), self.wrist_frame,
                                                           dtype=torch.long)])

    @classmethod
    def of(cls, arm: ArmModel, arm_spheres: SphereModel) -> SelfClearance | None:
        """The arm config's self_collision_pairs, or None where it names none."""
        pairs = arm.config.get("self_collision_pairs")
        return cls(arm, arm_spheres, pairs) if pairs else None

    def centres(self, fk: FkResult, hand_local: torch.Tensor | None) -> torch.Tensor:
        """World centres (..., U, 3) of the used spheres for FK of batch shape (...); hand_local: the
        hand's sphere centres in its base frame, (S_h, 3) or (B, S_h, 3) with B the first batch dim."""
        dtype = fk.R.dtype
        R = fk.R[..., self.arm_frame, :, :]
        parts = [rotate(R, self.arm_centre.to(dtype)) + fk.p[..., self.arm_frame, :]]
        if len(self.hand_rows):
            if hand_local is None:
                raise ValueError("the self-collision pairs name hand links, and the evaluation has no hand spheres")
            local = hand_local[..., self.hand_rows, :].to(dtype)
            batch = fk.R.dim() - 3  # FK batch dims
            if local.dim() == 3:  # (B, U_h, 3) per pose: broadcast over the further batch dims (branches)
                local = local.reshape(local.shape[0], *([1] * (batch - 1)), *local.shape[1:])
            Rw, pw = fk.R[..., self.wrist_frame, :, :], fk.p[..., self.wrist_frame, :]
            parts.append(torch.einsum("...ij,...sj->...si", Rw, local) + pw.unsqueeze(-2))
        return torch.cat(parts, dim=-2)

    def clearance(self, fk: FkResult, hand_local: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """The smallest pair clearance |c_i - c_j| - r_i - r_j (...) and the pair attaining it (...)."""
        c = self.centres(fk, hand_local)
        distance = torch.cat([(c[..., a, None, :] - c[..., None, b, :]).norm(dim=-1).flatten(-2)
                              for a, b in self.blocks], dim=-1)  # (..., P) in the order of first / second
        return (distance - self.reach.to(c.dtype)).min(dim=-1)

    def gradient(self, fk: FkResult, hand_local: torch.Tensor | None, pair: torch.Tensor, tree,
                 axes) -> torch.Tensor:
        """d d_self / dq (B, n) at single configurations fk (batch B) and their closest pairs (B,)."""
        c = self.centres(fk, hand_local)  # (B, U, 3)
        rows = torch.arange(pair.shape[0])
        i, j = self.first[pair], self.second[pair]
        ci, cj = c[rows, i], c[rows, j]
        u = torch.nn.functional.normalize(ci - cj, dim=-1)
        Ji = tree.point_jacobian(fk, self.frame[i], ci, axes)[:, :3, :]
        Jj = tree.point_jacobian(fk, self.frame[j], cj, axes)[:, :3, :]
        return ((Ji - Jj) * u.unsqueeze(-1)).sum(1)
