"""The DDIM denoising loop, unguided (RS) or guided (paper Algorithm 1).

Algorithm 1, per step t = T_N .. 1: x_{t-1}^DDIM and x0_hat from the model; the IK set
Q(x0_hat), f and q* = argmin f; lambda_c += eta_lambda f_c(x0_hat, q*); grad g(x0_hat) in
closed form (arm_value.py, a twist gradient), optionally projected onto the palm-point null
space; then one of two steps (options.guidance_space):

- "vector" (the paper's update read literally): grad g converted to the normalized 9-D pose
  vector (pose_gradient.twist_to_vector_gradient), clipped, x_{t-1} = x_{t-1}^DDIM -
  (beta_t / 2) grad g. In that vector a translation is divided by s = 0.1 m, so its gradient
  is scaled by s twice (chain rule and step): the step is mostly a rotation about the wrist
  origin, and when the clip is raised the translation part carries the hand off the object.
- "pose" (default, issue 6): a step in metric units, translation in metres and rotation in
  radians, clipped separately (pose_gradient.twist_step), as a rotation about the object's
  cloud centroid (guidance_pivot = "object") so that the hand turns around the object
  instead of leaving it, applied to x0_hat (apply_at = "x0") and re-noised with the DDIM
  step's own noise: x_{t-1} = x_{t-1}^DDIM + sqrt(abar_prev) dx0. `guidance_iterations`
  such steps per denoising step, g re-evaluated (and lambda_c updated) after each.

With gradient_at = "xt" the gradient is taken at x_t instead; `guided_steps` limits
guidance to the first steps, `unguided_first_fraction` and `unguided_final_steps` leave the first
and the last ones to the model.
"""

from __future__ import annotations

import torch

from armaware_ros.guidance.arm_value import PRUNE_MIN_POSES
from armaware_ros.guidance.context import History, SamplingContext, rows_of
from armaware_ros.guidance.options import SamplerOptions


def guidance_enabled(options: SamplerOptions) -> bool:
    """Whether any guidance term is on: a constraint, or the evaluator's (evaluator_guidance)."""
    evaluator = options.evaluator_weight(after_fit=False) > 0 or options.evaluator_weight(after_fit=True) > 0
    return options.use_reach or options.use_collision or options.use_joint or evaluator


def denoise(ctx: SamplingContext, x: torch.Tensor, guided: bool, record: bool,
            noise: torch.Generator | None = None, first_step: int = 0) -> tuple[torch.Tensor, dict]:
    """The DDIM loop from x_T, or from x after its first `first_step` steps, unguided ones (the start
    noise choice's, start_noise.reused_steps); with `guided`, Algorithm 1. Returns x_0 and the
    history arrays. `noise` draws the fresh noise of the self-recurrence rounds
    (SamplerOptions.self_recurrence, self_recurrence_noise fresh)."""
    o = ctx.options
    B = x.shape[0]
    lam = torch.full((B,), o.lambda_c_init, dtype=torch.float64)
    history = History()
    for i, t in enumerate(ctx.sampler.timesteps):
        if i < first_step:
            continue
        guide = guided and o.guides_step(i)
        x_prev, value, lam, grad, out = guided_step(ctx, x, t, i, lam, guide, record)
        for _ in range(o.recurrences(i) if guide else 0):
            fresh = o.self_recurrence_noise == "fresh"
            x_again = renoise(x_prev, out.beta_t, noise) if fresh else invert_step(x_prev, out)
            x_prev, value, lam, grad, out = guided_step(ctx, x_again, t, i, lam, guide, record)
        if record:
            history.add(t, value, lam, grad)
        x = x_prev
    return x, history.arrays() if record else {}


def guided_step(ctx: SamplingContext, x: torch.Tensor, t: int, i: int, lam: torch.Tensor, guide: bool,
                record: bool):
    """One DDIM step from x_t at timestep t (index i), guided with `guide`: x_{t-1}, the value at
    the evaluated pose (None when neither guided nor recorded), lambda_c after its update, the
    recorded descent direction and the scheduler's step output."""
    o = ctx.options
    with ctx.timer("network"):
        out = ctx.denoise_step(x, t)
    x_prev = out.prev_sample.clone()
    value = grad = None
    if guide or record:
        v = out.pred_original_sample if o.gradient_at == "x0" else x
        value = ctx.evaluate(v, lam, gradient=guide)
        if guide:
            lam = lam + o.eta_lambda * value.f_c
            if o.guidance_space == "vector":
                grad = ctx.vector_gradient(value.gradient_with(lam), v)
                x_prev = x_prev - 0.5 * out.beta_t * grad.to(x_prev.dtype)
            else:
                sched = 0.5 * out.beta_t if o.step_schedule == "beta" else 1.0
                move, lam = pose_guidance(ctx, v, value, lam, sched, i)
                grad = -move  # recorded as a descent direction
                gain = out.alpha_bar_prev**0.5 if o.apply_at == "x0" else 1.0
                x_prev = x_prev + gain * move.to(x_prev.dtype)
    return x_prev, value, lam, grad, out


