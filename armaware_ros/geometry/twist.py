"""Twists on wrist poses, and the conversion of a twist gradient to the 9-D pose vector.

Convention (used by every gradient in armaware_ros.constraints): a twist xi = (v, w) in R^6
perturbs a pose T = (R, p), both expressed in the arm base frame, as

    p <- p + v,    R <- exp([w]x) R

i.e. v is the velocity of the wrist origin and w the angular velocity, both in base
coordinates (the "mixed" convention of the geometric Jacobian: J dq = xi). A gradient
"as a twist" is the covector grad with g(T (+) xi) = g(T) + grad . xi + O(|xi|^2).
"""

from __future__ import annotations

import torch
from pytorch_kinematics import transforms as pkt

from armaware_ros.geometry.pose_vector import POSE_VECTOR_DIM


def skew(w: torch.Tensor) -> torch.Tensor:
    """(..., 3) -> (..., 3, 3) with skew(w) @ u = w x u."""
    z = torch.zeros_like(w[..., 0])
    return torch.stack(
        [
            torch.stack([z, -w[..., 2], w[..., 1]], dim=-1),
            torch.stack([w[..., 2], z, -w[..., 0]], dim=-1),
            torch.stack([-w[..., 1], w[..., 0], z], dim=-1),
        ],
        dim=-2,
    )


def vee(A: torch.Tensor) -> torch.Tensor:
    """Skew part of (..., 3, 3) -> (..., 3): vee(skew(w)) = w."""
    return 0.5 * torch.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0], A[..., 1, 0] - A[..., 0, 1]],
                             dim=-1)


def apply_twist(T: torch.Tensor, xi: torch.Tensor) -> torch.Tensor:
    """T (..., 4, 4) perturbed by xi (..., 6) in the convention above (exact exponential)."""
    out = T.clone()
    out[..., :3, :3] = pkt.quaternion_to_matrix(pkt.axis_angle_to_quaternion(xi[..., 3:])) @ T[..., :3, :3]
    out[..., :3, 3] = T[..., :3, 3] + xi[..., :3]
    return out


def pose_vector_twist_jacobian(v: torch.Tensor) -> torch.Tensor:
    """d xi / d v (..., 6, 9): the twist produced by an infinitesimal change of the pose vector.

    Translation maps one to one; for the 6-D rotation part, dR = d(rotation_6d_to_matrix)
    and w = vee(dR R^T). Computed with forward-mode derivatives of pytorch_kinematics'
    rotation_6d_to_matrix, so it matches pose_vector_to_matrix exactly.
    """
    if v.shape[-1] != POSE_VECTOR_DIM:
        raise ValueError(f"pose vector must have {POSE_VECTOR_DIM} entries, got shape {tuple(v.shape)}")
    flat = v.reshape(-1, POSE_VECTOR_DIM)
    r6 = flat[:, 3:]
    R = pkt.rotation_6d_to_matrix(r6)
    dR = torch.func.vmap(torch.func.jacfwd(pkt.rotation_6d_to_matrix))(r6)  # (N, 3, 3, 6)
    dR = dR.permute(0, 3, 1, 2)  # (N, 6, 3, 3)
    w = vee(dR @ R.transpose(-1, -2).unsqueeze(1))  # (N, 6, 3)
    J = torch.zeros(flat.shape[0], 6, POSE_VECTOR_DIM, dtype=v.dtype, device=v.device)
    J[:, :3, :3] = torch.eye(3, dtype=v.dtype, device=v.device)
    J[:, 3:, 3:] = w.transpose(-1, -2)
    return J.reshape(*v.shape[:-1], 6, POSE_VECTOR_DIM)


def twist_gradient_to_pose_vector(grad_twist: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Gradient w.r.t. the twist (..., 6) at pose vector v (..., 9) -> gradient w.r.t. v (..., 9).

    Chain rule: dg/dv = (d xi / d v)^T dg/d xi. The component along the 6-D part that does
    not change the rotation (scaling, in-plane shear) is zero, as it must be.
    """
    J = pose_vector_twist_jacobian(v)
    return (J.transpose(-1, -2) @ grad_twist.unsqueeze(-1)).squeeze(-1)
