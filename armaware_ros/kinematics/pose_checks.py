"""Input validation for batches of poses: fail loudly instead of returning NaNs."""

from __future__ import annotations

import torch

from armaware_ros.compiled import CompiledFunction

ORTHONORMAL_TOL = 1e-4


def _pose_defects(T: torch.Tensor):
    """Per pose: not finite, not a rotation, wrong last row; |R^T R - I|, det R; and whether any is bad."""
    not_finite = ~torch.isfinite(T).flatten(1).all(dim=1)
    R = T[:, :3, :3]
    eye = torch.eye(3, dtype=T.dtype, device=T.device)
    err = (R.transpose(-1, -2) @ R - eye).abs().flatten(1).amax(dim=1)
    det = (torch.linalg.cross(R[:, :, 0], R[:, :, 1]) * R[:, :, 2]).sum(-1)  # triple product of the columns
    not_rotation = (err > ORTHONORMAL_TOL) | (det < 0)
    bottom = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=T.dtype, device=T.device)
    bad_bottom = (T[:, 3, :] - bottom).abs().amax(dim=1) > 1e-9
    return not_finite, not_rotation, bad_bottom, err, det, (not_finite | not_rotation | bad_bottom).any()


_compiled_pose_defects = CompiledFunction(_pose_defects, "the pose checks")


def check_poses(T: torch.Tensor, what: str = "poses", compiled: bool = False) -> None:
    """T must be a non-empty (B, 4, 4) batch of finite rigid transforms. compiled: the tests run
    as one torch.compile'd function (1000 poses: 0.6 -> 0.34 ms in a one-off timing; compiles on first use)."""
    if not isinstance(T, torch.Tensor):
        raise ValueError(f"{what}: expected a torch.Tensor, got {type(T).__name__}")
    if T.dim() != 3 or T.shape[-2:] != (4, 4):
        raise ValueError(f"{what}: expected shape (B, 4, 4), got {tuple(T.shape)}")
    if T.shape[0] == 0:
        raise ValueError(f"{what}: empty batch (B = 0)")
    # Every test first, then one synchronizing `any`: this check runs on every IK call.
    not_finite, not_rotation, _, err, det, any_bad = (_compiled_pose_defects if compiled else _pose_defects)(T)
    if not bool(any_bad):
        return
    if not_finite.any():
        raise ValueError(f"{what}: {int(not_finite.sum())} pose(s) contain NaN or inf, first at index "
                         f"{int(not_finite.nonzero()[0])}")
    if not_rotation.any():
        i = int(not_rotation.nonzero()[0])
        raise ValueError(f"{what}: {int(not_rotation.sum())} rotation(s) are not orthonormal with det +1 "
                         f"(first at index {i}: |R^T R - I| = {float(err[i]):.2e}, det = {float(det[i]):.3f})")
    raise ValueError(f"{what}: last row of a homogeneous transform must be [0, 0, 0, 1]")


def check_joints(q: torch.Tensor, dof: int, what: str = "joint configuration") -> None:
    if q.shape[-1] != dof:
        raise ValueError(f"{what}: expected {dof} joint values in the last dimension, got {tuple(q.shape)}")
    if not torch.isfinite(q).all():
        raise ValueError(f"{what}: contains NaN or inf")
