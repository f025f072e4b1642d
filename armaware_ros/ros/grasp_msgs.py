"""RankedGrasps (numpy) -> armaware_interfaces/Grasp messages."""

from __future__ import annotations

from armaware_interfaces.msg import Grasp

from armaware_ros.grasp_result import RankedGrasps
from armaware_ros.ros.conversions import matrix_to_pose


def to_grasp_msgs(result: RankedGrasps, stamp=None) -> list[Grasp]:
    msgs = []
    for i in range(len(result)):
        g = Grasp()
        matrix_to_pose(result.wrist_poses[i], g.wrist_pose)
        g.hand.name = list(result.hand_joint_names)
        g.hand.position = [float(v) for v in result.hand_joints[i]]
        g.arm.name = list(result.arm_joint_names)
        g.arm.position = [float(v) for v in result.arm_joints[i]]
        if stamp is not None:
            g.hand.header.stamp = stamp
            g.arm.header.stamp = stamp
        g.score = float(result.scores[i])
        g.min_clearance = float(result.min_clearance[i])
        g.reach_error_m = float(result.reach_error_m[i])
        g.reach_error_rad = float(result.reach_error_rad[i])
        g.joint_distance = float(result.joint_distance[i])
        g.feasible = bool(result.feasible[i])
        g.ik_branch = int(result.ik_branch[i])
        msgs.append(g)
    return msgs
