"""Arm-aware guided DDIM sampling (paper Algorithm 1) and the one entry point for every method.

    from armaware_ros.guidance import ArmAwareSampler
    sampler = ArmAwareSampler(model, "ur5", "s1_corridor")      # GraspModel (or GraspSampler), arm, scene
    res = sampler.sample(cloud_base, q_cur=None, num_candidates=100, seed=0, method="guided")
    res.wrist_poses[res.feasible]                                # (F, 4, 4) in the arm's base frame

or in one call: `sample(method, model, cloud_base, arm, scene, q_cur, options, num_candidates, seed)`.

Arguments
- model: armaware_ros.model.GraspModel or GraspSampler (the arm-agnostic diffusion model).
- cloud_base: (N, 3) numpy or torch, the object's points in the arm's base frame (z up).
- arm: ArmModel or a name / YAML path for armaware_ros.kinematics.arm.load_arm.
- scene: Scene or a name / YAML path for armaware_ros.scene.scene_file.load_scene.
- q_cur: (n,) current / reference configuration for joint proximity, or None (f_joint off).
- options: SamplerOptions (config/sampler.yaml by default), or a dict of overrides.
- method: "guided" (Algorithm 1), "rs" (rejection sampling: unguided DDIM, the same
  evaluation), "pd" (projected denoising, Ko et al. 2025), "psr" (post-sampling
  refinement, DexDiffuser-style); the service's names "rejection", "projected", "refine"
  are accepted too.
- seed: the same seed gives the same result (same initial noise for every method).

Returns a SampleResult (armaware_ros.guidance.result): wrist_poses (B, 4, 4), hand_joints
(B, 16), arm_joints q* (B, n), ik_branch, scores, f / f_reach / f_colli / f_joint,
min_clearance, reach_error_m / _rad, within_limits, reach_feasible, collision_free,
feasible (sphere / IK verdicts), pose_vectors, history (per-step losses at q*, when
recorded), timings (s per component: network, constraints, conversion, predict_joints,
evaluator).

The denoising loop itself (Algorithm 1 and its options) is armaware_ros.guidance.denoising.
"""

from __future__ import annotations

import functools
import logging
import time
from pathlib import Path

import numpy as np
import torch

from armaware_ros.guidance.arm_value import ArmConstraints
from armaware_ros.guidance.baselines import projected_denoise, refine_after_sampling
from armaware_ros.guidance.context import SamplingContext, palm_point_of
from armaware_ros.guidance.denoising import denoise, guidance_after_fit, guidance_enabled
from armaware_ros.guidance.options import SamplerOptions, load_sampler_options
from armaware_ros.guidance.result import SampleResult
from armaware_ros.guidance.start_noise import choose_start, reused_steps
from armaware_ros.kinematics.arm import ArmModel, load_arm
from armaware_ros.model.grasp_model import GraspModel
from armaware_ros.model.sampler import GraspSampler
from armaware_ros.scene.scene import Scene
from armaware_ros.scene.scene_file import load_scene

log = logging.getLogger(__name__)

METHODS = ("guided", "rs", "pd", "psr")
ALIASES = {"rejection": "rs", "projected": "pd", "refine": "psr"}
RECURRENCE_SEED = 7919  # offsets the self-recurrence noise's stream from the start noise's (same seed)


def canonical_method(method: str) -> str:
    m = ALIASES.get(method, method)
    if m not in METHODS:
        raise ValueError(f"unknown sampling method '{method}'; known: {list(METHODS) + list(ALIASES)}")
    return m


