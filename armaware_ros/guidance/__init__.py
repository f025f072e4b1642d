"""Arm-aware guided sampling (paper Algorithm 1) and the baselines RS, PD, PSR.

Entry point: `ArmAwareSampler(model, arm, scene).sample(cloud_base, q_cur, num_candidates,
seed, method)` or `sample(method, model, cloud_base, arm, scene, ...)`; see guided_sampler.py.
"""

from armaware_ros.guidance.guided_sampler import METHODS, ArmAwareSampler, canonical_method, sample
from armaware_ros.guidance.options import SamplerOptions, load_sampler_options
from armaware_ros.guidance.result import SampleResult

__all__ = [
    "METHODS",
    "ArmAwareSampler",
    "SampleResult",
    "SamplerOptions",
    "canonical_method",
    "load_sampler_options",
    "sample",
]
