"""Input validation for batches of poses: fail loudly instead of returning NaNs."""

from __future__ import annotations

import torch

ORTHONORMAL_TOL = 1e-4


def check_poses(T: torch.Tensor, what: str = "poses") -> None:
    """T must be a non-empty (B, 4, 4) batch of finite rigid transforms."""
    if not isinstance(T, torch.Tensor):
        raise ValueError(f"{what}: expected a torch.Tensor, got {type(T).__name__}")
    if T.dim() != 3 or T.shape[-2:] != (4, 4):
        raise ValueError(f"{what}: expected shape (B, 4, 4), got {tuple(T.shape)}")
    if T.shape[0] == 0:
        raise ValueError(f"{what}: empty batch (B = 0)")
    bad = ~torch.isfinite(T).flatten(1).all(dim=1)
    if bad.any():
        raise ValueError(f"{what}: {int(bad.sum())} pose(s) contain NaN or inf, first at index "
                         f"{int(bad.nonzero()[0])}")
    R = T[:, :3, :3]
    eye = torch.eye(3, dtype=T.dtype, device=T.device)
    err = (R.transpose(-1, -2) @ R - eye).abs().flatten(1).amax(dim=1)
    det = torch.linalg.det(R)
    bad = (err > ORTHONORMAL_TOL) | (det < 0)
    if bad.any():
        i = int(bad.nonzero()[0])
        raise ValueError(f"{what}: {int(bad.sum())} rotation(s) are not orthonormal with det +1 "
                         f"(first at index {i}: |R^T R - I| = {float(err[i]):.2e}, det = {float(det[i]):.3f})")
    bottom = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=T.dtype, device=T.device)
    if ((T[:, 3, :] - bottom).abs() > 1e-9).any():
        raise ValueError(f"{what}: last row of a homogeneous transform must be [0, 0, 0, 1]")


def check_joints(q: torch.Tensor, dof: int, what: str = "joint configuration") -> None:
    if q.shape[-1] != dof:
        raise ValueError(f"{what}: expected {dof} joint values in the last dimension, got {tuple(q.shape)}")
    if not torch.isfinite(q).all():
        raise ValueError(f"{what}: contains NaN or inf")
