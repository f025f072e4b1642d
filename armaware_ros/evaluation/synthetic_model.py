"""A small grasp model trained in seconds on a synthetic approach distribution.

For the test suite and for smoke runs of the benchmark before the trained weights of
armaware_ros.model exist: a real GraspModel (same classes, same sampler) whose diffusion
part is fitted, by the same epsilon-prediction loss as the real training, to wrist poses
that face a small object from every direction of the upper hemisphere and the sides (palm
centre 6-9 cm from the cloud centroid, palm normal towards it, random roll), hand joints
at the open pose. It knows nothing about grasp quality: numbers measured with it are never
reported as benchmark results.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import torch

from armaware_ros.geometry.pose_vector import matrix_to_pose_vector
from armaware_ros.model.grasp_model import GraspModel, GraspModelConfig
from armaware_ros.sim.hand_model import load_hand_config

SMALL_CONFIG = dict(input_points=256, feature_dim=64, sa1=(64, 16, [32, 32]), sa2=(16, 16, [64, 64]),
                    global_mlp=[64], denoiser_hidden=128, denoiser_blocks=2, time_dim=32,
                    regressor_hidden=[64], evaluator_hidden=[64])


def box_cloud(centre, size=(0.06, 0.06, 0.1), points: int = 512, seed: int = 0) -> np.ndarray:
    """Points on the surface of a box standing on z = centre_z - size_z / 2 (no bottom face)."""
    rng = np.random.default_rng(seed)
    half = np.asarray(size) / 2
    pts = rng.uniform(-half, half, (points * 2, 3))
    axis = rng.integers(0, 3, points * 2)
    side = rng.choice([-1.0, 1.0], points * 2)
    pts[np.arange(points * 2), axis] = side * half[axis]
    keep = ~((axis == 2) & (side < 0))
    return pts[keep][:points] + np.asarray(centre, dtype=np.float64)


def synthetic_poses(n: int, gen: torch.Generator, hand: str = "allegro_right") -> torch.Tensor:
    """(n, 4, 4) palm poses around an object at the origin, in the object's frame (z up)."""
    palm = torch.tensor(load_hand_config(hand).palm_center, dtype=torch.float64)
    azim = 2 * math.pi * torch.rand(n, generator=gen, dtype=torch.float64)
    elev = torch.deg2rad(-10 + 100 * torch.rand(n, generator=gen, dtype=torch.float64)).clamp(max=math.pi / 2 - 1e-3)
    u = torch.stack([elev.cos() * azim.cos(), elev.cos() * azim.sin(), elev.sin()], -1)  # object -> hand
    x_axis = -u  # palm normal
    helper = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64).expand(n, 3)
    z0 = torch.linalg.cross(x_axis, helper)
    z0 = z0 / z0.norm(dim=-1, keepdim=True)
    y0 = torch.linalg.cross(z0, x_axis)
    roll = 2 * math.pi * torch.rand(n, generator=gen, dtype=torch.float64)
    z_axis = roll.cos()[:, None] * z0 + roll.sin()[:, None] * y0
    y_axis = torch.linalg.cross(z_axis, x_axis)
    R = torch.stack([x_axis, y_axis, z_axis], dim=-1)
    r = 0.06 + 0.03 * torch.rand(n, 1, generator=gen, dtype=torch.float64)
    T = torch.zeros(n, 4, 4, dtype=torch.float64)
    T[:, :3, :3] = R
    T[:, :3, 3] = u * r - (R @ palm)
    T[:, 3, 3] = 1.0
    return T


@lru_cache(maxsize=2)
def synthetic_grasp_model(seed: int = 0, steps: int = 400) -> GraspModel:
    """Train (a few seconds on one core) and return the synthetic model in eval mode."""
    torch.manual_seed(seed)
    model = GraspModel(GraspModelConfig(**SMALL_CONFIG))
    gen = torch.Generator().manual_seed(seed)
    scheduler = model.make_scheduler()
    cloud = torch.as_tensor(box_cloud((0, 0, 0.05), points=model.config.input_points, seed=seed), dtype=torch.float32)
    centroid = cloud.mean(0)
    s = model.config.translation_scale
    open_pose = torch.tensor(load_hand_config("allegro_right").open_pose, dtype=torch.float32)
    model.fit_joint_statistics(open_pose.expand(8, -1) + 0.01 * torch.randn(8, open_pose.numel(), generator=gen))
    with torch.no_grad():
        feature = model.encoder(((cloud - centroid) / s).unsqueeze(0))
    opt = torch.optim.Adam(model.denoiser.parameters(), lr=2e-3)
    batch = 512
    for _ in range(steps):
        T = synthetic_poses(batch, gen).float()
        T[:, :3, 3] += torch.tensor([0.0, 0.0, 0.05]) - centroid
        x0 = matrix_to_pose_vector(T)
        x0 = torch.cat([x0[:, :3] / s, x0[:, 3:]], dim=-1)
        noise = torch.randn(x0.shape, generator=gen)
        t = scheduler.sample_timesteps(batch, gen)
        eps = model.denoiser(scheduler.add_noise(x0, noise, t), t, feature.expand(batch, -1))
        loss = torch.nn.functional.mse_loss(eps, noise)
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.metadata = {"synthetic": True, "final_loss": float(loss.detach())}
    return model.eval()
