"""Evaluator guidance: the grasp evaluator's gradient as a guidance term.

The paper's conclusion names "evaluator-based gradient guidance" as the way to keep guided grasps
in the regions of high grasp quality. Here the term is -log P(success) of the model's own
evaluator (armaware_ros.model.evaluator), added with a weight to g(x) in the pose step: its
gradient comes in the twist form of arm_value.py's gradients (world-frame translation and
rotation at the wrist origin), so that the pose step treats both alike. The hand joints are held
while the pose moves (the regressor's joints during denoising, the fitted ones after the fit).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from armaware_ros.geometry.twist import skew
from armaware_ros.model.normalization import PoseNormalizer


def evaluator_twist_gradient(evaluator, v: torch.Tensor, joints: torch.Tensor, feature: torch.Tensor,
                             normalizer: PoseNormalizer) -> torch.Tensor:
    """d(-log sigmoid(E))/d xi (B, 6, float64) at the poses of normalized vectors v (B, 9) with hand
    joints (B, n): xi = (v, w) moves a pose to p + v, (I + [w]x) R, the first order of
    pose_gradient.apply_twist about the wrist origin, which has the same gradient at xi = 0."""
    with torch.inference_mode(False), torch.enable_grad():
        T = normalizer.to_matrix(v.detach().clone()).double()
        xi = torch.zeros(T.shape[0], 6, dtype=torch.float64, requires_grad=True)
        moved = T.clone()
        moved[:, :3, :3] = T[:, :3, :3] + skew(xi[:, 3:]) @ T[:, :3, :3]
        moved[:, :3, 3] = T[:, :3, 3] + xi[:, :3]
        weights = next(evaluator.parameters())
        vec = normalizer.to_vector(moved).to(weights.dtype)
        logit = evaluator(vec, joints.detach().clone().to(weights.dtype), feature.detach().clone())
        (grad,) = torch.autograd.grad(-F.logsigmoid(logit).sum(), xi)
    return torch.where(torch.isfinite(grad), grad, torch.zeros_like(grad)).detach()
