"""The arm-agnostic grasp model: encoder, wrist-pose diffusion (DDIM), joints, evaluator."""

from armaware_ros.model.grasp_model import GraspModel, GraspModelConfig
from armaware_ros.model.normalization import PoseNormalizer
from armaware_ros.model.sampler import CloudConditioning, CloudError, GraspSampler, GraspSamples
from armaware_ros.model.scheduler import DDIMScheduler, DDIMStepOutput
from armaware_ros.model.weights import GraspModelWeightsError, load_grasp_model, save_grasp_model

__all__ = [
    "CloudConditioning",
    "CloudError",
    "DDIMScheduler",
    "DDIMStepOutput",
    "GraspModel",
    "GraspModelConfig",
    "GraspModelWeightsError",
    "GraspSampler",
    "GraspSamples",
    "PoseNormalizer",
    "load_grasp_model",
    "save_grasp_model",
]
