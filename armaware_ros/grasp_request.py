"""A grasp request in plain numpy, as the node hands it to the pipeline."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armaware_ros.scene.scene import Obstacle

METHODS = ("guided", "rejection", "projected", "refine")
# The scene verdict of a grasp's feasibility (armaware_ros.pipeline): the robot's collision meshes
# in MuJoCo (as the benchmark's CFR), or the guidance's sphere model.
COLLISION_CHECKS = ("meshes", "spheres")


@dataclass
class GraspRequest:
    points_base: np.ndarray             # (N, 3) object cloud in the arm's base frame
    num_grasps: int = 10
    num_candidates: int = 40
    method: str = "guided"
    use_joint_proximity: bool = False
    q_reference: np.ndarray | None = None  # (dof,) reference for joint proximity / distance
    extra_obstacles: list[Obstacle] = field(default_factory=list)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method '{self.method}'; expected one of {METHODS}")
        if self.num_grasps < 1:
            raise ValueError(f"num_grasps must be at least 1, got {self.num_grasps}")
        if self.num_candidates < self.num_grasps:
            raise ValueError(f"num_candidates ({self.num_candidates}) must be at least num_grasps "
                             f"({self.num_grasps})")
