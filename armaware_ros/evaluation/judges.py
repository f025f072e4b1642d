"""The two MuJoCo judges of the metrics (DESIGN.md, "Metrics"):

- CollisionJudge: the arm in q* and the hand with its joints, on the robot's own collision
  meshes (armaware_ros.sim.robot_world: arm URDF meshes, hand URDF primitives), against the
  scene's obstacles (support surfaces included, the object not in the world at all). A
  grasp is collision feasible when no robot geom penetrates an obstacle (contact distance
  < -tolerance, tolerance 0 by default). The hand rides on the flange, so it sits at
  FK(q*) o mount, which is x itself for every reach-feasible grasp (error <= 5 mm).
  MuJoCo collides meshes by their convex hulls. The same pass tells whether the robot
  collides with itself (armaware_ros.sim.robot_collision, the check grasp_server uses):
  reported beside the metrics, not part of CFR, which the issue defines against the obstacles.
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
from armaware_ros.sim.robot_collision import RobotCollisionCheck


class CollisionJudge:
    def __init__(self, arm, scene: Scene, hand: HandModel | None = None, tolerance: float = 0.0):
        self.check = RobotCollisionCheck(arm, scene, obstacle_tolerance=tolerance, hand=hand)

    @property
    def world(self):
        return self.check.world

    def verdicts(self, arm_joints: np.ndarray, hand_joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, n), (B, h) -> collision free against the obstacles (B,), colliding with itself (B,)."""
        hits_obstacle, hits_itself = self.check.verdicts(arm_joints, hand_joints)
        return ~hits_obstacle, hits_itself

    def collision_free(self, arm_joints: np.ndarray, hand_joints: np.ndarray) -> np.ndarray:
        """(B, n), (B, h) -> (B,) bool."""
        return self.verdicts(arm_joints, hand_joints)[0]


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
