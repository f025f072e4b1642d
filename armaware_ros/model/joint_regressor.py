"""Hand-joint regressor: (normalized wrist pose, cloud feature) -> hand joint angles.

Predicts the grasp joint targets that the execution check closes the hand to. Targets are
standardized with the training set's per-joint mean and standard deviation (buffers saved
with the weights), and predictions are clamped to the range seen in training, which lies
inside the hand's joint limits.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from armaware_ros.geometry.pose_vector import POSE_VECTOR_DIM


class JointStatistics(nn.Module):
    """Per-joint mean / std / min / max of the training targets, as buffers."""

    def __init__(self, num_joints: int):
        super().__init__()
        self.register_buffer("mean", torch.zeros(num_joints))
        self.register_buffer("std", torch.ones(num_joints))
        self.register_buffer("low", torch.full((num_joints,), -torch.pi))
        self.register_buffer("high", torch.full((num_joints,), torch.pi))

    @torch.no_grad()
    def fit(self, joints: torch.Tensor) -> None:
        self.mean.copy_(joints.mean(0))
        self.std.copy_(joints.std(0).clamp(min=1e-3))
        self.low.copy_(joints.min(0).values)
        self.high.copy_(joints.max(0).values)

    def standardize(self, joints: torch.Tensor) -> torch.Tensor:
        return (joints - self.mean) / self.std

    def unstandardize(self, z: torch.Tensor) -> torch.Tensor:
        return torch.maximum(torch.minimum(z * self.std + self.mean, self.high), self.low)


class JointRegressor(nn.Module):
    """MLP [hidden...] from [v (9), feature (F)] to standardized joints; see `predict`."""

    def __init__(self, feature_dim: int = 256, num_joints: int = 16, hidden: tuple[int, ...] = (256, 256)):
        super().__init__()
        self.num_joints = num_joints
        self.stats = JointStatistics(num_joints)
        sizes = [POSE_VECTOR_DIM + feature_dim, *hidden]
        layers: list[nn.Module] = []
        for a, b in zip(sizes[:-1], sizes[1:], strict=True):
            layers += [nn.Linear(a, b), nn.SiLU()]
        self.mlp = nn.Sequential(*layers, nn.Linear(sizes[-1], num_joints))

    def forward(self, pose_vector: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """Standardized joints (B, J); feature (B or 1, F) broadcasts over candidates."""
        feature = feature.expand(pose_vector.shape[0], -1)
        return self.mlp(torch.cat([pose_vector, feature], dim=-1))

    def predict(self, pose_vector: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """Joint angles (B, J) in radians."""
        return self.stats.unstandardize(self(pose_vector, feature))

    def feature_share(self, feature: torch.Tensor) -> torch.Tensor:
        """The first layer's part that one cloud's feature (1, F) contributes, bias included: (1, H).
        256 of the layer's 265 inputs are the feature, the same for every candidate of a cloud."""
        first = self.mlp[0]
        return F.linear(feature, first.weight[:, POSE_VECTOR_DIM:], first.bias)

    def predict_with_share(self, pose_vector: torch.Tensor, share: torch.Tensor) -> torch.Tensor:
        """predict's joints (to float rounding: the first layer's sum is split) from feature_share."""
        first = self.mlp[0]
        h = F.linear(pose_vector, first.weight[:, :POSE_VECTOR_DIM]) + share
        return self.stats.unstandardize(self.mlp[1:](h))
