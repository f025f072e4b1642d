"""Message <-> numpy conversions of the ROS layer: poses, obstacles, grasps, markers, the live scene."""

import numpy as np
import pytest
from armaware_interfaces.msg import Obstacle as ObstacleMsg
from geometry_msgs.msg import Pose, Transform
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive

from armaware_ros.grasp_result import RankedGrasps
from armaware_ros.live_scene import LiveScene
from armaware_ros.ros.conversions import (
    MessageValueError,
    joint_positions,
    matrix_to_pose,
    pose_to_matrix,
    transform_to_matrix,
)
from armaware_ros.ros.grasp_msgs import to_grasp_msgs
from armaware_ros.ros.marker_msgs import to_marker_array
from armaware_ros.ros.obstacle_msgs import obstacle_from_msg
from armaware_ros.scene.scene import Obstacle, Scene


def _random_pose(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = q, rng.normal(size=3)
    return T


def test_pose_round_trip_and_unit_quaternion_check():
    rng = np.random.default_rng(0)
    for _ in range(20):
        T = _random_pose(rng)
        np.testing.assert_allclose(pose_to_matrix(matrix_to_pose(T, Pose())), T, atol=1e-12)
    bad = Transform()
    bad.rotation.w = 0.5
    with pytest.raises(MessageValueError, match="not a unit quaternion"):
        transform_to_matrix(bad, "cloud_to_base")
    np.testing.assert_array_equal(transform_to_matrix(Transform()), np.eye(4))


def test_joint_positions_by_name():
    msg = JointState(name=["b", "a", "c"], position=[2.0, 1.0, 3.0])
    np.testing.assert_array_equal(joint_positions(msg, ["a", "b"]), [1.0, 2.0])
    with pytest.raises(MessageValueError, match=r"lacks joints \['z'\]"):
        joint_positions(msg, ["a", "z"])


def test_obstacle_messages_become_scene_obstacles():
    msg = ObstacleMsg(id="crate")
    msg.shape.type = SolidPrimitive.BOX
    msg.shape.dimensions = [0.2, 0.3, 0.4]
    msg.pose.position.x, msg.pose.orientation.w = 1.0, 1.0
    ob = obstacle_from_msg(msg)
    assert ob.kind == "box" and ob.size == (0.2, 0.3, 0.4) and ob.pose[0, 3] == 1.0
    msg.shape.type = SolidPrimitive.CYLINDER
    msg.shape.dimensions = [0.5, 0.05]
    ob = obstacle_from_msg(msg)
    assert ob.kind == "cylinder" and ob.length == 0.5 and ob.radius == 0.05
    msg.shape.type = SolidPrimitive.CONE
    with pytest.raises(MessageValueError, match="not supported"):
        obstacle_from_msg(msg)
    msg.shape.type, msg.shape.dimensions = SolidPrimitive.SPHERE, []
    with pytest.raises(MessageValueError, match="needs 1 dimensions"):
        obstacle_from_msg(msg)


def test_live_scene_adds_replaces_and_removes():
    table = Obstacle("table", "box", np.eye(4), size=(1.0, 1.0, 0.1))
    live = LiveScene(Scene([table], name="t", support="table"))
    ball = Obstacle("ball", "sphere", np.eye(4), radius=0.1)
    assert live.add(ball) is False and live.add(ball) is True
    assert len(live.compose()) == 2
    assert len(live.compose([Obstacle("post", "sphere", np.eye(4), radius=0.01)])) == 3
    with pytest.raises(ValueError, match="belongs to the scene file"):
        live.add(Obstacle("table", "sphere", np.eye(4), radius=0.1))
    assert live.remove("ball") and not live.remove("ball")
    assert len(live.compose()) == 1


def _result(n: int) -> RankedGrasps:
    rng = np.random.default_rng(1)
    return RankedGrasps(
        wrist_poses=np.stack([_random_pose(rng) for _ in range(n)]), hand_joints=rng.normal(size=(n, 16)),
        arm_joints=rng.normal(size=(n, 6)), scores=rng.uniform(size=n), min_clearance=rng.normal(size=n),
        reach_error_m=rng.uniform(size=n), reach_error_rad=rng.uniform(size=n), joint_distance=rng.uniform(size=n),
        feasible=rng.uniform(size=n) > 0.5, ik_branch=np.arange(n), hand_joint_names=[f"h{i}" for i in range(16)],
        arm_joint_names=[f"a{i}" for i in range(6)], candidates=40, arm_link_positions=rng.normal(size=(n, 8, 3)),
    )


def test_ranked_grasps_to_messages_and_markers():
    result = _result(5)
    msgs = to_grasp_msgs(result)
    assert len(msgs) == 5
    np.testing.assert_allclose(pose_to_matrix(msgs[2].wrist_pose), result.wrist_poses[2], atol=1e-12)
    assert list(msgs[3].arm.position) == pytest.approx(result.arm_joints[3].tolist())
    assert msgs[4].ik_branch == 4 and msgs[1].feasible == bool(result.feasible[1])
    markers = to_marker_array(result, "base", None, max_grasps=3)
    assert markers.markers[0].action == markers.markers[0].DELETEALL
    assert sum(m.ns == "arm" for m in markers.markers) == 3
    assert len([m for m in markers.markers if m.ns == "arm"][0].points) == 8


def test_ranked_grasps_shape_check():
    result = _result(3)
    with pytest.raises(ValueError, match="scores has 2 rows"):
        RankedGrasps(**{**result.__dict__, "scores": np.zeros(2)})
