"""The per-request sampling settings (armaware_ros.sampling_settings): one table for
GraspPipeline.generate and grasp_server's parameters. The settings' effect on the grasps is checked
in test_robot_collision.py (test_the_start_noise_choice_and_the_guided_steps_are_set_per_request)."""

from __future__ import annotations

import dataclasses

import pytest

from armaware_ros.guidance.options import SamplerOptions, load_sampler_options
from armaware_ros.nodes.grasp_server import PARAMETERS
from armaware_ros.sampling_settings import SAMPLING_SETTINGS, sampler_overrides


def test_every_setting_overrides_a_sampler_option():
    fields = {f.name for f in dataclasses.fields(SamplerOptions)}
    assert {s.option for s in SAMPLING_SETTINGS.values()} <= fields


def test_the_server_parameters_keep_sampler_yaml_but_the_fit_rule():
    """Every setting is a grasp_server parameter, and its default keeps sampler.yaml's value for the
    arm, except fit_keeps_feasibility, which the server turns on (docs/service.md)."""
    defaults = {name: PARAMETERS["ddim_steps" if name == "steps" else name][0] for name in SAMPLING_SETTINGS}
    options = load_sampler_options(arm="ur5")
    changed = {field: value for field, value in sampler_overrides(defaults).items()
               if getattr(options, field) != value}
    assert changed == {"fit_keeps_feasibility": True}


def test_keep_values_and_overrides():
    assert sampler_overrides({"lambda_c": -1.0, "guidance_iterations": 0, "start_noise_pool": "", "steps": 0,
                              "iterations_until_feasible": -1, "compile_constraints": None}) == {}
    assert sampler_overrides({"lambda_c": 0.0, "guidance_iterations": 3, "iterations_until_feasible": 0,
                              "fit_to_cloud": False, "steps": 5}) == {
        "lambda_c_init": 0.0, "guidance_iterations": 3, "iterations_until_feasible": False,
        "fit_to_cloud": False, "num_inference_steps": 5}
    assert sampler_overrides({"iterations_until_feasible": True}) == {"iterations_until_feasible": True}


def test_an_unknown_setting_is_named():
    with pytest.raises(TypeError, match="guidance_iteration'"):
        sampler_overrides({"guidance_iteration": 2})
