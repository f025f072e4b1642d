"""Options of the arm-aware sampler and its baselines, with defaults from config/sampler.yaml.

    opts = load_sampler_options()                      # config/sampler.yaml
    opts = load_sampler_options(kappa=50.0)            # with overrides
    opts = opts.replace(use_collision=False)           # a "w/o collision" ablation

Every field is documented in config/sampler.yaml. Unknown keys and out-of-range values
raise ValueError naming the key.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from armaware_ros.kinematics.config_paths import config_dir
from armaware_ros.kinematics.ik_solutions import IK_ORDERS

GRADIENT_AT = ("x0", "xt")
GUIDANCE_SPACE = ("vector", "pose")
APPLY_AT = ("xt", "x0")
STEP_SCHEDULE = ("beta", "constant")
GUIDANCE_PIVOT = ("wrist", "object")
RECURRENCE_NOISE = ("fresh", "predicted")
START_NOISE_POOL = ("candidate", "shared")


@dataclass(frozen=True)
class SamplerOptions:
    num_inference_steps: int = 10
    num_ik_solutions: int | None = None
    ik_order: str = "solver"
    gradient_at: str = "x0"
    nullspace_projection: bool = False
    gradient_clip: float | None = 1.0
    guidance_space: str = "pose"
    pose_step_gain: float = 5e-4
    guidance_length: float = 0.1
    max_step_m: float | None = 0.001
    max_step_m_after_fit: float | None = None
    max_step_rad: float | None = 0.2
    max_step_rad_end: float | None = None
    step_schedule: str = "constant"
    guidance_pivot: str = "object"
    guided_steps: int | None = None
    unguided_final_steps: int = 0
    unguided_first_fraction: float = 0.0
    guidance_iterations: int = 5
    iterations_until_feasible: bool = False
    self_recurrence: int = 0
    self_recurrence_steps: int | None = None
    self_recurrence_noise: str = "fresh"
    branch_per_step: bool = False
    start_noise_choices: int = 1
    start_noise_steps: int | None = None
    start_noise_inference_steps: int | None = None
    start_noise_pool: str = "candidate"
    start_noise_evaluator: float = 0.0
    baseline_start_noise_choices: int = 1
    evaluator_guidance: float = 0.0
    evaluator_guidance_after_fit: float | None = None
    apply_at: str = "x0"
    lambda_c_init: float = 30.0
    eta_lambda: float = 300.0
    alpha: float = 0.7
    kappa: float = 100.0
    lambda_s: float = 1.0
    lambda_q: float = 0.05
    rotation_weight: float = 0.1
    use_reach: bool = True
    use_collision: bool = True
    use_joint: bool = True
    self_collision: bool = False
    self_collision_gradient: bool = True
    self_collision_margin: float = 0.0
    hand_spheres: bool = True
    compile_constraints: bool = False
    fit_to_cloud: bool = True
    fit_keeps_feasibility: bool = False
    guidance_after_fit: int = 5
    reach_steps_after_fit: int = 0
    reach_stop_alternating: bool = False
    refit_after_guidance: bool = False
    refit_keeps_feasibility: bool = False
    reach_tol_m: float = 0.005
    reach_tol_rad: float = 0.02
    pd_joint_samples: int = 8
    pd_iterations: int = 3
    psr_iterations: int = 20
    psr_step: float = 0.05

    def __post_init__(self):
        def need(cond: bool, key: str, what: str):
            if not cond:
                raise ValueError(f"sampler option {key} = {getattr(self, key)!r}: {what}")

        need(self.num_inference_steps >= 1, "num_inference_steps", "must be >= 1")
        need(self.num_ik_solutions is None or self.num_ik_solutions >= 1, "num_ik_solutions", "must be >= 1 or null")
        need(self.ik_order in IK_ORDERS, "ik_order", f"must be one of {IK_ORDERS}")
        need(self.gradient_at in GRADIENT_AT, "gradient_at", f"must be one of {GRADIENT_AT}")
        need(self.gradient_clip is None or self.gradient_clip > 0, "gradient_clip", "must be > 0 or null")
        need(self.guidance_space in GUIDANCE_SPACE, "guidance_space", f"must be one of {GUIDANCE_SPACE}")
        need(self.guidance_after_fit >= 0, "guidance_after_fit", "must be >= 0")
        need(self.reach_steps_after_fit >= 0, "reach_steps_after_fit", "must be >= 0")
        need(self.pose_step_gain > 0, "pose_step_gain", "must be > 0")
        need(self.guidance_length > 0, "guidance_length", "must be > 0")
        need(self.max_step_m is None or self.max_step_m > 0, "max_step_m", "must be > 0 or null")
        need(self.max_step_m_after_fit is None or self.max_step_m_after_fit > 0, "max_step_m_after_fit",
             "must be > 0 or null")
        need(self.max_step_rad is None or self.max_step_rad > 0, "max_step_rad", "must be > 0 or null")
        need(self.max_step_rad_end is None or self.max_step_rad_end > 0, "max_step_rad_end", "must be > 0 or null")
        need(self.max_step_rad_end is None or self.max_step_rad is not None, "max_step_rad_end",
             "needs a max_step_rad to start from")
        need(self.step_schedule in STEP_SCHEDULE, "step_schedule", f"must be one of {STEP_SCHEDULE}")
        need(self.guidance_pivot in GUIDANCE_PIVOT, "guidance_pivot", f"must be one of {GUIDANCE_PIVOT}")
        need(self.guided_steps is None or self.guided_steps >= 0, "guided_steps", "must be >= 0 or null")
        need(self.unguided_final_steps >= 0, "unguided_final_steps", "must be >= 0")
        need(0.0 <= self.unguided_first_fraction < 1.0, "unguided_first_fraction", "must lie in [0, 1)")
        need(self.guidance_iterations >= 1, "guidance_iterations", "must be >= 1")
        need(self.self_recurrence >= 0, "self_recurrence", "must be >= 0")
        need(self.self_recurrence_steps is None or self.self_recurrence_steps >= 0, "self_recurrence_steps",
             "must be >= 0 or null")
        need(self.self_recurrence_noise in RECURRENCE_NOISE, "self_recurrence_noise",
             f"must be one of {RECURRENCE_NOISE}")
        need(self.start_noise_choices >= 1, "start_noise_choices", "must be >= 1")
        need(self.baseline_start_noise_choices >= 1, "baseline_start_noise_choices", "must be >= 1")
        need(self.start_noise_evaluator >= 0, "start_noise_evaluator", "must be >= 0")
        need(self.start_noise_pool in START_NOISE_POOL, "start_noise_pool", f"must be one of {START_NOISE_POOL}")
        need(self.start_noise_steps is None or 1 <= self.start_noise_steps <= self.num_inference_steps,
             "start_noise_steps", "must lie in [1, num_inference_steps] or be null (all steps)")
        need(self.start_noise_inference_steps is None or self.start_noise_inference_steps >= 1,
             "start_noise_inference_steps", "must be >= 1 or null (the sampler's schedule)")
        need(self.start_noise_inference_steps is None or self.start_noise_steps is None,
             "start_noise_inference_steps", "takes the choice's own schedule to the end: leave start_noise_steps null")
        need(self.evaluator_guidance >= 0, "evaluator_guidance", "must be >= 0")
        need(self.evaluator_guidance_after_fit is None or self.evaluator_guidance_after_fit >= 0,
             "evaluator_guidance_after_fit", "must be >= 0 or null")
        need(self.apply_at in APPLY_AT, "apply_at", f"must be one of {APPLY_AT}")
        need(self.lambda_c_init >= 0, "lambda_c_init", "must be >= 0")
        need(self.eta_lambda >= 0, "eta_lambda", "must be >= 0")
        need(0.0 <= self.alpha <= 1.0, "alpha", "must lie in [0, 1]")
        need(self.kappa > 0, "kappa", "must be > 0")
        need(self.lambda_s >= 0, "lambda_s", "must be >= 0")
        need(self.lambda_q >= 0, "lambda_q", "must be >= 0")
        need(self.rotation_weight > 0, "rotation_weight", "must be > 0")
        need(self.reach_tol_m > 0 and self.reach_tol_rad > 0, "reach_tol_m", "tolerances must be > 0")
        need(self.pd_joint_samples >= 1, "pd_joint_samples", "must be >= 1")
        need(self.pd_iterations >= 1, "pd_iterations", "must be >= 1")
        need(self.psr_iterations >= 0, "psr_iterations", "must be >= 0")
        need(self.psr_step > 0, "psr_step", "must be > 0")

    def translation_clip(self, step: int | None = None) -> float | None:
        """The pose step's translation clip (m): max_step_m at every denoising step; step None (the
        guidance after the fit): max_step_m_after_fit where it is set."""
        if step is None and self.max_step_m_after_fit is not None:
            return self.max_step_m_after_fit
        return self.max_step_m

    def rotation_clip(self, step: int | None = None) -> float | None:
        """The pose step's rotation clip (rad) at denoising step `step` (0 = the first of
        num_inference_steps): max_step_rad, or from max_step_rad at the first step linearly to
        max_step_rad_end at the last; step None (the guidance after the fit): the last value."""
        if self.max_step_rad_end is None:
            return self.max_step_rad
        if step is None or self.num_inference_steps == 1:
            return self.max_step_rad_end
        w = step / (self.num_inference_steps - 1)
        return (1 - w) * self.max_step_rad + w * self.max_step_rad_end

    def start_noise_choices_for(self, method: str) -> int:
        """How many start noises each candidate of `method` chooses from: start_noise_choices for
        the guided sampler, baseline_start_noise_choices for RS, PD and PSR (the control for what
        the choice alone buys; 1, plain RS, by default)."""
        return self.start_noise_choices if method == "guided" else self.baseline_start_noise_choices

    def evaluator_weight(self, after_fit: bool) -> float:
        """The weight of the evaluator term in g: evaluator_guidance while denoising; after the fit
        evaluator_guidance_after_fit where it is set."""
        if after_fit and self.evaluator_guidance_after_fit is not None:
            return self.evaluator_guidance_after_fit
        return self.evaluator_guidance

    def guides_step(self, step: int) -> bool:
        """Whether denoising step `step` (0 = the first of num_inference_steps) is guided:
        after the first unguided_first_steps(), within the first guided_steps and before the last
        unguided_final_steps."""
        return (step >= self.unguided_first_steps() and (self.guided_steps is None or step < self.guided_steps)
                and step < self.num_inference_steps - self.unguided_final_steps)

    def unguided_first_steps(self) -> int:
        """How many of the first denoising steps are left unguided: unguided_first_fraction of
        num_inference_steps, rounded down (10 steps at 0.4: 4; the fast mode's 5: 2), so that a
        shorter schedule keeps guided steps at the same noise levels."""
        return math.floor(self.unguided_first_fraction * self.num_inference_steps + 1e-9)

    def recurrences(self, step: int) -> int:
        """How many times guided denoising step `step` is taken again from a re-noised result
        (self_recurrence within the first self_recurrence_steps, 0 at unguided steps)."""
        limit = self.self_recurrence_steps
        if not self.guides_step(step) or (limit is not None and step >= limit):
            return 0
        return self.self_recurrence

    def replace(self, **changes) -> SamplerOptions:
        _check_keys(changes, "override")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _check_keys(d: dict, where: str) -> None:
    known = {f.name for f in dataclasses.fields(SamplerOptions)}
    unknown = sorted(set(d) - known)
    if unknown:
        raise ValueError(f"unknown sampler option(s) in {where}: {unknown}; known: {sorted(known)}")


def default_options_path() -> Path:
    return config_dir() / "sampler.yaml"


def load_sampler_options(path: str | Path | None = None, arm: str | None = None, **overrides) -> SamplerOptions:
    """Options from a YAML file (default config/sampler.yaml), then the file's `arms` entry for
    `arm` (per-arm settings, e.g. arms: {ur5: {max_step_rad: 0.5}}), then keyword overrides."""
    path = Path(path) if path is not None else default_options_path()
    if not path.is_file():
        raise FileNotFoundError(f"sampler options file does not exist: {path}")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"sampler options file {path} is not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ValueError(f"sampler options file {path}: expected a mapping at the top level")
    per_arm = raw.pop("arms", None) or {}
    if not isinstance(per_arm, dict) or not all(isinstance(v, dict) for v in per_arm.values()):
        raise ValueError(f"sampler options file {path}: 'arms' must map arm names to mappings of options")
    _check_keys(raw, str(path))
    for name, entry in per_arm.items():
        _check_keys(entry, f"{path}, arms.{name}")
    _check_keys(overrides, "overrides")
    return SamplerOptions(**{**raw, **per_arm.get(arm, {}), **overrides})
