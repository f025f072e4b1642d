"""The pieces every sampling method shares: one encoded cloud, the arm constraints, the
options, the per-step constraint evaluation, the gradient conversion and the common
evaluation protocol that turns final diffusion vectors into a SampleResult.

The model frame is the arm's base frame (z up), so the cloud goes in as it is and the
normalizer's poses are base-frame poses.
"""

from __future__ import annotations

import dataclasses
import functools
import time
import weakref
from collections import defaultdict
from contextlib import contextmanager

import numpy as np
import torch

from armaware_ros.compiled import CompiledFunction
from armaware_ros.guidance.arm_value import PRUNE_MIN_POSES, ArmConstraints, ArmValue, CostWeights
from armaware_ros.guidance.grasp_quality import evaluator_twist_gradient
from armaware_ros.guidance.options import SamplerOptions
from armaware_ros.guidance.pose_gradient import (
    clip_norm,
    guidance_pose_step,
    palm_point_nullspace,
    twist_to_vector_gradient,
)
from armaware_ros.guidance.result import SampleResult
from armaware_ros.model.sampler import CloudConditioning, GraspSampler
from armaware_ros.model.scheduler import DDIMStepOutput
from armaware_ros.sim.hand_model import load_hand_config

# With compile_constraints the per-step work around the constraint evaluation is compiled
# too: in the service's fast mode (40 candidates, one guidance iteration) the pose step and the
# joint regressor are ~150 small eager kernels per denoising step (one-off A/B in process, 20
# requests each: 121.6 -> 108.5 ms per request; the same samples to the bit).
_compiled_pose_step = CompiledFunction(guidance_pose_step, "the guidance pose step", dynamic=None)
# The model methods that compile_constraints runs through torch.compile, and how their
# compilation is named in the log; one CompiledFunction per module and method (_compiled_method).
_COMPILED_METHODS = {
    "predict": "the hand-joint regressor",
    "predict_with_share": "the hand-joint regressor (shared feature)",
    "pose_mlp": "the noise predictor",
}
_compiled_methods: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def compiles_models(options: SamplerOptions, num_candidates: int) -> bool:
    """Whether a request's network calls take their faster forms, the same values to float rounding:
    with compile_constraints, in requests of PRUNE_MIN_POSES candidates or more.
    - The noise predictor through torch.compile. In a 1000-candidate UR5 request the network is
      about 0.5 of 1.1 s, nearly all of it the start noise choice's 8000-row calls, and between its
      GEMMs (about 150 GFLOP/s on this CPU; oneDNN's no faster) the layer norms, FiLM and SiLU make
      five passes over 8 MB activations, which inductor fuses: 8 % faster per 8000-row call (median
      of 40 alternations).
    - The joint regressor and the grasp evaluator with their first layer's share of the cloud
      feature computed once (feature_share): 256 of its 265 / 281 inputs are the feature, the same
      for every candidate, and the layer is half of each network's work.
    Smaller requests keep the networks as they were, so the service's warm-up compiles nothing
    more and its samples, like the benchmark's, stay bit for bit."""
    return options.compile_constraints and num_candidates >= PRUNE_MIN_POSES


def _compiled_method(module, name: str) -> CompiledFunction:
    """`module.<name>` (one of _COMPILED_METHODS) through torch.compile, one per module and method."""
    methods = _compiled_methods.setdefault(module, {})
    if name not in methods:
        methods[name] = CompiledFunction(getattr(module, name), _COMPILED_METHODS[name], dynamic=None)
    return methods[name]


