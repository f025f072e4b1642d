"""Grasp evaluator: (normalized wrist pose, hand joints, cloud feature) -> P(success).

The paper's evaluator (Appendix C): an MLP with hidden sizes [512, 256] followed by a
sigmoid, trained with binary cross-entropy on the execution-check labels of the grasp
dataset (successes and failures). Joints enter standardized with the joint regressor's
training statistics, so both heads see the same scale.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from armaware_ros.geometry.pose_vector import POSE_VECTOR_DIM
from armaware_ros.model.joint_regressor import JointStatistics


class GraspEvaluator(nn.Module):
    def __init__(self, feature_dim: int = 256, num_joints: int = 16, hidden: tuple[int, ...] = (512, 256)):
        super().__init__()
        self.stats = JointStatistics(num_joints)
        sizes = [POSE_VECTOR_DIM + num_joints + feature_dim, *hidden]
        layers: list[nn.Module] = []
        for a, b in zip(sizes[:-1], sizes[1:], strict=True):
            layers += [nn.Linear(a, b), nn.ReLU()]
        self.mlp = nn.Sequential(*layers, nn.Linear(sizes[-1], 1))

    def forward(self, pose_vector: torch.Tensor, joints: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """Success logits (B,); joints in radians; feature (B or 1, F) broadcasts."""
        feature = feature.expand(pose_vector.shape[0], -1)
        x = torch.cat([pose_vector, self.stats.standardize(joints), feature], dim=-1)
        return self.mlp(x).squeeze(-1)

    def feature_share(self, feature: torch.Tensor) -> torch.Tensor:
        """The first layer's part that one cloud's feature (1, F) contributes, bias included: (1, H).
        256 of the layer's 281 inputs are the feature, the same for every candidate of a cloud."""
        first = self.mlp[0]
        return F.linear(feature, first.weight[:, -feature.shape[-1]:], first.bias)

    def forward_with_share(self, pose_vector: torch.Tensor, joints: torch.Tensor, share: torch.Tensor
                           ) -> torch.Tensor:
        """forward's logits (to float rounding: the first layer's sum is split) from feature_share."""
        first = self.mlp[0]
        x = torch.cat([pose_vector, self.stats.standardize(joints)], dim=-1)
        h = F.linear(x, first.weight[:, :x.shape[-1]]) + share
        return self.mlp[1:](h).squeeze(-1)

    def probability(self, pose_vector: torch.Tensor, joints: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """Success probability (B,) = sigmoid(logits)."""
        return torch.sigmoid(self(pose_vector, joints, feature))
