"""The Euclidean pose vector the diffusion model works in, and conversions to SE(3).

A wrist pose is a homogeneous transform T (..., 4, 4). The model's vector is 9-D:
    v = [p (3), r6 (6)]
with p the translation and r6 the continuous 6-D rotation representation of Zhou et al.
(pytorch_kinematics.transforms.matrix_to_rotation_6d: the first two rows of R).
Normalization (translation relative to the cloud centroid, scaled) is the model's
business and lives in armaware_ros.model; this module is metric and frame-free.

Quaternions here are (x, y, z, w), the ROS message order; pytorch_kinematics uses
(w, x, y, z) internally, so conversions go through the helpers below.
"""

from __future__ import annotations

import torch
from pytorch_kinematics import transforms as pkt

POSE_VECTOR_DIM = 9


def matrix_to_pose_vector(T: torch.Tensor) -> torch.Tensor:
    """(..., 4, 4) -> (..., 9)."""
    return torch.cat([T[..., :3, 3], pkt.matrix_to_rotation_6d(T[..., :3, :3])], dim=-1)


def pose_vector_to_matrix(v: torch.Tensor) -> torch.Tensor:
    """(..., 9) -> (..., 4, 4); the 6-D part is Gram-Schmidt orthonormalized."""
    if v.shape[-1] != POSE_VECTOR_DIM:
        raise ValueError(f"pose vector must have {POSE_VECTOR_DIM} entries, got shape {tuple(v.shape)}")
    R = pkt.rotation_6d_to_matrix(v[..., 3:])
    T = torch.zeros(*v.shape[:-1], 4, 4, dtype=v.dtype, device=v.device)
    T[..., :3, :3] = R
    T[..., :3, 3] = v[..., :3]
    T[..., 3, 3] = 1.0
    return T


def quat_xyzw_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """(..., 4) unit quaternions in ROS order (x, y, z, w) -> (..., 3, 3)."""
    return pkt.quaternion_to_matrix(q[..., [3, 0, 1, 2]])


def matrix_to_quat_xyzw(R: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 4) quaternions (x, y, z, w) with w >= 0."""
    q_wxyz = pkt.standardize_quaternion(pkt.matrix_to_quaternion(R))
    return q_wxyz[..., [1, 2, 3, 0]]


def pose7_to_matrix(pose: torch.Tensor) -> torch.Tensor:
    """(..., 7) [x, y, z, qx, qy, qz, qw] -> (..., 4, 4)."""
    T = torch.zeros(*pose.shape[:-1], 4, 4, dtype=pose.dtype, device=pose.device)
    T[..., :3, :3] = quat_xyzw_to_matrix(pose[..., 3:7])
    T[..., :3, 3] = pose[..., :3]
    T[..., 3, 3] = 1.0
    return T


def matrix_to_pose7(T: torch.Tensor) -> torch.Tensor:
    """(..., 4, 4) -> (..., 7) [x, y, z, qx, qy, qz, qw]."""
    return torch.cat([T[..., :3, 3], matrix_to_quat_xyzw(T[..., :3, :3])], dim=-1)
