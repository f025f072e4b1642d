"""The noise predictor eps_theta(x_t, O, t) for normalized 9-D wrist-pose vectors.

A residual MLP over the pose vector, conditioned on the cloud feature and the timestep by
FiLM (per-block scale and shift). The conditioning depends only on (feature, t), never on
the candidate, so when one cloud is denoised with many candidates it is computed once per
step for a single row and broadcast: the per-candidate cost is the pose MLP alone.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from armaware_ros.geometry.pose_vector import POSE_VECTOR_DIM


def timestep_embedding(timesteps: torch.Tensor, dim: int, max_period: float = 10000.0) -> torch.Tensor:
    """Sinusoidal embedding (..., dim) of integer timesteps (...)."""
    half = dim // 2
    freqs = torch.exp(-math.log(max_period) * torch.arange(half, dtype=torch.float32) / half)
    args = timesteps.float().unsqueeze(-1) * freqs.to(timesteps.device)
    return torch.cat([torch.cos(args), torch.sin(args)], dim=-1)


class FiLMBlock(nn.Module):
    def __init__(self, hidden: int):
        super().__init__()
        self.norm = nn.LayerNorm(hidden, elementwise_affine=False)
        self.fc1 = nn.Linear(hidden, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.act = nn.SiLU()

    def forward(self, h: torch.Tensor, scale: torch.Tensor, shift: torch.Tensor) -> torch.Tensor:
        y = self.norm(h) * (1.0 + scale) + shift
        return h + self.fc2(self.act(self.fc1(self.act(y))))


class NoisePredictor(nn.Module):
    """eps_theta: (x_t (B, 9), t, feature (B or 1, F)) -> predicted noise (B, 9)."""

    def __init__(self, feature_dim: int = 256, hidden: int = 256, blocks: int = 3, time_dim: int = 64):
        super().__init__()
        self.hidden = hidden
        self.time_dim = time_dim
        self.cond = nn.Sequential(
            nn.Linear(feature_dim + time_dim, hidden), nn.SiLU(), nn.Linear(hidden, 2 * hidden * blocks)
        )
        self.inp = nn.Linear(POSE_VECTOR_DIM, hidden)
        self.blocks = nn.ModuleList(FiLMBlock(hidden) for _ in range(blocks))
        self.out_norm = nn.LayerNorm(hidden)
        self.out = nn.Linear(hidden, POSE_VECTOR_DIM)

    def conditioning(self, feature: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        """FiLM parameters (B or 1, 2 * hidden * blocks) for features (B or 1, F) and t."""
        t = torch.as_tensor(timesteps, device=feature.device).reshape(-1)
        temb = timestep_embedding(t, self.time_dim)
        if temb.shape[0] != feature.shape[0]:
            temb = temb.expand(feature.shape[0], -1)
        return self.cond(torch.cat([feature, temb], dim=-1))

    def forward(self, x_t: torch.Tensor, timesteps: torch.Tensor | int, feature: torch.Tensor) -> torch.Tensor:
        return self.pose_mlp(x_t, self.conditioning(feature, torch.as_tensor(timesteps)))

    def pose_mlp(self, x_t: torch.Tensor, film: torch.Tensor) -> torch.Tensor:
        """The per-candidate part: x_t (B, 9) and FiLM parameters (B or 1, ...) -> noise (B, 9)."""
        h = self.inp(x_t)
        chunks = film.chunk(2 * len(self.blocks), dim=-1)
        for i, block in enumerate(self.blocks):
            h = block(h, chunks[2 * i], chunks[2 * i + 1])
        return self.out(nn.functional.silu(self.out_norm(h)))

