"""The pipeline's answer: ranked grasps as batched numpy arrays (no ROS types)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RankedGrasps:
    """B grasps, best first. Poses are in the arm's base frame."""

    wrist_poses: np.ndarray      # (B, 4, 4) pose of the hand's base frame
    hand_joints: np.ndarray      # (B, H) rad
    arm_joints: np.ndarray       # (B, A) rad, the chosen IK configuration q*
    scores: np.ndarray           # (B,) evaluator success probability
    min_clearance: np.ndarray    # (B,) m, signed
    reach_error_m: np.ndarray    # (B,)
    reach_error_rad: np.ndarray  # (B,)
    joint_distance: np.ndarray   # (B,) 0.5 * ||q* - q_ref||^2
    feasible: np.ndarray         # (B,) bool
    ik_branch: np.ndarray        # (B,) int
    hand_joint_names: list[str]
    arm_joint_names: list[str]
    candidates: int = 0          # candidates sampled before ranking
    arm_link_positions: np.ndarray | None = None  # (B, L, 3) link origins of q*, for visualization
    num_feasible_total: int | None = None  # feasible among all candidates (not only the returned ones)
    self_collision: np.ndarray | None = None  # (B,) bool: the robot collides with itself at q* (then infeasible)
    num_self_colliding_total: int | None = None  # candidates feasible but for a self-collision

    @property
    def num_feasible(self) -> int:
        """Feasible candidates among all sampled (falls back to the returned ones)."""
        if self.num_feasible_total is not None:
            return self.num_feasible_total
        return int(np.count_nonzero(self.feasible))

    def __len__(self) -> int:
        return int(self.wrist_poses.shape[0])

    def __post_init__(self) -> None:
        n = self.wrist_poses.shape[0]
        for name in ("hand_joints", "arm_joints", "scores", "min_clearance", "reach_error_m", "reach_error_rad",
                     "joint_distance", "feasible", "ik_branch"):
            if getattr(self, name).shape[0] != n:
                raise ValueError(f"RankedGrasps.{name} has {getattr(self, name).shape[0]} rows, expected {n}")
        if self.self_collision is not None and self.self_collision.shape[0] != n:
            raise ValueError(f"RankedGrasps.self_collision has {self.self_collision.shape[0]} rows, expected {n}")
