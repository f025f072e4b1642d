"""The per-request sampling settings of GraspPipeline.generate, in one table.

grasp_server passes its parameters of the same names (`ddim_steps` for `steps`) to every request, so a
setting's "keep" values are also the parameter's default: each keeps config/sampler.yaml's value for
the server's arm. Any other value overrides the SamplerOptions field the table names, which checks it
(SamplerOptions rejects a value out of range, naming it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class SamplingSetting:
    option: str  # the SamplerOptions field it overrides
    cast: type  # int, float, bool or str
    keeps: Callable[[object], bool]  # whether a value (never None: None always keeps) keeps sampler.yaml's

    def override(self, value) -> tuple[str, object] | None:
        """(field, value) for SamplerOptions, or None where `value` keeps sampler.yaml's."""
        if value is None or self.keeps(value):
            return None
        return self.option, self.cast(value)


def _below(bound: float) -> Callable[[object], bool]:
    return lambda value: value < bound


def _empty(value) -> bool:
    return not value


def _never(value) -> bool:
    return False


SAMPLING_SETTINGS: dict[str, SamplingSetting] = {
    "steps": SamplingSetting("num_inference_steps", int, _empty),  # 0: sampler.yaml's
    "lambda_c": SamplingSetting("lambda_c_init", float, _below(0)),
    "lambda_s": SamplingSetting("lambda_s", float, _below(0)),
    "guidance_iterations": SamplingSetting("guidance_iterations", int, _below(1)),
    "guidance_after_fit": SamplingSetting("guidance_after_fit", int, _below(0)),
    "reach_steps_after_fit": SamplingSetting("reach_steps_after_fit", int, _below(0)),
    "start_noise_choices": SamplingSetting("start_noise_choices", int, _below(1)),
    "start_noise_pool": SamplingSetting("start_noise_pool", str, _empty),
    "start_noise_evaluator": SamplingSetting("start_noise_evaluator", float, _below(0)),
    "unguided_first_fraction": SamplingSetting("unguided_first_fraction", float, _below(0)),
    # grasp_server's -1 / 0 / 1, or a bool
    "iterations_until_feasible": SamplingSetting("iterations_until_feasible", bool, _below(0)),
    "compile_constraints": SamplingSetting("compile_constraints", bool, _never),
    "fit_to_cloud": SamplingSetting("fit_to_cloud", bool, _never),
    "fit_keeps_feasibility": SamplingSetting("fit_keeps_feasibility", bool, _never),
}


def sampler_overrides(settings: dict) -> dict:
    """SamplerOptions overrides {field: value} of the settings that do not keep sampler.yaml's.
    A name that is not a setting raises TypeError naming it and listing the settings."""
    unknown = sorted(set(settings) - set(SAMPLING_SETTINGS))
    if unknown:
        raise TypeError(f"unknown sampling setting(s) {unknown}; the settings are {sorted(SAMPLING_SETTINGS)}")
    overrides = (SAMPLING_SETTINGS[name].override(value) for name, value in settings.items())
    return dict(o for o in overrides if o is not None)
