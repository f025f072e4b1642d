"""DDIM noise schedule and step rule, a small object separate from the network.

Training uses the standard DDPM forward process with T_train steps and a linear beta
schedule (Ho et al. 2020): x_t = sqrt(abar_t) x_0 + sqrt(1 - abar_t) eps. Sampling uses
deterministic DDIM (Song et al. 2021, eta = 0 by default) on T_N "trailing" timesteps
(T_train - 1, ..., T_train / T_N - 1), so the first step starts from pure noise:

    x0_hat   = (x_t - sqrt(1 - abar_t) eps_theta) / sqrt(abar_t)
    x_{prev} = sqrt(abar_prev) x0_hat + sqrt(1 - abar_prev - sigma^2) eps_theta + sigma z

Every step returns the quantities the arm-aware guided sampler needs (paper, Algorithm 1):
x0_hat, abar_t, abar_prev and beta_t. With skipped timesteps, beta_t is the variance of the
whole jump t -> prev, beta_t = 1 - abar_t / abar_prev, which is what the Langevin reading
x_prev ~ x_t + beta_t / 2 * grad log p(x_t) refers to.

Why not diffusers' DDIMScheduler: it would add a large dependency (and its hub client) to
a pinned environment for ~80 lines, and it does not return abar_t / beta_t of the jump or
accept a tensor of per-candidate noise generated from our own seeded generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class DDIMStepOutput:
    """One denoising step. Tensors have the batch shape of the sample; scalars are floats."""

    prev_sample: torch.Tensor  # x_{t_prev}
    pred_original_sample: torch.Tensor  # x0_hat
    pred_noise: torch.Tensor  # eps_theta(x_t, O, t)
    timestep: int
    prev_timestep: int  # -1 after the last step
    alpha_bar_t: float
    alpha_bar_prev: float
    beta_t: float  # 1 - abar_t / abar_prev: the variance of this (possibly skipped) jump


class DDIMScheduler:
    """Linear-beta DDPM schedule for training, DDIM step rule for sampling."""

    def __init__(
        self,
        num_train_timesteps: int = 1000,
        beta_start: float = 1e-4,
        beta_end: float = 0.02,
        num_inference_steps: int = 10,
        eta: float = 0.0,
        clip_sample: list[float] | None = None,
    ):
        if num_train_timesteps < 2:
            raise ValueError("num_train_timesteps must be at least 2")
        if not 0.0 < beta_start < beta_end < 1.0:
            raise ValueError(f"need 0 < beta_start < beta_end < 1, got {beta_start}, {beta_end}")
        self.num_train_timesteps = num_train_timesteps
        self.beta_start = beta_start
        self.beta_end = beta_end
        self.eta = eta
        # optional per-dimension bound |x0_hat| <= clip_sample (diffusers' clip_sample, per dim)
        self.clip_sample = None if clip_sample is None else torch.as_tensor(clip_sample, dtype=torch.float32)
        betas = torch.linspace(beta_start, beta_end, num_train_timesteps, dtype=torch.float64)
        self.betas = betas
        self.alphas_cumprod = torch.cumprod(1.0 - betas, dim=0)
        self.set_timesteps(num_inference_steps)

    def config(self) -> dict:
        return {
            "num_train_timesteps": self.num_train_timesteps,
            "beta_start": self.beta_start,
            "beta_end": self.beta_end,
            "num_inference_steps": self.num_inference_steps,
            "eta": self.eta,
            "clip_sample": None if self.clip_sample is None else self.clip_sample.tolist(),
        }

    # ---- training -------------------------------------------------------------------
    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        """Forward process q(x_t | x_0) for integer timesteps of shape (B,)."""
        abar = self.alphas_cumprod.to(x0.device)[timesteps].to(x0.dtype)
        abar = abar.view(-1, *([1] * (x0.dim() - 1)))
        return abar.sqrt() * x0 + (1.0 - abar).sqrt() * noise

    def sample_timesteps(self, batch: int, generator: torch.Generator | None = None) -> torch.Tensor:
        return torch.randint(0, self.num_train_timesteps, (batch,), generator=generator)

    # ---- sampling -------------------------------------------------------------------
    def set_timesteps(self, num_inference_steps: int) -> None:
        """Trailing spacing: [T-1, T-1-T/N, ..., T/N-1]."""
        if not 1 <= num_inference_steps <= self.num_train_timesteps:
            raise ValueError(
                f"num_inference_steps must be in [1, {self.num_train_timesteps}], got {num_inference_steps}"
            )
        self.num_inference_steps = num_inference_steps
        ratio = self.num_train_timesteps / num_inference_steps
        steps = torch.arange(self.num_train_timesteps, 0, -ratio).round().long() - 1
        self.timesteps = steps.clamp(min=0)

    def alpha_bar(self, timestep: int) -> float:
        """abar_t; abar_{-1} = 1 (the clean sample)."""
        return 1.0 if timestep < 0 else float(self.alphas_cumprod[timestep])

    def previous_timestep(self, timestep: int) -> int:
        idx = (self.timesteps == timestep).nonzero()
        if idx.numel() == 0:
            raise ValueError(f"timestep {timestep} is not in the inference schedule {self.timesteps.tolist()}")
        i = int(idx[0, 0])
        return int(self.timesteps[i + 1]) if i + 1 < len(self.timesteps) else -1

    def predict_original(self, sample: torch.Tensor, noise: torch.Tensor, timestep: int) -> torch.Tensor:
        abar = self.alpha_bar(timestep)
        return (sample - (1.0 - abar) ** 0.5 * noise) / abar**0.5

    def step(
        self,
        model_output: torch.Tensor,
        timestep: int,
        sample: torch.Tensor,
        generator: torch.Generator | None = None,
    ) -> DDIMStepOutput:
        """DDIM update from `timestep` to the next inference timestep.

        model_output is the predicted noise eps_theta(x_t, O, t). With clip_sample set, x0_hat
        is clamped per dimension and the noise recomputed from it (pred_noise is that noise).
        With eta > 0 the step is stochastic and draws its noise from `generator`.
        """
        prev_t = self.previous_timestep(timestep)
        abar_t = self.alpha_bar(timestep)
        abar_prev = self.alpha_bar(prev_t)
        beta_t = 1.0 - abar_t / abar_prev
        x0_hat = self.predict_original(sample, model_output, timestep)
        if self.clip_sample is not None:
            # keep x0_hat inside the data's range and use the noise consistent with it
            bound = self.clip_sample.to(sample.dtype)
            x0_hat = torch.maximum(torch.minimum(x0_hat, bound), -bound)
            model_output = (sample - abar_t**0.5 * x0_hat) / (1.0 - abar_t) ** 0.5
        sigma = self.eta * ((1.0 - abar_prev) / (1.0 - abar_t) * beta_t) ** 0.5 if self.eta > 0 else 0.0
        direction = max(1.0 - abar_prev - sigma**2, 0.0) ** 0.5 * model_output
        prev = abar_prev**0.5 * x0_hat + direction
        if sigma > 0:
            z = torch.randn(sample.shape, generator=generator, dtype=sample.dtype, device=sample.device)
            prev = prev + sigma * z
        return DDIMStepOutput(
            prev_sample=prev,
            pred_original_sample=x0_hat,
            pred_noise=model_output,
            timestep=int(timestep),
            prev_timestep=prev_t,
            alpha_bar_t=abar_t,
            alpha_bar_prev=abar_prev,
            beta_t=beta_t,
        )