def renoise(x_prev: torch.Tensor, beta_t: float, noise: torch.Generator | None) -> torch.Tensor:
    """x_{t-1} back to x_t with fresh noise, x_t ~ q(x_t | x_{t-1}) over the whole (possibly
    skipped) jump, beta_t = 1 - abar_t / abar_prev: the self-recurrence of Universal Guidance
    (Bansal et al. 2023). At 10 steps the jumps' beta_t is 0.27-0.85: fresh noise of that size
    mostly replaces what the guidance did."""
    z = torch.randn(x_prev.shape, generator=noise, dtype=x_prev.dtype)
    return (1.0 - beta_t) ** 0.5 * x_prev + beta_t**0.5 * z


def invert_step(x_prev: torch.Tensor, out) -> torch.Tensor:
    """x_{t-1} back to x_t by DDIM inversion with the step's own predicted noise,
    x_t' = sqrt(abar_t) x0_g + sqrt(1 - abar_t) eps_theta, x0_g the guided x0 that x_{t-1} encodes:
    the model predicts again from the guided pose and nothing else changes."""
    eps = out.pred_noise.to(x_prev.dtype)
    x0_guided = (x_prev - (1.0 - out.alpha_bar_prev) ** 0.5 * eps) / out.alpha_bar_prev**0.5
    return out.alpha_bar_t**0.5 * x0_guided + (1.0 - out.alpha_bar_t) ** 0.5 * eps


