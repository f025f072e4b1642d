"""The pipeline's answer: ranked grasps as batched numpy arrays (no ROS types)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def ranked_order(feasible: np.ndarray, scores: np.ndarray, n: int) -> np.ndarray:
    """Indices of the n candidates grasp_server returns, best first: the feasible ones first, each
    group by the evaluator's success probability, highest first (ties keep the sampling order)."""
    return np.lexsort((-np.asarray(scores, dtype=float), ~np.asarray(feasible, dtype=bool)))[:n]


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
    num_unreachable_total: int | None = None  # candidates whose wrist pose the IK does not reach
    # reachable candidates the meshes find in the scene, per "part / obstacle" pair ("hand" for any
    # hand body), most frequent first; None with the sphere verdict
    collision_counts: dict[str, int] | None = None
    num_colliding_total: int | None = None  # reachable candidates in the scene (either verdict)

    @property
    def num_feasible(self) -> int:
        """Feasible candidates among all sampled (falls back to the returned ones)."""
        if self.num_feasible_total is not None:
            return self.num_feasible_total
        return int(np.count_nonzero(self.feasible))

    def infeasibility_summary(self, top: int = 3) -> str:
        """Why candidates are not feasible, in words: how many the IK does not reach, how many it
        reaches with the robot in the scene, and the `top` most frequent part / obstacle pairs
        of those ("" when nothing was counted)."""
        parts = []
        if self.num_unreachable_total:
            parts.append(f"{self.num_unreachable_total} out of reach")
        if self.num_colliding_total:
            text = f"{self.num_colliding_total} reached with the robot in the scene"
            if self.collision_counts:
                pairs = ", ".join(f"{pair} {n}" for pair, n in list(self.collision_counts.items())[:top])
                text += f" (most often {pairs})"
            parts.append(text)
        return "; ".join(parts)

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