class ArmAwareSampler:
    """The grasp model, one arm and one scene, ready to sample for many clouds."""

    def __init__(
        self,
        model: GraspModel | GraspSampler,
        arm: ArmModel | str | Path,
        scene: Scene | str | Path,
        options: SamplerOptions | dict | None = None,
    ):
        self.model = model.model if isinstance(model, GraspSampler) else model
        self.arm = arm if isinstance(arm, ArmModel) else load_arm(arm)
        self.options = _options(options, arm=self.arm.name)
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.palm_point = palm_point_of(self.arm)
        self._samplers: dict[int, GraspSampler] = {}
        self._constraints: dict[tuple[bool, str], ArmConstraints] = {}

    def grasp_sampler(self, steps: int) -> GraspSampler:
        if steps not in self._samplers:
            self._samplers[steps] = GraspSampler(self.model, num_inference_steps=steps)
        return self._samplers[steps]

    def constraints(self, hand_spheres: bool, ik_order: str = "solver") -> ArmConstraints:
        key = (hand_spheres, ik_order)
        if key not in self._constraints:
            self._constraints[key] = ArmConstraints(self.arm, self.scene, hand_spheres=hand_spheres,
                                                    ik_order=ik_order)
        return self._constraints[key]

    def context(self, cloud_base, q_cur, options: SamplerOptions, num_candidates: int | None = None
                ) -> SamplingContext:
        sampler = self.grasp_sampler(options.num_inference_steps)
        start = time.perf_counter()
        cond = sampler.prepare(cloud_base, None)
        q = None
        if q_cur is not None:
            q = torch.as_tensor(np.asarray(q_cur, dtype=np.float64)).reshape(-1)
            if q.shape[0] != self.arm.dof or not torch.isfinite(q).all():
                raise ValueError(f"q_cur must hold {self.arm.dof} finite joint values for arm '{self.arm.name}', "
                                 f"got shape {tuple(q.shape)}")
        constraints = self.constraints(options.hand_spheres, options.ik_order)
        ctx = SamplingContext(sampler, constraints, cond, options, q, self.palm_point, num_candidates)
        ctx.timer.seconds["encode"] += time.perf_counter() - start
        return ctx

    def sample(
        self,
        cloud_base,
        q_cur=None,
        num_candidates: int = 100,
        seed: int = 0,
        method: str = "guided",
        options: SamplerOptions | dict | None = None,
        record_history: bool = False,
        collides=None,
    ) -> SampleResult:
        """collides: None, or a verdict (arm joints (B, n), hand joints (B, m), numpy) -> (B,) bool,
        True where the robot collides; fit_keeps_feasibility then judges collisions by it (e.g.
        the robot's meshes, armaware_ros.sim.robot_collision) instead of by the sphere model."""
        method = canonical_method(method)
        if num_candidates < 1:
            raise ValueError(f"num_candidates must be positive, got {num_candidates}")
        opts = self.options if options is None else _options(options, self.options)
        ctx = self.context(cloud_base, q_cur, opts, num_candidates)
        guided = method == "guided" and guidance_enabled(opts)
        reused = reused_steps(ctx, num_candidates, guided, record_history) if method in ("guided", "rs") else 0
        start = choose_start(ctx, ctx.sampler.initial_noise(num_candidates, seed), seed,
                             opts.start_noise_choices_for(method), reused)
        after_fit = None
        if method == "guided":
            _warn_if_no_step_is_guided(opts)
            fresh = opts.self_recurrence and opts.self_recurrence_noise == "fresh"
            noise = torch.Generator().manual_seed(int(seed) + RECURRENCE_SEED) if fresh else None
            x0, hist = denoise(ctx, start.x, guided=guided, record=record_history, noise=noise,
                               first_step=start.steps)
            if (opts.guidance_after_fit or opts.reach_steps_after_fit) and guided:
                after_fit = functools.partial(guidance_after_fit, ctx)
        elif method == "rs":
            x0, hist = denoise(ctx, start.x, guided=False, record=record_history, first_step=start.steps)
        elif method == "pd":
            x0, hist = projected_denoise(ctx, start.x, seed, record=record_history)
        else:
            x0, hist = refine_after_sampling(ctx, start.x, record=record_history)
        return ctx.finish(method, x0, seed, hist, collides=collides, after_fit=after_fit)


_warned_unguided: set[tuple] = set()


def _warn_if_no_step_is_guided(opts: SamplerOptions) -> None:
    """Once per combination: guided sampling whose denoising loop guides no step (e.g. the UR5's
    unguided final step with ddim_steps 1) is guided only after the fit, if at all."""
    if not guidance_enabled(opts) or any(opts.guides_step(i) for i in range(opts.num_inference_steps)):
        return
    key = (opts.num_inference_steps, opts.guided_steps, opts.unguided_first_steps(), opts.unguided_final_steps)
    if key not in _warned_unguided:
        _warned_unguided.add(key)
        log.warning("guided sampling with num_inference_steps=%d, guided_steps=%s, %d unguided first steps and "
                    "unguided_final_steps=%d "
                    "guides none of its denoising steps (only the %d guidance steps after the fit remain)",
                    *key, opts.guidance_after_fit)


def _options(options, base: SamplerOptions | None = None, arm: str | None = None) -> SamplerOptions:
    """options None: `base`, or config/sampler.yaml for `arm`; a dict: overrides of either."""
    if options is None:
        return base if base is not None else load_sampler_options(arm=arm)
    if isinstance(options, SamplerOptions):
        return options
    if isinstance(options, dict):
        return (base or load_sampler_options(arm=arm)).replace(**options)
    raise TypeError(f"options must be SamplerOptions, a dict of overrides or None, got {type(options).__name__}")


def sample(
    method: str,
    model: GraspModel | GraspSampler,
    cloud_base,
    arm: ArmModel | str | Path,
    scene: Scene | str | Path,
    q_cur=None,
    options: SamplerOptions | dict | None = None,
    num_candidates: int = 100,
    seed: int = 0,
    record_history: bool = False,
) -> SampleResult:
    """One call: build an ArmAwareSampler and sample (see the module docstring)."""
    return ArmAwareSampler(model, arm, scene, options).sample(
        cloud_base, q_cur, num_candidates, seed, method, record_history=record_history
    )