def pose_guidance(ctx: SamplingContext, v: torch.Tensor, value, lam: torch.Tensor, sched: float,
                  step: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """guidance_space = "pose": `guidance_iterations` descent steps in metric pose units
    (SamplingContext.pose_step, each scaled by `sched`) from the poses of v (B, 9); `value`
    was evaluated at v with lambda_c before its update to `lam`; `step` is the denoising step's
    index (its rotation clip, SamplerOptions.rotation_clip). Each further step
    re-evaluates g at the moved pose and updates lambda_c again (eq. weight update); with
    branch_per_step at the IK branch of q* that `value` chose (Algorithm 1 picks q* once per
    denoising step), otherwise over the whole IK set again. With iterations_until_feasible a
    candidate that an iteration's evaluation finds feasible (sphere / IK verdict) takes no further
    step in this denoising step, and the further evaluations take only the others (iterations_rows).
    Returns the change of v and the updated lambda_c."""
    o = ctx.options
    moved, lam = v.clone(), lam.clone()
    grad_twist = ctx.guidance_gradient(value, lam, v)
    branch = value.branch if o.branch_per_step else None
    rows: slice | torch.Tensor = slice(None)  # the candidates evaluated, and moved where `active`
    active = None  # None: all of `rows`
    for j in range(o.guidance_iterations):
        move = sched * ctx.pose_step(grad_twist, moved[rows], step).to(v.dtype)
        moved[rows] = moved[rows] + (move if active is None else torch.where(active[:, None], move, 0.0))
        if j == o.guidance_iterations - 1:
            break
        val = ctx.evaluate(moved[rows], lam[rows], gradient=True, branch=None if branch is None else branch[rows])
        if o.iterations_until_feasible:
            still = ~ctx.feasible(val) if active is None else active & ~ctx.feasible(val)
            if not still.any():
                break
            lam[rows] = torch.where(still, lam[rows] + o.eta_lambda * val.f_c, lam[rows])
            keep = iterations_rows(still, compiled=o.compile_constraints, batch=v.shape[0])
            if keep is not None:
                rows = keep if isinstance(rows, slice) else rows[keep]
                still, val = still[keep], rows_of(val, keep)
            active = still
        else:
            lam[rows] = lam[rows] + o.eta_lambda * val.f_c
        grad_twist = ctx.guidance_gradient(val, lam[rows], moved[rows])
    return moved - v, lam


def splits_batch(batch: int, compiled: bool) -> bool:
    """Whether the evaluations of a request of `batch` candidates may take a subset of its rows.
    Eager, always. With compile_constraints only from PRUNE_MIN_POSES candidates on: a subset is a
    new batch size, which the compiled evaluation compiles once per process for any size (a graph
    with a symbolic size, the pruned one from PRUNE_MIN_POSES rows and the other below), so a
    1000-candidate request, where the whole batch at every evaluation cost 20-25 % of the
    throughput, pays that compilation once, in the first requests of a process (up to two minutes
    from an empty cache). The service's tens of candidates are never split: compiling the symbolic-size
    graphs from an empty cache kept a fast-mode server from being ready within 900 s (docs/results.md,
    "Twenty-sixth session")."""
    return not compiled or batch >= PRUNE_MIN_POSES


def iterations_rows(active: torch.Tensor, compiled: bool, batch: int) -> torch.Tensor | None:
    """Which of the evaluated candidates the next iteration evaluates (None: all of them, the inactive
    ones unmoved): the active ones, unless fewer than two (an evaluation of one row compiles the eager
    evaluation's compiled helpers again: dynamo specializes size one) or the request's `batch`
    candidates are not split (splits_batch)."""
    count = int(active.sum())
    if count < 2 or not splits_batch(batch, compiled) or count == active.shape[0]:
        return None
    return active.nonzero().squeeze(-1)


def guidance_after_fit(ctx: SamplingContext, v: torch.Tensor, hand_joints: torch.Tensor) -> torch.Tensor:
    """Up to `guidance_after_fit` pose-guidance steps (SamplingContext.pose_step) from the fitted
    poses v (B, 9), with the fitted hand joints held and lambda_c from lambda_c_init with the dual
    update, for the candidates the sphere / IK model calls infeasible, each until it is feasible:
    the guidance repairs what the scene-blind fit broke and leaves the other fitted grasps, whose
    contact with the object the steps would loosen, where they are. Returns the moved v.

    A candidate found feasible is not moved again, so each step evaluates only the candidates
    still infeasible at the previous one (the evaluation is per candidate; a feasible one
    evaluated again stays where it is). Not down to a single candidate (a batch of one compiles
    the eager evaluation's compiled helpers again: dynamo specializes size one), and with
    compile_constraints only in requests of PRUNE_MIN_POSES candidates or more (splits_batch):
    in a 1000-candidate UR5 request 213 candidates are infeasible after the fit and 25 after 10
    steps, and the whole batch at every step cost 20-25 % of the compiled throughput.

    Then up to `reach_steps_after_fit` more steps (the UR5's default: 30; none without the reach
    term) for the candidates the IK still does not reach: a reach repair turns the hand round the
    object towards the arm. With reach_stop_alternating (the UR5's setting) a candidate whose q*
    goes back to the IK branch it left at the step before stops there for good: in S1 nearly all
    the UR5's unreached candidates do so from the second step on, collide on both branches and
    never end feasible, while B's converge on one branch; the Panda's alternate between q7
    samples on their way too (docs/results.md, "Reach steps after the fit"). The reached ones
    that still collide are left where they are: more steps for every infeasible candidate cost
    GSR (docs/results.md, "Guidance after the fit"; restricted to the candidates the spheres call
    clear, B gains half as much, "Reach steps after the fit"). With compile_constraints too these
    steps take only the candidates out of reach: at most a few per cent of the batch for up to
    tens of steps, where the whole batch cost 30 % of the compiled throughput; the first such
    batch size in a process compiles once more."""
    o = ctx.options
    v = v.clone()
    lam = torch.full((v.shape[0],), o.lambda_c_init, dtype=torch.float64)
    rows = torch.arange(v.shape[0])
    branches = torch.full((v.shape[0], 2), -1, dtype=torch.long)  # q*'s branch two and one steps before
    stopped = torch.zeros(v.shape[0], dtype=torch.bool)
    reach_steps = o.reach_steps_after_fit if o.use_reach else 0  # a reach repair needs the reach term
    for k in range(o.guidance_after_fit + reach_steps):
        value = ctx.evaluate(v[rows], lam[rows], gradient=True, hand_joints=hand_joints[rows])
        if k < o.guidance_after_fit:
            active = ~ctx.feasible(value)
        else:
            active = ~ctx.reach_ok(value)
            if o.reach_stop_alternating:
                # q* back on the branch it left the step before: the steps turn the pose between two
                # branches, neither of which they bring within reach; the candidate is left there for
                # good (the batch keeps at least two rows, so a stopped row can be evaluated again,
                # unmoved, and would otherwise look settled on one branch and start again)
                before = branches[rows]
                stopped[rows] |= active & (value.branch == before[:, 0]) & (value.branch != before[:, 1])
                active &= ~stopped[rows]
        branches[rows] = torch.stack([branches[rows, 1], value.branch], dim=1)
        if not active.any():
            break
        lam_rows = torch.where(active, lam[rows] + o.eta_lambda * value.f_c, lam[rows])
        grad = ctx.guidance_gradient(value, lam_rows, v[rows], hand_joints[rows], after_fit=True)
        step = ctx.pose_step(grad, v[rows]).to(v.dtype)
        lam[rows] = lam_rows
        v[rows] = v[rows] + torch.where(active[:, None], step, torch.zeros_like(step))
        reaching_next = k + 1 >= o.guidance_after_fit
        if int(active.sum()) > 1 and (reaching_next or splits_batch(v.shape[0], o.compile_constraints)):
            rows = rows[active]
    return v
