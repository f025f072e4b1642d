"""The start noise chosen from several: the paper's "improved initial sampling" (Sec. V, future work).

The guidance is local: it turns near-feasible samples into feasible ones, and a start noise whose
grasp the scene forbids from every nearby approach stays infeasible. With K > 1 choices
(options.start_noise_choices for the guided sampler, baseline_start_noise_choices for RS, PD and
PSR) each candidate draws K start noises (the first is the one it draws without the option),
denoises them without guidance (network calls only) and keeps the one whose x0_hat has the lowest g
(the constraints the options switch on, lambda_c = lambda_c_init, joint proximity with q_cur),
plus start_noise_evaluator w times -log P(success) of the model's grasp evaluator at the
regressor's joints where w > 0: one constraint evaluation (and one evaluator call) of K x B
poses. The method then starts from the kept noise as it would from its own. RS with the same
choice is the control for what the choice alone buys.

The draws are denoised over the sampler's own schedule, its first start_noise_steps (null, the
default: all of them, so that x0_hat is the unguided sample itself), or with start_noise_inference_steps
N below T_N over the whole of an N-step DDIM schedule of their own: the draws are K x B rows and
their network calls are most of the choice's cost, but the choice made on the coarser samples is
slightly worse (docs/results.md, "A coarser schedule for the choice").

start_noise_pool "candidate": each candidate keeps the best of its own K draws. "shared": the K x B
draws are one pool and the B candidates start from its B best (lowest score first), so that a request
whose few feasible unguided samples fall to some candidates' draws keeps all of them: for the same
cost, a lower sum of g than the per-candidate choice, and draws of one candidate may all be kept.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from armaware_ros.guidance.context import SamplingContext
from armaware_ros.model.scheduler import DDIMScheduler

START_NOISE_SEED = 104729  # offsets the further start noises' streams from the first's (same seed)


def choice_schedule(ctx: SamplingContext) -> tuple[list[int], DDIMScheduler]:
    """The timesteps the draws are denoised over and the scheduler that steps them: the first
    start_noise_steps of the sampler's own schedule, or the whole of an N-step schedule of the
    choice's own for start_noise_inference_steps N below T_N (the draws are K x B rows: their
    network calls are most of the choice's cost)."""
    o = ctx.options
    own = ctx.sampler.timesteps
    if o.start_noise_inference_steps is None or o.start_noise_inference_steps >= len(own):
        return own[: o.start_noise_steps or len(own)], ctx.sampler.scheduler
    scheduler = ctx.model.make_scheduler(o.start_noise_inference_steps)
    return [int(t) for t in scheduler.timesteps], scheduler


def choose_start_noise(ctx: SamplingContext, x_T: torch.Tensor, seed: int, choices: int) -> torch.Tensor:
    """x_T (B, 9), the candidates' own start noise -> (B, 9): per candidate the best of its `choices`
    start noises by the score at x0_hat at the end of the choice's schedule (choice_schedule), or with
    start_noise_pool "shared" the B best of all choices x B, lowest score first (x_T itself for
    choices 1)."""
    o = ctx.options
    K, B = choices, x_T.shape[0]
    if K <= 1:
        return x_T
    others = [ctx.sampler.initial_noise(B, int(seed) + START_NOISE_SEED + k) for k in range(1, K)]
    noises = torch.stack([x_T, *others])  # (K, B, 9): choice k of candidate b
    flat = noises.reshape(K * B, -1)  # row k B + b
    x = flat
    with ctx.timer("start_noise"):
        steps, scheduler = choice_schedule(ctx)
        for t in steps:
            out = scheduler.step(ctx.predict_noise(x, t), t, x)
            x = out.prev_sample
        x0 = out.pred_original_sample
        joints = ctx.hand_joints(x0) if o.start_noise_evaluator > 0 else None
        lam = torch.full((K * B,), o.lambda_c_init, dtype=torch.float64)
        value = ctx.evaluate(x0, lam, gradient=False, hand_joints=joints)
        f = torch.nan_to_num(value.f, nan=float("inf"))
        if o.start_noise_evaluator > 0:  # + w (-log P(success)) of the model's evaluator at the same joints
            with torch.inference_mode():
                logit = ctx.model.evaluator(x0, joints, ctx.cond.feature)
            f = f - o.start_noise_evaluator * F.logsigmoid(logit).to(f.dtype)
    if o.start_noise_pool == "shared":  # stable: among equal scores, the candidates' own draws first
        return flat[torch.argsort(f, stable=True)[:B]]
    best = f.reshape(K, B).argmin(dim=0)
    return noises[best, torch.arange(B)]
