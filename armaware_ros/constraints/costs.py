"""The three constraint costs and their partial derivatives (paper Sec. III-C).

f_reach = 1/2 |p_fk - p_x|^2 + w_rot (1 - cos theta), theta the angle of R_fk R_x^T.
    (1 - cos theta) ~ theta^2 / 2 for small errors; its derivative under the twist
    convention of armaware_ros.geometry.twist is exactly e_rot = vee(R_fk R_x^T), so
    with e = [p_fk - p_x, e_rot] and W = diag(1, 1, 1, w, w, w):
    df/dxi_x = -W e and df/dq = J^T W e, the paper's (x - FK(q)) and J^T (FK(q) - x).
f_colli = softplus(kappa d) / kappa - d with d the smallest sphere clearance;
    df/dd = sigmoid(kappa d) - 1.
f_joint = 1/2 |q - q_cur|^2.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from armaware_ros.geometry.twist import vee


def reach_error(R_fk: torch.Tensor, p_fk: torch.Tensor, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Error e (..., 6) = [p_fk - p_x, vee(R_fk R_x^T)] and 1 - cos(theta) (...)."""
    M = R_fk @ x[..., :3, :3].transpose(-1, -2)
    trace = M.diagonal(dim1=-2, dim2=-1).sum(-1)
    return torch.cat([p_fk - x[..., :3, 3], vee(M)], dim=-1), 0.5 * (3.0 - trace)


def reach_cost(e: torch.Tensor, one_minus_cos: torch.Tensor, w_rot: float) -> torch.Tensor:
    return 0.5 * (e[..., :3] ** 2).sum(-1) + w_rot * one_minus_cos


def collision_cost(d: torch.Tensor, kappa: float) -> torch.Tensor:
    return F.softplus(kappa * d) / kappa - d


def collision_cost_slope(d: torch.Tensor, kappa: float) -> torch.Tensor:
    return torch.sigmoid(kappa * d) - 1.0


def joint_cost(q: torch.Tensor, q_cur: torch.Tensor) -> torch.Tensor:
    return 0.5 * ((q - q_cur) ** 2).sum(-1)