class Timer:
    """Accumulates wall time per named component."""

    def __init__(self):
        self.seconds: dict[str, float] = defaultdict(float)

    def laps(self, prefix: str) -> Laps:
        """Consecutive parts of one component, recorded as '<prefix>.<part>'."""
        return Laps(self.seconds, prefix)

    @contextmanager
    def __call__(self, name: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - start


class Laps:
    """Wall time between consecutive marks: laps.restart(), then laps("part") at the end of each
    part adds the time since the previous mark to seconds["<prefix>.part"]."""

    def __init__(self, seconds: dict[str, float], prefix: str):
        self.seconds, self.prefix = seconds, prefix
        self.last = time.perf_counter()

    def restart(self) -> None:
        self.last = time.perf_counter()

    def __call__(self, part: str) -> None:
        now = time.perf_counter()
        self.seconds[f"{self.prefix}.{part}"] += now - self.last
        self.last = now


def palm_point_of(arm) -> torch.Tensor:
    """The hand config's palm centre (hand base frame), the point null-space projection keeps fixed."""
    name = arm.config.get("hand", {}).get("name", "allegro_right")
    return torch.tensor(load_hand_config(name).palm_center, dtype=torch.float64)


class SamplingContext:
    """One sampling call: cloud conditioning, constraints, options, q_cur, a timer."""

    def __init__(
        self,
        sampler: GraspSampler,
        constraints: ArmConstraints,
        cond: CloudConditioning,
        options: SamplerOptions,
        q_cur: torch.Tensor | None,
        palm_point: torch.Tensor,
        num_candidates: int | None = None,
    ):
        """num_candidates: the request's, for compiles_models (None: the networks as they are)."""
        self.sampler = sampler
        self.model = sampler.model
        self.constraints = constraints
        self.cond = cond
        self.options = options
        self.q_cur = q_cur
        self.palm_point = palm_point
        self.timer = Timer()
        self.constraint_laps = self.timer.laps("constraints")
        self.models_compiled = num_candidates is not None and compiles_models(options, num_candidates)
        self._feature_shares: dict[str, torch.Tensor] = {}

    # ---- weights ------------------------------------------------------------------------
    def weights(self, lambda_c: torch.Tensor, all_on: bool = False) -> CostWeights:
        o = self.options
        return CostWeights(
            lambda_c=lambda_c,
            alpha=o.alpha,
            kappa=o.kappa,
            lambda_s=o.lambda_s,
            lambda_q=o.lambda_q,
            rotation_weight=o.rotation_weight,
            use_reach=True if all_on else o.use_reach,
            use_collision=True if all_on else o.use_collision,
            use_joint=True if all_on else o.use_joint,
            use_self_collision=o.self_collision,
            self_collision_gradient=o.self_collision_gradient,
            self_collision_margin=o.self_collision_margin,
        )

    def evaluation_lambda_c(self) -> float:
        return self.options.lambda_c_init if self.options.lambda_c_init > 0 else 1.0

    # ---- per-step pieces ----------------------------------------------------------------
    @torch.no_grad()
    def predict_noise(self, x: torch.Tensor, t: int) -> torch.Tensor:
        """The model's noise prediction at x (B, 9) and timestep t (compiled where models_compiled)."""
        if not self.models_compiled:
            return self.sampler.predict_noise(self.cond, x, t)
        denoiser = self.model.denoiser
        return _compiled_method(denoiser, "pose_mlp")(x, denoiser.conditioning(self.cond.feature, torch.as_tensor(t)))

    def denoise_step(self, x: torch.Tensor, t: int) -> DDIMStepOutput:
        """One DDIM step of the sampler's own schedule from x at timestep t."""
        return self.sampler.scheduler.step(self.predict_noise(x, t), t, x)

    def poses(self, v: torch.Tensor) -> torch.Tensor:
        """Base-frame poses of normalized vectors. A 6-D part whose two vectors are (nearly)
        parallel or zero has no Gram-Schmidt rotation; such rows (rare, from the noisy x0_hat
        of the first steps) get the nearest rotation of their matrix (SVD), or the identity,
        and are flagged in `self.degenerate` so that they receive no guidance."""
        with self.timer("conversion"):
            X = self.cond.normalizer.to_matrix(v).to(torch.float64)
            R = X[:, :3, :3]
            err = (R.transpose(-1, -2) @ R - torch.eye(3, dtype=R.dtype)).abs().flatten(1).amax(dim=1)
            bad = ~torch.isfinite(X).flatten(1).all(dim=1) | (err > 1e-6) | (torch.linalg.det(R) < 0.5)
            self.degenerate = bad
            if bad.any():
                Rb = torch.nan_to_num(R[bad])
                U, _, Vh = torch.linalg.svd(Rb)
                D = torch.ones(Rb.shape[0], 3, dtype=R.dtype)
                D[:, 2] = torch.sign(torch.linalg.det(U @ Vh))
                fixed = U @ torch.diag_embed(D) @ Vh
                ok = torch.isfinite(fixed).flatten(1).all(dim=1) & (torch.linalg.det(fixed) > 0.5)
                fixed[~ok] = torch.eye(3, dtype=R.dtype)
                X = X.clone()
                X[bad, :3, :3] = fixed
                X[bad, :3, 3] = torch.nan_to_num(X[bad, :3, 3])
            return X

    def feature_share(self, name: str) -> torch.Tensor:
        """The cloud feature's share of the first layer of the model's `name` network (joint_regressor,
        evaluator), computed once per request."""
        if name not in self._feature_shares:
            with torch.inference_mode():
                self._feature_shares[name] = getattr(self.model, name).feature_share(self.cond.feature)
        return self._feature_shares[name]

    def hand_joints(self, v: torch.Tensor) -> torch.Tensor:
        regressor = self.model.joint_regressor
        with self.timer("predict_joints"), torch.inference_mode():
            if self.models_compiled:
                return _compiled_method(regressor, "predict_with_share")(v, self.feature_share("joint_regressor"))
            predict = _compiled_method(regressor, "predict") if self.options.compile_constraints else regressor.predict
            return predict(v, self.cond.feature)

    def evaluator_logits(self, v: torch.Tensor, hand_joints: torch.Tensor) -> torch.Tensor:
        """The grasp evaluator's success logits (B,) at the poses of v with the hand joints."""
        evaluator = self.model.evaluator
        with torch.inference_mode():
            if self.models_compiled:
                return evaluator.forward_with_share(v, hand_joints, self.feature_share("evaluator"))
            return evaluator(v, hand_joints, self.cond.feature)

    def evaluate(self, v: torch.Tensor, lambda_c: torch.Tensor, gradient: bool, all_on: bool = False,
                 hand_joints: torch.Tensor | None = None, poses: torch.Tensor | None = None,
                 branch: torch.Tensor | None = None, lowest: tuple[int, torch.Tensor] | None = None) -> ArmValue:
        """g, q* (and grad g) at the poses of normalized vectors v (B, 9). poses: self.poses(v)
        where the caller has them already (used without the gradient only: the gradient needs
        the degenerate flags of this v). branch (B,): evaluate that IK branch only (q* = it).
        lowest (count, offset): g is wanted only where g + offset may be among the count lowest
        (ArmConstraints.evaluate; f is +inf where the evaluation shows it cannot be)."""
        X = self.poses(v) if poses is None or gradient else poses
        if hand_joints is None and self.constraints.use_hand_spheres:
            hand_joints = self.hand_joints(v)
        if self.options.compile_constraints:
            # Without the input checks (a compiled call and two synchronizations, about 0.3 ms, a
            # tenth of the evaluation at 40 candidates): self.poses repairs any non-rotation, q_cur
            # was checked by the sampler, and the joints are the regressor's.
            run = functools.partial(self.constraints.evaluate_compiled, check=False)
        else:  # eager: the evaluation's parts (IK, FK, sphere clearance, gradient) are timed as well
            run = functools.partial(self.constraints.evaluate, laps=self.constraint_laps)
        with self.timer("constraints"):
            value = run(
                X,
                self.weights(lambda_c, all_on),
                q_cur=self.q_cur,
                hand_joints=None if hand_joints is None else hand_joints.to(torch.float64),
                num_ik_solutions=self.options.num_ik_solutions,
                gradient=gradient,
                branch=branch,
                lowest=lowest,
            )
        if gradient and self.degenerate.any():
            keep = (~self.degenerate).to(torch.float64)[:, None]
            value.grad_hard_twist = value.grad_hard_twist * keep
            value.grad_soft_twist = value.grad_soft_twist * keep
            value.grad_twist = value.grad_twist * keep
        return value

    def guidance_gradient(self, value: ArmValue, lam: torch.Tensor, v: torch.Tensor,
                          hand_joints: torch.Tensor | None = None, after_fit: bool = False) -> torch.Tensor:
        """The twist gradient the pose step descends at the poses of v: grad g with lambda_c = lam,
        plus, with evaluator guidance, the weighted gradient of the evaluator's -log P(success) at
        the hand joints (the regressor's where None; grasp_quality.py)."""
        grad = value.gradient_with(lam)
        weight = self.options.evaluator_weight(after_fit)
        if weight > 0:
            joints = self.hand_joints(v) if hand_joints is None else hand_joints
            with self.timer("evaluator_guidance"):
                grad = grad + weight * evaluator_twist_gradient(self.model.evaluator, v, joints, self.cond.feature,
                                                                self.cond.normalizer).to(grad.dtype)
        return grad

    def vector_gradient(self, grad_twist: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
        """Twist gradient at the poses of v -> clipped dg/dv (B, 9), with the optional projection."""
        with self.timer("conversion"):
            if self.options.nullspace_projection:
                grad_twist = palm_point_nullspace(grad_twist, self.cond.normalizer.to_matrix(v).double(),
                                                  self.palm_point)
            g = twist_to_vector_gradient(grad_twist, v, self.cond.normalizer)
            # A degenerate 6-D rotation (Gram-Schmidt of near-parallel vectors) has no finite
            # gradient: such candidates get no guidance in this step rather than NaNs.
            g = torch.where(torch.isfinite(g).all(dim=-1, keepdim=True), g, torch.zeros_like(g))
            return clip_norm(g, self.options.gradient_clip)

    def pose_step(self, grad_twist: torch.Tensor, v: torch.Tensor, step: int | None = None) -> torch.Tensor:
        """Twist gradient at the poses of v -> the descent step in metric pose units
        (pose_gradient.guidance_pose_step), as a change of the normalized vectors (B, 9), with
        the clips of denoising step `step` (None: after the fit; options.translation_clip and
        rotation_clip)."""
        o = self.options
        with self.timer("conversion"):
            if o.nullspace_projection:
                T = self.cond.normalizer.to_matrix(v).double()
                grad_twist = palm_point_nullspace(grad_twist, T, self.palm_point)
            pose_step = _compiled_pose_step if o.compile_constraints else guidance_pose_step
            return pose_step(grad_twist, v, self.cond.normalizer.centroid, self.cond.normalizer.scale,
                             o.pose_step_gain, o.guidance_length, o.translation_clip(step), o.rotation_clip(step),
                             o.guidance_pivot == "object")

    # ---- the shared evaluation protocol -------------------------------------------------
    def reach_ok(self, val: ArmValue) -> torch.Tensor:
        """The IK verdict: q* inside the limits and FK(q*) within reach_tol_m / reach_tol_rad of the pose."""
        o = self.options
        return val.within_limits & (val.reach_error_m <= o.reach_tol_m) & (val.reach_error_rad <= o.reach_tol_rad)

    def feasible(self, val: ArmValue) -> torch.Tensor:
        """The sphere / IK verdict: reached within tolerance inside the limits, spheres clear (of the
        scene, and with self_collision of each other)."""
        clear = val.clearance > 0
        if val.self_clearance is not None:
            clear = clear & (val.self_clearance > 0)
        return self.reach_ok(val) & clear

    def _keeps_feasibility(self, x_new, q_new, x_old, q_old, lam, poses=None, collides=None
                           ) -> tuple[torch.Tensor, ArmValue]:
        """Both versions of each of B candidates in one evaluation (poses: both versions' poses where
        the caller has them) -> (keep (B,), the evaluation of the 2B): keep the new version unless it
        turns a feasible old one infeasible, by the sphere / IK verdict, or with `collides` by the
        IK verdict and that collision verdict. For tens of candidates the evaluation's cost is per call."""
        B = x_new.shape[0]
        both = self.evaluate(torch.cat([x_new, x_old]), lam.repeat(2), gradient=False, all_on=True,
                             hand_joints=torch.cat([q_new, q_old]), poses=poses)
        if collides is None:
            feasible = self.feasible(both)
        else:
            hands = torch.cat([q_new, q_old]).detach().double().cpu().numpy()
            clear = ~torch.as_tensor(collides(both.q.detach().cpu().numpy(), hands))
            feasible = self.reach_ok(both) & clear
        return feasible[:B] | ~feasible[B:], both

    def finish(self, method: str, x0: torch.Tensor, seed: int, history: dict | None = None,
               collides=None, after_fit=None) -> SampleResult:
        """Joints, scores, q* = argmin f over the IK set (all constraints, lambda_c = lambda_c_init).
        collides: the collision verdict of the fit rule (ArmAwareSampler.sample); None: the spheres'.
        after_fit: None, or (fitted vectors, fitted hand joints) -> vectors, applied to the fit's
        result (denoising.guidance_after_fit); refit_after_guidance then fits the moved poses once
        more, from the regressor's joints as the first fit."""
        o = self.options
        x0 = x0.detach()
        joints = self.hand_joints(x0)
        lam = torch.full((x0.shape[0],), self.evaluation_lambda_c(), dtype=torch.float64)
        X = self.poses(x0)
        if o.fit_to_cloud and self.sampler.cloud_fit is not None:
            def fit(poses: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
                """The cloud fit of wrist poses from the regressor's joints -> (vectors, hand joints)."""
                with self.timer("cloud_fit"):
                    fitted = self.sampler.cloud_fit.fit(poses, joints, self.cond.points)
                    return (self.cond.normalizer.to_vector(fitted.wrist_poses).to(x0.dtype),
                            fitted.joints.to(joints.dtype))

            x_fit, q_fit = fit(X)
            if after_fit is not None:
                with self.timer("guidance_after_fit"):
                    x_fit = after_fit(x_fit, q_fit)
                if o.refit_after_guidance:
                    x_re, q_re = fit(self.poses(x_fit))
                    if o.refit_keeps_feasibility:
                        keep, _ = self._keeps_feasibility(x_re, q_re, x_fit, q_fit, lam)
                        x_re = torch.where(keep[:, None], x_re, x_fit)
                        q_re = torch.where(keep[:, None], q_re, q_fit)
                    x_fit, q_fit = x_re, q_re
            X_fit = self.poses(x_fit)
            if o.fit_keeps_feasibility:
                # The fit knows the cloud, not the scene: a backoff or a closing finger can reach an
                # obstacle. Kept unless it turns a feasible grasp (IK verdict, and the sphere model's
                # or `collides`) infeasible.
                B = x0.shape[0]
                keep, both = self._keeps_feasibility(x_fit, q_fit, x0, joints, lam, poses=torch.cat([X_fit, X]),
                                                     collides=collides)
                val_fit, val_raw = rows_of(both, slice(0, B)), rows_of(both, slice(B, 2 * B))
                x0 = torch.where(keep[:, None], x_fit, x0)
                joints = torch.where(keep[:, None], q_fit, joints)
                X = torch.where(keep[:, None, None], X_fit, X)
                val = _select(keep, val_fit, val_raw)
            else:
                val = self.evaluate(x_fit, lam, gradient=False, all_on=True, hand_joints=q_fit, poses=X_fit)
                x0, joints, X = x_fit, q_fit, X_fit
        else:
            val = self.evaluate(x0, lam, gradient=False, all_on=True, hand_joints=joints, poses=X)
        with self.timer("evaluator"), torch.inference_mode():
            scores = self.model.evaluator.probability(x0, joints, self.cond.feature)
        reach_ok = self.reach_ok(val)
        colli_ok = val.clearance > 0
        arm = self.constraints.arm

        def np_(t):
            return t.detach().cpu().numpy()

        return SampleResult(
            method=method,
            wrist_poses=np_(X),
            hand_joints=np_(joints.double()),
            arm_joints=np_(val.q),
            ik_branch=np_(val.branch),
            scores=np_(scores.double()),
            f=np_(val.f),
            f_reach=np_(val.f_reach),
            f_colli=np_(val.f_colli),
            f_joint=np_(val.f_joint),
            min_clearance=np_(val.clearance),
            reach_error_m=np_(val.reach_error_m),
            reach_error_rad=np_(val.reach_error_rad),
            within_limits=np_(val.within_limits),
            reach_feasible=np_(reach_ok),
            collision_free=np_(colli_ok),
            feasible=np_(reach_ok & colli_ok),
            pose_vectors=np_(x0.double()),
            history={k: np.stack(v) if isinstance(v, list) else v for k, v in (history or {}).items()},
            timings=dict(self.timer.seconds),
            seed=int(seed),
            hand_joint_names=list(arm.config.get("hand", {}).get("joint_names", [])),
            arm_joint_names=list(arm.joint_names),
        )


def rows_of(value: ArmValue, rows: slice | torch.Tensor) -> ArmValue:
    """The candidates `rows` (a slice or indices) of an evaluation."""
    return ArmValue(**{f.name: None if (x := getattr(value, f.name)) is None else x[rows]
                       for f in dataclasses.fields(ArmValue)})


def _select(mask: torch.Tensor, a: ArmValue, b: ArmValue) -> ArmValue:
    """Per candidate: a's values where mask, b's elsewhere."""
    def pick(x, y):
        if x is None or y is None:
            return None
        m = mask.view(-1, *([1] * (x.dim() - 1)))
        return torch.where(m, x, y)
    return ArmValue(**{f.name: pick(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(ArmValue)})


class History:
    """Per-step constraint losses at q* for the case-study plot."""

    KEYS = ("f_reach", "f_colli", "f_joint", "clearance", "lambda_c", "grad_norm")

    def __init__(self):
        self.data: dict[str, list] = {k: [] for k in self.KEYS}
        self.data["timestep"] = []

    def add(self, timestep: int, value: ArmValue, lambda_c: torch.Tensor, grad: torch.Tensor | None):
        self.data["timestep"].append(np.int64(timestep))
        for k in ("f_reach", "f_colli", "f_joint", "clearance"):
            self.data[k].append(getattr(value, k).detach().cpu().numpy())
        self.data["lambda_c"].append(lambda_c.detach().cpu().numpy().astype(np.float64))
        gn = grad.norm(dim=-1) if grad is not None else torch.zeros(lambda_c.shape[0])
        self.data["grad_norm"].append(gn.detach().cpu().numpy().astype(np.float64))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.stack(v) for k, v in self.data.items() if v}
