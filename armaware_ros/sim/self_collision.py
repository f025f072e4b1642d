"""Does the robot collide with itself at a configuration? Judged on its own collision meshes (MuJoCo).

The paper's constraints, and so the guidance and its sphere model, know the arm against the
environment only: a grasp can end at a q* whose hand or wrist is folded into the forearm (UR5
branches with wrist 1 turned back). Such a grasp cannot be executed, however clear of the scene
it is. This check runs the robot alone, without obstacles (bench/self_collision.py measures how
often it happens): one MuJoCo collision pass per configuration, about 26 us.
"""

from __future__ import annotations

import numpy as np

from armaware_ros.scene.scene import Scene
from armaware_ros.sim.robot_world import RobotWorld


class SelfCollisionCheck:
    """tolerance (m): contacts shallower than this are ignored; MuJoCo collides meshes by their
    convex hulls, which bulge a few mm beyond the links where they nearly touch. Contacts among
    the hand's own bodies (finger on finger) are the hand's business and not counted."""

    def __init__(self, arm, tolerance: float = 0.002):
        self.world = RobotWorld(arm, Scene([], name="robot only"))
        self.tolerance = tolerance

    def pairs(self, arm_joints, hand_joints=None) -> set[tuple[str, str]]:
        """The robot body pairs in contact at one configuration (n,), hand joints (h,) or None (open)."""
        self.world.set_configuration(arm_joints, hand_joints)
        return {(a, b) for a, b, dist in self.world.self_contacts() if dist < -self.tolerance}

    def colliding(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None) -> np.ndarray:
        """(B, n) arm configurations with (B, h) hand joints (None: the open hand) -> (B,) bool."""
        arm_joints = np.asarray(arm_joints, dtype=np.float64)
        if arm_joints.ndim != 2 or arm_joints.shape[1] != len(self.world.arm.joint_names):
            raise ValueError(f"arm joints must be (B, {len(self.world.arm.joint_names)}), got {arm_joints.shape}")
        hands = [None] * len(arm_joints) if hand_joints is None else np.asarray(hand_joints, dtype=np.float64)
        if hand_joints is not None and len(hands) != len(arm_joints):
            raise ValueError(f"{len(hands)} hand configurations for {len(arm_joints)} arm configurations")
        return np.array([bool(self.pairs(q, h)) for q, h in zip(arm_joints, hands, strict=True)], dtype=bool)
