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

The draws' unguided steps are the method's own first steps from the kept noise where the method
leaves them unguided (reused_steps: the guided sampler's unguided_first_fraction, all of RS's): in a
request of PRUNE_MIN_POSES candidates or more the method starts from the kept draws as those steps
left them (choose_start) instead of taking them again.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from armaware_ros.guidance.arm_value import PRUNE_MIN_POSES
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


@dataclass
class StartState:
    """Where a method's denoising starts: x (B, 9) after its first `steps` denoising steps (0: x_T)."""

    x: torch.Tensor
    steps: int = 0


def reused_steps(ctx: SamplingContext, num_candidates: int, guided: bool, record: bool) -> int:
    """How many of a method's first denoising steps the start noise choice's draws take as the
    method would: the leading steps it leaves unguided (all of them for `guided` False: RS), within
    the draws' steps of the sampler's own schedule, in requests of PRUNE_MIN_POSES candidates or
    more and not when the history is recorded (it evaluates every step). In a 1000-candidate
    request the guided sampler's 4 unguided first steps are 4 network calls on 1000 rows (about
    25 ms). Smaller requests take the steps again: in a batch of 10 rows the GEMMs round some rows
    differently from the same rows among 80 (measured: 2e-7), and the benchmark's 10-candidate
    samples would move; at 40 rows and more, and 1000 among 8000, the rows come out the same."""
    o = ctx.options
    if record or num_candidates < PRUNE_MIN_POSES or o.start_noise_inference_steps is not None:
        return 0
    steps, _ = choice_schedule(ctx)
    unguided = 0
    while unguided < len(steps) and not (guided and o.guides_step(unguided)):
        unguided += 1
    return unguided


def choose_start_noise(ctx: SamplingContext, x_T: torch.Tensor, seed: int, choices: int) -> torch.Tensor:
    """x_T (B, 9), the candidates' own start noise -> (B, 9): per candidate the best of its `choices`
    start noises by the score at x0_hat at the end of the choice's schedule (choice_schedule), or with
    start_noise_pool "shared" the B best of all choices x B, lowest score first (x_T itself for
    choices 1)."""
    return choose_start(ctx, x_T, seed, choices).x


def choose_start(ctx: SamplingContext, x_T: torch.Tensor, seed: int, choices: int, keep_steps: int = 0
                 ) -> StartState:
    """choose_start_noise's kept noises, denoised by the first `keep_steps` steps of the choice's
    schedule as the draws were (reused_steps; the noises themselves for 0 or choices 1)."""
    o = ctx.options
    K, B = choices, x_T.shape[0]
    if K <= 1:
        return StartState(x_T)
    others = [ctx.sampler.initial_noise(B, int(seed) + START_NOISE_SEED + k) for k in range(1, K)]
    noises = torch.stack([x_T, *others])  # (K, B, 9): choice k of candidate b
    flat = noises.reshape(K * B, -1)  # row k B + b
    x, kept = flat, flat
    with ctx.timer("start_noise"):
        steps, scheduler = choice_schedule(ctx)
        for i, t in enumerate(steps):
            out = scheduler.step(ctx.predict_noise(x, t), t, x)
            x = out.prev_sample
            if i + 1 == keep_steps:
                kept = x
        x0 = out.pred_original_sample
        joints, offset = None, torch.zeros(K * B, dtype=torch.float64)
        if o.start_noise_evaluator > 0:  # + w (-log P(success)) of the model's evaluator at the same joints
            joints = ctx.hand_joints(x0)
            offset = -(o.start_noise_evaluator * F.logsigmoid(ctx.evaluator_logits(x0, joints)).to(offset.dtype))
        lam = torch.full((K * B,), o.lambda_c_init, dtype=torch.float64)
        # the shared pool keeps the B lowest: g of the other draws need not be exact
        lowest = (B, offset) if o.start_noise_pool == "shared" else None
        value = ctx.evaluate(x0, lam, gradient=False, hand_joints=joints, lowest=lowest)
        f = torch.nan_to_num(value.f, nan=float("inf")) + offset
    if o.start_noise_pool == "shared":  # stable: among equal scores, the candidates' own draws first
        rows = torch.argsort(f, stable=True)[:B]
    else:
        rows = f.reshape(K, B).argmin(dim=0) * B + torch.arange(B)
    return StartState(kept[rows], keep_steps if kept is not flat else 0)
