"""The two MuJoCo judges of the metrics (DESIGN.md, "Metrics"):

- CollisionJudge: the arm in q* and the hand with its joints, on the robot's own collision
  meshes (armaware_ros.sim.robot_world: arm URDF meshes, hand URDF primitives), against the
  scene's obstacles (support surfaces included, the object not in the world at all). A
  grasp is collision feasible when no robot geom penetrates an obstacle (contact distance
  < -tolerance, tolerance 0 by default). The hand rides on the flange, so it sits at
  FK(q*) o mount, which is x itself for every reach-feasible grasp (error <= 5 mm).
  MuJoCo collides meshes by their convex hulls.
- GraspJudge: the grasp execution check (armaware_ros.sim.grasp_check), the same check
  that labels the training data, with the wrist pose expressed in the object's table frame.
"""

from __future__ import annotations

import numpy as np

from armaware_ros.data.objects import ObjectEntry, convex_parts
from armaware_ros.geometry.pose_vector import matrix_to_pose7
from armaware_ros.scene.scene import Scene
from armaware_ros.sim.grasp_check import GraspCheck
from armaware_ros.sim.hand_model import HandModel
from armaware_ros.sim.robot_world import RobotWorld


class CollisionJudge:
    def __init__(self, arm, scene: Scene, hand: HandModel | None = None, tolerance: float = 0.0):
        self.world = RobotWorld(arm, scene, hand=hand)
        self.tolerance = tolerance

    def collision_free(self, arm_joints: np.ndarray, hand_joints: np.ndarray) -> np.ndarray:
        """(B, n), (B, h) -> (B,) bool."""
        return np.array([not self.world.in_collision(q, h, self.tolerance)
                         for q, h in zip(arm_joints, hand_joints, strict=True)], dtype=bool)


class GraspJudge:
    """Execution check for the grasps of one placed object."""

    def __init__(self, check: GraspCheck | None = None):
        self.check = check or GraspCheck()
        self._worlds: dict[str, object] = {}

    def world(self, entry: ObjectEntry):
        if entry.id not in self._worlds:
            self._worlds.clear()  # one object at a time: worlds are large
            self._worlds[entry.id] = self.check.make_world(convex_parts(entry))
        return self._worlds[entry.id]

    def success(self, entry: ObjectEntry, object_in_base: np.ndarray, wrist_poses: np.ndarray,
                hand_joints: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """Wrist poses (B, 4, 4) in the arm's base frame -> success (B,), reasons."""
        import torch

        world = self.world(entry)
        table = np.linalg.inv(object_in_base) @ wrist_poses
        pose7 = matrix_to_pose7(torch.as_tensor(table)).numpy()
        ok, why = [], []
        for p, j in zip(pose7, hand_joints, strict=True):
            res = self.check.check(world, p, j)
            ok.append(res.success)
            why.append(res.reason)
        return np.array(ok, dtype=bool), why
