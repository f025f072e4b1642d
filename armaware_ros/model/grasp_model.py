"""The arm-agnostic grasp model p_theta(x | O): the four networks plus the DDIM schedule.

`GraspModelConfig` holds every architecture and schedule hyperparameter, so a weights file
(config + state dict, see `weights.py`) rebuilds exactly the model that was trained.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from armaware_ros.model.denoiser import NoisePredictor
from armaware_ros.model.encoder import PointCloudEncoder
from armaware_ros.model.evaluator import GraspEvaluator
from armaware_ros.model.joint_regressor import JointRegressor
from armaware_ros.model.normalization import DEFAULT_TRANSLATION_SCALE
from armaware_ros.model.scheduler import DDIMScheduler


@dataclass
class GraspModelConfig:
    hand: str = "allegro_right"
    num_joints: int = 16
    joint_names: list[str] = field(default_factory=list)
    translation_scale: float = DEFAULT_TRANSLATION_SCALE
    input_points: int = 512
    feature_dim: int = 256
    sa1: tuple[int, int, list[int]] = (128, 16, [32, 64])
    sa2: tuple[int, int, list[int]] = (32, 16, [64, 128])
    global_mlp: list[int] = field(default_factory=lambda: [256])
    denoiser_hidden: int = 256
    denoiser_blocks: int = 2
    time_dim: int = 64
    regressor_hidden: list[int] = field(default_factory=lambda: [256, 256])
    evaluator_hidden: list[int] = field(default_factory=lambda: [512, 256])
    num_train_timesteps: int = 1000
    beta_start: float = 1e-4
    beta_end: float = 0.02
    num_inference_steps: int = 10
    # bound on |x0_hat| per dimension while sampling: 0.3 m from the centroid, rot6d in [-1, 1]
    sample_clip: list[float] | None = field(default_factory=lambda: [3.0, 3.0, 3.0] + [1.0] * 6)

    @classmethod
    def from_dict(cls, d: dict) -> GraspModelConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown grasp-model config keys: {sorted(unknown)}")
        return cls(**d)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["sa1"] = [d["sa1"][0], d["sa1"][1], list(d["sa1"][2])]
        d["sa2"] = [d["sa2"][0], d["sa2"][1], list(d["sa2"][2])]
        return d


class GraspModel(nn.Module):
    def __init__(self, config: GraspModelConfig | None = None):
        super().__init__()
        self.config = config or GraspModelConfig()
        c = self.config
        self.encoder = PointCloudEncoder(c.input_points, c.feature_dim, tuple(c.sa1), tuple(c.sa2), c.global_mlp)
        self.denoiser = NoisePredictor(c.feature_dim, c.denoiser_hidden, c.denoiser_blocks, c.time_dim)
        self.joint_regressor = JointRegressor(c.feature_dim, c.num_joints, tuple(c.regressor_hidden))
        self.evaluator = GraspEvaluator(c.feature_dim, c.num_joints, tuple(c.evaluator_hidden))

    def make_scheduler(self, num_inference_steps: int | None = None) -> DDIMScheduler:
        c = self.config
        return DDIMScheduler(
            c.num_train_timesteps, c.beta_start, c.beta_end, num_inference_steps or c.num_inference_steps,
            clip_sample=c.sample_clip,
        )

    def fit_joint_statistics(self, joints: torch.Tensor) -> None:
        """Set the joint standardization of both heads from (N, J) training targets."""
        self.joint_regressor.stats.fit(joints)
        self.evaluator.stats.load_state_dict(self.joint_regressor.stats.state_dict())
