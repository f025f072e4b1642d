"""Baselines on the same backbone, gradients and evaluation protocol as the guided sampler.

- RS, rejection sampling: plain DDIM from p_theta (denoising.denoise with guided=False);
  infeasible candidates are rejected by the common evaluation.
- PD, projected denoising (after Ko et al. 2025): each candidate carries a joint
  configuration q. At every step the model's x0_hat is projected onto the linearized
  feasible region by optimization-based differential IK started from q,
      min_dq |W (J dq - e(x0_hat, q))|^2 + lambda_q^2 |dq|^2 [+ lambda_s |q + dq - q_cur|^2]
      s.t. d + n^T J_p dq >= margin        (closest robot sphere, linearized; active when d < margin)
           lower <= q + dq <= upper        (by clamping)
  solved in closed form (one active linear constraint), `pd_iterations` times per step;
  the projected pose FK(q) replaces x0_hat in the DDIM update,
      x_{t-1} = sqrt(abar_prev) v(FK(q)) + sqrt(1 - abar_prev) eps_theta.
  q starts from `pd_joint_samples` uniform joint samples per candidate; after the first
  projection the sample with the lowest constraint loss is kept (no IK set is used).
- PSR, post-sampling refinement (DexDiffuser-style): plain DDIM, then `psr_iterations`
  steps x0 <- x0 - psr_step * clip(grad g(x0)) with the same closed-form gradient and IK
  selection as the guided sampler, lambda_c fixed at lambda_c_init.
"""

from __future__ import annotations

import math

import torch

from armaware_ros.guidance.arm_value import rotation_log
from armaware_ros.guidance.context import History, SamplingContext
from armaware_ros.guidance.denoising import denoise, guidance_enabled

PD_MARGIN_M = 0.01  # clearance the linearized collision constraint asks for


def refine_after_sampling(ctx: SamplingContext, x_T: torch.Tensor, record: bool) -> tuple[torch.Tensor, dict]:
    o = ctx.options
    x0, _ = denoise(ctx, x_T, guided=False, record=False)
    lam = torch.full((x0.shape[0],), o.lambda_c_init, dtype=torch.float64)
    history = History()
    if not guidance_enabled(o):
        return x0, {}
    for i in range(o.psr_iterations):
        value = ctx.evaluate(x0, lam, gradient=True)
        grad = ctx.vector_gradient(value.grad_twist, x0)
        x0 = x0 - o.psr_step * grad.to(x0.dtype)
        if record:
            history.add(-1 - i, value, lam, grad)
    return x0, history.arrays() if record else {}


