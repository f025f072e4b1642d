"""Batched grasp sampling from a point cloud: the unguided DDIM sampler and its parts.

    sampler = GraspSampler()                       # shipped weights
    grasps = sampler.sample(cloud, cloud_to_model, num_grasps=1000, seed=0)
    grasps.wrist_poses  # (B, 4, 4) palm poses in the model frame (or the cloud's frame)
    grasps.joints       # (B, 16) hand joint angles (rad)
    grasps.scores       # (B,) evaluator success probabilities

Frames: `cloud` is (N, 3) in any frame; `cloud_to_model` (4x4) maps it into the model
frame, any frame with z up (against gravity), e.g. an arm's base frame or the dataset's
table frame. Horizontal position and yaw are free (translations are taken relative to the
cloud centroid and training augments yaw); only "z is up" matters.

The pieces are public so the arm-aware guided sampler can run its own loop:
`prepare` (validate, resample, encode once), `initial_noise`, `predict_noise` /
`denoise_step` (one DDIM step, returning x0_hat, abar_t, beta_t), and `finish` (joints,
the fit to the cloud, scores, conversion to 4x4 poses). `cond.normalizer` converts between
normalized vectors and model-frame poses (see normalization.py).

`finish` fits every grasp to the observed cloud (armaware_ros.model.cloud_fit: back the
hand off until clear, close the fingers to first contact) before scoring it;
`GraspSampler(fit_to_cloud=False)` returns the networks' output as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch

from armaware_ros.model.cloud_fit import CloudFitOptions, HandCloudFit
from armaware_ros.model.encoder import farthest_point_sample
from armaware_ros.model.grasp_model import GraspModel
from armaware_ros.model.normalization import PoseNormalizer
from armaware_ros.model.scheduler import DDIMStepOutput
from armaware_ros.model.weights import load_grasp_model

MIN_POINTS = 32
MIN_EXTENT_M = 1e-4  # a cloud whose points all lie within 0.1 mm carries no shape


class CloudError(ValueError):
    """The input cloud or its transform cannot be used; the message says why."""


@dataclass
class CloudConditioning:
    """One encoded cloud: everything the denoiser needs, computed once per cloud."""

    points: torch.Tensor  # (P, 3) resampled cloud in the model frame
    normalizer: PoseNormalizer
    feature: torch.Tensor  # (1, F)
    cloud_to_model: torch.Tensor  # (4, 4)


@dataclass
class GraspSamples:
    wrist_poses: torch.Tensor  # (B, 4, 4)
    joints: torch.Tensor  # (B, J) radians
    scores: torch.Tensor  # (B,) P(success) by the evaluator
    pose_vectors: torch.Tensor  # (B, 9) normalized diffusion vectors (model frame)
    frame: str  # "model" or "cloud"

    def ranked(self) -> GraspSamples:
        """The same grasps ordered by decreasing evaluator score."""
        order = torch.argsort(self.scores, descending=True)
        return GraspSamples(
            self.wrist_poses[order], self.joints[order], self.scores[order], self.pose_vectors[order], self.frame
        )


def _as_tensor(x, name: str, dtype=torch.float32) -> torch.Tensor:
    try:
        t = torch.as_tensor(np.asarray(x) if not isinstance(x, torch.Tensor) else x, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise CloudError(f"{name} is not numeric: {exc}") from exc
    return t


def validate_cloud(cloud, min_points: int = MIN_POINTS) -> torch.Tensor:
    """(N, 3) float tensor or a CloudError naming the problem."""
    pts = _as_tensor(cloud, "cloud")
    if pts.dim() != 2 or pts.shape[-1] != 3:
        raise CloudError(f"cloud must have shape (N, 3), got {tuple(pts.shape)}")
    if pts.shape[0] < min_points:
        raise CloudError(f"cloud has {pts.shape[0]} points; the grasp model needs at least {min_points}")
    bad = ~torch.isfinite(pts).all(dim=1)
    if bad.any():
        raise CloudError(f"cloud has {int(bad.sum())} points with NaN or infinite coordinates")
    extent = float((pts.max(0).values - pts.min(0).values).max())
    if extent < MIN_EXTENT_M:
        raise CloudError(
            f"cloud is degenerate: all {pts.shape[0]} points are (nearly) identical (extent {extent:.2e} m)"
        )
    return pts


def validate_transform(T) -> torch.Tensor:
    if T is None:
        return torch.eye(4)
    M = _as_tensor(T, "cloud_to_model")
    if M.shape != (4, 4):
        raise CloudError(f"cloud_to_model must be 4x4, got {tuple(M.shape)}")
    if not torch.isfinite(M).all():
        raise CloudError("cloud_to_model holds NaN or infinite values")
    R = M[:3, :3].double()
    if (R.T @ R - torch.eye(3, dtype=R.dtype)).abs().max() > 1e-4 or torch.det(R) < 0:
        raise CloudError("cloud_to_model's rotation block is not a proper rotation")
    if (M[3] - torch.tensor([0.0, 0.0, 0.0, 1.0])).abs().max() > 1e-6:
        raise CloudError("cloud_to_model's last row must be [0, 0, 0, 1]")
    return M


def resample_cloud(points: torch.Tensor, count: int) -> torch.Tensor:
    """Exactly `count` points: farthest-point subset, or cyclic repetition if fewer."""
    n = points.shape[0]
    if n == count:
        return points
    if n > count:
        return points[farthest_point_sample(points.unsqueeze(0), count)[0]]
    return points[torch.arange(count) % n]


class GraspSampler:
    """Unguided DDIM sampling of grasps from the arm-agnostic model."""

    def __init__(self, model: GraspModel | None = None, num_inference_steps: int | None = None,
                 fit_to_cloud: bool | CloudFitOptions = True):
        self.model = (model if model is not None else load_grasp_model()).eval()
        self.scheduler = self.model.make_scheduler(num_inference_steps)
        self.cloud_fit: HandCloudFit | None = None
        if fit_to_cloud is not False:
            options = fit_to_cloud if isinstance(fit_to_cloud, CloudFitOptions) else None
            self.cloud_fit = HandCloudFit(self.model.config.hand, options)

    @property
    def timesteps(self) -> list[int]:
        return [int(t) for t in self.scheduler.timesteps]

    @torch.no_grad()
    def prepare(self, cloud, cloud_to_model=None) -> CloudConditioning:
        pts = validate_cloud(cloud)
        M = validate_transform(cloud_to_model)
        pts = pts @ M[:3, :3].T + M[:3, 3]
        pts = resample_cloud(pts, self.model.config.input_points)
        normalizer = PoseNormalizer.from_cloud(pts, self.model.config.translation_scale)
        feature = self.model.encoder(normalizer.normalize_points(pts).unsqueeze(0))
        return CloudConditioning(pts, normalizer, feature, M)

    def initial_noise(self, num_grasps: int, seed: int | torch.Generator = 0) -> torch.Tensor:
        gen = seed if isinstance(seed, torch.Generator) else torch.Generator().manual_seed(int(seed))
        return torch.randn(num_grasps, 9, generator=gen)

    @torch.no_grad()
    def predict_noise(self, cond: CloudConditioning, x_t: torch.Tensor, timestep: int) -> torch.Tensor:
        return self.model.denoiser(x_t, timestep, cond.feature)

    def denoise_step(self, cond: CloudConditioning, x_t: torch.Tensor, timestep: int) -> DDIMStepOutput:
        """One DDIM step; the output carries x_{t-1}, x0_hat, abar_t, abar_prev and beta_t."""
        return self.scheduler.step(self.predict_noise(cond, x_t, timestep), timestep, x_t)

    @torch.no_grad()
    def finish(
        self, cond: CloudConditioning, x0: torch.Tensor, frame: Literal["model", "cloud"] = "model"
    ) -> GraspSamples:
        """Joints, the fit to the cloud, scores and 4x4 poses for clean normalized vectors (B, 9)."""
        joints = self.model.joint_regressor.predict(x0, cond.feature)
        poses = cond.normalizer.to_matrix(x0)
        if self.cloud_fit is not None:
            fitted = self.cloud_fit.fit(poses, joints, cond.points)
            poses, joints = fitted.wrist_poses, fitted.joints
            x0 = cond.normalizer.to_vector(poses)
        scores = self.model.evaluator.probability(x0, joints, cond.feature)
        if frame == "cloud":
            poses = torch.linalg.inv(cond.cloud_to_model) @ poses
        elif frame != "model":
            raise ValueError(f"frame must be 'model' or 'cloud', got {frame!r}")
        return GraspSamples(poses, joints, scores, x0.clone(), frame)

    def sample(
        self,
        cloud,
        cloud_to_model=None,
        num_grasps: int = 100,
        seed: int = 0,
        frame: Literal["model", "cloud"] = "model",
    ) -> GraspSamples:
        """B = num_grasps grasps for one cloud; the same seed gives the same grasps."""
        if num_grasps < 1:
            raise ValueError(f"num_grasps must be positive, got {num_grasps}")
        cond = self.prepare(cloud, cloud_to_model)
        x = self.initial_noise(num_grasps, seed)
        for t in self.timesteps:
            x = self.denoise_step(cond, x, t).prev_sample
        return self.finish(cond, x, frame)
