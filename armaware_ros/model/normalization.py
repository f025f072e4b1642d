"""The normalized pose space the diffusion model works in, and its exact inverse.

The model frame is any right-handed frame with z pointing up (against gravity), e.g. the
table frame of the grasp dataset or an arm's base frame. Inside it, a wrist pose T (4x4,
the hand's palm frame) is mapped to the 9-D vector of `armaware_ros.geometry.pose_vector`
and normalized with the centroid c of the object's (partial) point cloud and a fixed
length scale s (metres):

    v = [(p - c) / s,  r6(R)]            p = T[:3, 3], R = T[:3, :3]
    T = [[gs(v[3:9]), c + s * v[:3]], [0, 1]]

r6 is the continuous 6-D rotation representation (first two rows of R, unit-norm and
orthogonal, so already of order one); gs is its Gram-Schmidt inverse. The cloud itself is
fed to the encoder as (points - c) / s. Because c and s are the only parameters and the
map is affine in the translation, a gradient G_p = d g / d p of any constraint g with
respect to the metric translation becomes d g / d v[:3] = s * G_p, and the rotation part
is untouched (the guided sampler differentiates through `to_matrix` or uses this rule).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from armaware_ros.geometry.pose_vector import matrix_to_pose_vector, pose_vector_to_matrix

# Default length scale: the dataset's objects are 4-20 cm and wrist positions lie within
# about 20 cm of the cloud centroid, so normalized translations are of order one.
DEFAULT_TRANSLATION_SCALE = 0.1


@dataclass(frozen=True)
class PoseNormalizer:
    """Maps model-frame wrist poses to the normalized 9-D diffusion vector and back.

    centroid: (3,) or (..., 3) cloud centroid(s) in the model frame (metres); batch
    dimensions broadcast against the poses. scale: metres per normalized unit.
    """

    centroid: torch.Tensor
    scale: float = DEFAULT_TRANSLATION_SCALE

    @classmethod
    def from_cloud(cls, points: torch.Tensor, scale: float = DEFAULT_TRANSLATION_SCALE) -> PoseNormalizer:
        """Centroid of a (..., N, 3) cloud in the model frame."""
        return cls(points.mean(dim=-2), scale)

    def normalize_points(self, points: torch.Tensor) -> torch.Tensor:
        """(..., N, 3) model-frame points -> encoder input (points - c) / s."""
        return (points - self.centroid.unsqueeze(-2)) / self.scale

    def to_vector(self, T: torch.Tensor) -> torch.Tensor:
        """(..., 4, 4) model-frame wrist poses -> (..., 9) normalized vectors."""
        v = matrix_to_pose_vector(T)
        return torch.cat([(v[..., :3] - self.centroid) / self.scale, v[..., 3:]], dim=-1)

    def to_matrix(self, v: torch.Tensor) -> torch.Tensor:
        """(..., 9) normalized vectors -> (..., 4, 4) model-frame poses (differentiable)."""
        metric = torch.cat([v[..., :3] * self.scale + self.centroid, v[..., 3:]], dim=-1)
        return pose_vector_to_matrix(metric)

    def translation_gradient_to_vector(self, grad_p: torch.Tensor) -> torch.Tensor:
        """d g / d p (metric, model frame) -> d g / d v[:3] (normalized)."""
        return grad_p * self.scale
