"""SampleResult: what every sampling method (guided, RS, PD, PSR) returns, batched numpy."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class SampleResult:
    """B candidates for one cloud, in the order they were sampled (not ranked).

    Poses are in the arm's base frame. q* is the IK solution with the lowest f (the
    evaluation protocol shared by all methods, paper Sec. IV); the verdicts here are the
    sphere / IK model's (the MuJoCo verdicts live in armaware_ros.evaluation).
    """

    method: str
    wrist_poses: np.ndarray  # (B, 4, 4) hand base frame in the arm base frame
    hand_joints: np.ndarray  # (B, h) rad, predicted by the model's joint regressor
    arm_joints: np.ndarray  # (B, n) rad, q*
    ik_branch: np.ndarray  # (B,) int, the solver's index of q*'s IK branch (whatever ik_order)
    scores: np.ndarray  # (B,) evaluator success probability
    f: np.ndarray  # (B,) f(x, q*) with the evaluation weights
    f_reach: np.ndarray  # (B,)
    f_colli: np.ndarray  # (B,)
    f_joint: np.ndarray  # (B,) 1/2 |q* - q_cur|^2 (0 without q_cur)
    min_clearance: np.ndarray  # (B,) m, signed: smallest sphere clearance (arm at q*, hand at x)
    reach_error_m: np.ndarray  # (B,)
    reach_error_rad: np.ndarray  # (B,)
    within_limits: np.ndarray  # (B,) bool
    reach_feasible: np.ndarray  # (B,) bool: within limits and reach errors within tolerance
    collision_free: np.ndarray  # (B,) bool: min_clearance > 0 (sphere model)
    feasible: np.ndarray  # (B,) bool: both
    pose_vectors: np.ndarray  # (B, 9) final normalized diffusion vectors
    history: dict[str, np.ndarray] = field(default_factory=dict)  # per step (T_N, B): see below
    timings: dict[str, float] = field(default_factory=dict)  # seconds per component
    seed: int = 0
    hand_joint_names: list[str] = field(default_factory=list)
    arm_joint_names: list[str] = field(default_factory=list)

    # history keys (when recorded): "f_reach", "f_colli", "f_joint", "clearance", "lambda_c",
    # "grad_norm" at the pose the constraints were evaluated on in each step (x0_hat by default),
    # and "timestep" (T_N,).

    def __len__(self) -> int:
        return int(self.wrist_poses.shape[0])

    @property
    def feasible_rate(self) -> float:
        return float(self.feasible.mean()) if len(self) else 0.0

    def take(self, index) -> SampleResult:
        """A SampleResult of the selected rows (index: bool mask or integer array)."""
        idx = np.asarray(index)
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == len(self):
                out[name] = value[idx]
            elif name == "history":
                out[name] = {k: (v[:, idx] if v.ndim == 2 else v) for k, v in value.items()}
            else:
                out[name] = value
        return SampleResult(**out)
