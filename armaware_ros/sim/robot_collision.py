"""Is the robot clear at a configuration? Judged on its own collision meshes (MuJoCo): against
the scene's obstacles and against itself.

The guidance and its feasibility verdict use sphere models, which over-cover the links (by up
to 2 cm on the arm, 1 cm on the hand): on the benchmark a tenth to a third of the guided grasps
that the spheres call colliding are clear on the meshes, and the meshes are what the benchmark's
CFR judges (armaware_ros.evaluation.judges.CollisionJudge, the same world and tolerance). The
paper's constraints know the arm against the environment only: a grasp can also end at a q*
whose hand or wrist is folded into the forearm (UR5 branches with wrist 1 turned back), which
no scene check sees (bench/self_collision.py measures how often). One MuJoCo collision pass per
configuration gives both verdicts, about 26 us.
"""

from __future__ import annotations

import numpy as np

from armaware_ros.scene.scene import Scene
from armaware_ros.sim.hand_model import HandModel
from armaware_ros.sim.robot_world import HAND_PREFIX, RobotWorld


class RobotCollisionCheck:
    """The robot (arm at q, hand with its joints) in `scene` (None: the robot alone).

    obstacle_tolerance (m): robot-obstacle contacts shallower than this are ignored (0: any
    penetration, as the benchmark's CFR). self_tolerance (m): the same for robot-robot contacts;
    MuJoCo collides meshes by their convex hulls, which bulge a few mm beyond the links where
    they nearly touch. Contacts among the hand's own bodies (finger on finger) are the hand's
    business and not counted."""

    def __init__(self, arm, scene: Scene | None = None, self_tolerance: float = 0.002,
                 obstacle_tolerance: float = 0.0, hand: HandModel | None = None):
        self.world = RobotWorld(arm, scene if scene is not None else Scene([], name="robot only"), hand=hand)
        self.self_tolerance = self_tolerance
        self.obstacle_tolerance = obstacle_tolerance

    @property
    def scene(self) -> Scene:
        return self.world.scene

    def self_pairs(self, arm_joints, hand_joints=None) -> set[tuple[str, str]]:
        """The robot body pairs in contact at one configuration (n,), hand joints (h,) or None (open)."""
        self.world.set_configuration(arm_joints, hand_joints)
        return self._self_pairs()

    def _self_pairs(self) -> set[tuple[str, str]]:
        return {(a, b) for a, b, dist in self.world.self_contacts() if dist < -self.self_tolerance}

    def _configurations(self, arm_joints, hand_joints) -> tuple[np.ndarray, list | np.ndarray]:
        """(B, n) arm joints and (B, h) hand joints or None, checked -> float64 arrays (None per row: open hand)."""
        arm_joints = np.asarray(arm_joints, dtype=np.float64)
        dof = len(self.world.arm.joint_names)
        if arm_joints.ndim != 2 or arm_joints.shape[1] != dof:
            raise ValueError(f"arm joints must be (B, {dof}), got {arm_joints.shape}")
        hands = [None] * len(arm_joints) if hand_joints is None else np.asarray(hand_joints, dtype=np.float64)
        if hand_joints is not None and len(hands) != len(arm_joints):
            raise ValueError(f"{len(hands)} hand configurations for {len(arm_joints)} arm configurations")
        return arm_joints, hands

    def verdicts(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """(B, n) arm configurations with (B, h) hand joints (None: the open hand) -> whether the
        robot penetrates an obstacle (B,) and whether it collides with itself (B,)."""
        return self.inspect(arm_joints, hand_joints)[:2]

    def obstacle_penetrations(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None
                              ) -> list[dict[tuple[str, str], float]]:
        """Where the robot penetrates the scene: per configuration (B, n) with hand joints (B, h) or
        None, {(robot body, obstacle id): deepest penetration (m)} over the contacts deeper than
        obstacle_tolerance; empty exactly where `verdicts` finds no obstacle hit."""
        return self.inspect(arm_joints, hand_joints)[2]

    def inspect(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, list[dict[tuple[str, str], float]]]:
        """`verdicts` and `obstacle_penetrations` from one collision pass per configuration."""
        arm_joints, hands = self._configurations(arm_joints, hand_joints)
        obstacle, itself = np.zeros(len(arm_joints), dtype=bool), np.zeros(len(arm_joints), dtype=bool)
        where = []
        for i, (q, h) in enumerate(zip(arm_joints, hands, strict=True)):
            depth = self.world.penetrations(q, h, self.obstacle_tolerance)  # places the robot at q, h
            where.append(depth)
            obstacle[i] = bool(depth)
            itself[i] = bool(self._self_pairs())
        return obstacle, itself, where

    @staticmethod
    def part(body: str) -> str:
        """A robot body of the world -> its name in reports: 'hand' for any hand body, else the body's own."""
        return "hand" if body.startswith(HAND_PREFIX) else body

    @classmethod
    def pair_counts(cls, penetrations: list[dict[tuple[str, str], float]]) -> dict[str, int]:
        """obstacle_penetrations' result -> how many configurations have each part in each obstacle:
        {"part / obstacle": count}, most frequent first (a configuration counts once per pair)."""
        counts: dict[str, int] = {}
        for where in penetrations:
            for key in {f"{cls.part(body)} / {obstacle}" for body, obstacle in where}:
                counts[key] = counts.get(key, 0) + 1
        return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))

    def collides(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None) -> np.ndarray:
        """(B, n), (B, h) or None -> (B,) whether the robot penetrates an obstacle or itself."""
        obstacle, itself = self.verdicts(arm_joints, hand_joints)
        return obstacle | itself

    def self_colliding(self, arm_joints: np.ndarray, hand_joints: np.ndarray | None = None) -> np.ndarray:
        """(B, n), (B, h) or None -> (B,) whether the robot collides with itself."""
        return self.verdicts(arm_joints, hand_joints)[1]