class _Projector:
    """Differential-IK projection of wrist poses for joint configurations q (M, n)."""

    def __init__(self, ctx: SamplingContext):
        self.ctx = ctx
        self.c = ctx.constraints
        self.arm = self.c.arm
        self.o = ctx.options

    def losses(self, q: torch.Tensor, target: torch.Tensor, hand_joints) -> torch.Tensor:
        """f_c-like loss of q against target poses: alpha f_reach + (1 - alpha) f_colli."""
        fk = self.arm.fk(q)
        wf = self.arm.wrist_frame
        e_p = target[:, :3, 3] - fk.p[:, wf]
        e_r = rotation_log(target[:, :3, :3] @ fk.R[:, wf].transpose(-1, -2))
        f_reach = 0.5 * ((e_p**2).sum(-1) + self.o.rotation_weight**2 * (e_r**2).sum(-1))
        centres, radii, _ = self.c.robot_spheres(fk, hand_joints)
        d = (self.c.sphere_distance(centres) - radii).min(-1).values
        f_colli = torch.nn.functional.softplus(-self.o.kappa * d) / self.o.kappa
        return self.o.alpha * f_reach + (1 - self.o.alpha) * f_colli

    def step(self, q: torch.Tensor, target: torch.Tensor, hand_joints, q_cur) -> torch.Tensor:
        arm, o = self.arm, self.o
        M, n = q.shape
        fk = arm.fk(q)
        wf = arm.wrist_frame
        J = arm.tree.point_jacobian(fk, wf, fk.p[:, wf])  # (M, 6, n)
        e = torch.cat([target[:, :3, 3] - fk.p[:, wf],
                       rotation_log(target[:, :3, :3] @ fk.R[:, wf].transpose(-1, -2))], dim=-1)
        w = torch.tensor([1.0, 1.0, 1.0] + [o.rotation_weight] * 3, dtype=q.dtype)
        W2 = (w * w)
        H = J.transpose(-1, -2) @ (W2[:, None] * J) + o.lambda_q**2 * torch.eye(n, dtype=q.dtype)
        b = (J.transpose(-1, -2) @ (W2 * e).unsqueeze(-1)).squeeze(-1)
        if q_cur is not None and o.use_joint and o.lambda_s > 0:
            H = H + o.lambda_s * torch.eye(n, dtype=q.dtype)
            b = b + o.lambda_s * (q_cur.to(q) - q)
        dq = torch.linalg.solve(H, b.unsqueeze(-1)).squeeze(-1)
        if o.use_collision:
            centres, radii, frames = self.c.robot_spheres(fk, hand_joints)
            d_all = self.c.sphere_distance(centres) - radii
            d, s = d_all.min(-1)
            point = centres[torch.arange(M), s]
            _, normal, _ = self.c.scene.query(point, grad=True)
            Jp = arm.tree.point_jacobian(fk, frames[s], point)[:, :3, :]
            a = (Jp.transpose(-1, -2) @ normal.unsqueeze(-1)).squeeze(-1)  # (M, n)
            need = PD_MARGIN_M - d  # a^T dq >= need
            slack = need - (a * dq).sum(-1)
            Hinv_a = torch.linalg.solve(H, a.unsqueeze(-1)).squeeze(-1)
            denom = (a * Hinv_a).sum(-1).clamp_min(1e-12)
            active = (d < PD_MARGIN_M) & (slack > 0)
            dq = dq + torch.where(active, slack / denom, torch.zeros_like(slack))[:, None] * Hinv_a
        return torch.minimum(torch.maximum(q + dq, arm.lower.to(q)), arm.upper.to(q))


def initial_joint_samples(arm, count: int, seed: int) -> torch.Tensor:
    """(count, n) uniform samples inside the joint limits (revolute ranges capped at [-pi, pi])."""
    gen = torch.Generator().manual_seed(int(seed) + 1_000_003)
    lo = torch.maximum(arm.lower, torch.full_like(arm.lower, -math.pi))
    hi = torch.minimum(arm.upper, torch.full_like(arm.upper, math.pi))
    return lo + (hi - lo) * torch.rand(count, arm.dof, generator=gen, dtype=torch.float64)


def projected_denoise(ctx: SamplingContext, x_T: torch.Tensor, seed: int, record: bool) -> tuple[torch.Tensor, dict]:
    o = ctx.options
    proj = _Projector(ctx)
    arm = proj.arm
    B, P = x_T.shape[0], o.pd_joint_samples
    x = x_T
    q = None
    history = History()
    lam = torch.full((B,), o.lambda_c_init, dtype=torch.float64)
    for t in ctx.sampler.timesteps:
        with ctx.timer("network"):
            out = ctx.denoise_step(x, t)
        x0_hat = out.pred_original_sample
        target = ctx.poses(x0_hat)
        hand = ctx.hand_joints(x0_hat).double() if ctx.constraints.use_hand_spheres else None
        with ctx.timer("constraints"):
            if q is None:
                qs = initial_joint_samples(arm, B * P, seed)
                tgt = target.repeat_interleave(P, dim=0)
                hj = None if hand is None else hand.repeat_interleave(P, dim=0)
                for _ in range(o.pd_iterations):
                    qs = proj.step(qs, tgt, hj, ctx.q_cur)
                loss = proj.losses(qs, tgt, hj).reshape(B, P)
                q = qs.reshape(B, P, -1)[torch.arange(B), loss.argmin(dim=1)]
            else:
                for _ in range(o.pd_iterations):
                    q = proj.step(q, target, hand, ctx.q_cur)
            projected = arm.wrist_pose(q)
        v_proj = ctx.cond.normalizer.to_vector(projected.to(x0_hat.dtype))
        abar_prev = out.alpha_bar_prev
        x = abar_prev**0.5 * v_proj + max(1.0 - abar_prev, 0.0) ** 0.5 * out.pred_noise
        if record:
            history.add(t, ctx.evaluate(v_proj, lam, gradient=False), lam, None)
    return x, history.arrays() if record else {}
