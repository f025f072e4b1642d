"""fake_hardware as a real process: joint states, clouds, trajectories, grasp execution, reset."""

import time

import numpy as np
import pytest
import rclpy
from armaware_interfaces.msg import Grasp
from armaware_interfaces.srv import ExecuteGrasp, ResetSimulation
from builtin_interfaces.msg import Duration
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, PointCloud2
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from armaware_ros.kinematics.arm import load_arm
from armaware_ros.ros.pointcloud2 import read_xyz
from test.ros_processes import node_process

UR5 = load_arm("ur5", with_spheres=False)


class Probe(Node):
    def __init__(self):
        super().__init__("fake_hardware_probe")
        self.joints: JointState | None = None
        self.cloud: PointCloud2 | None = None
        self.create_subscription(JointState, "/joint_states", lambda m: setattr(self, "joints", m), 10)
        self.create_subscription(PointCloud2, "/object_cloud", lambda m: setattr(self, "cloud", m),
                                 qos_profile_sensor_data)
        self.trajectory = self.create_publisher(JointTrajectory, "/fake_hardware/joint_trajectory", 10)
        self.execute = self.create_client(ExecuteGrasp, "/fake_hardware/execute_grasp")
        self.reset = self.create_client(ResetSimulation, "/fake_hardware/reset")

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.05)
            if predicate():
                return True
        return False

    def call(self, client, request, timeout: float = 60.0):
        future = client.call_async(request)
        rclpy.spin_until_future_complete(self, future, timeout_sec=timeout)
        assert future.done(), f"no answer from {client.srv_name}"
        return future.result()

    def arm_positions(self) -> np.ndarray:
        by_name = dict(zip(self.joints.name, self.joints.position, strict=True))
        return np.array([by_name[n] for n in UR5.joint_names])


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    log = tmp_path_factory.mktemp("fake_hw") / "fake_hardware.log"
    rclpy.init()
    with node_process("armaware_ros.nodes.fake_hardware", "--ros-args", "-p", "scene:=bench_six_obstacles",
                      "-p", "object_xy:=[0.5, -0.1]", "-p", "cloud_rate:=5.0", log_path=log) as proc:
        node = Probe()
        ok = node.spin_until(lambda: node.joints is not None and node.execute.service_is_ready(), 60.0)
        assert ok, f"fake_hardware did not come up:\n{log.read_text()}"
        yield node
        assert proc.poll() is None, f"fake_hardware died:\n{log.read_text()}"
        node.destroy_node()
    rclpy.shutdown()


def test_joint_states_and_cloud(probe):
    assert set(UR5.joint_names) <= set(probe.joints.name)
    assert len(probe.joints.name) == 6 + 16
    np.testing.assert_allclose(probe.arm_positions(), UR5.home.numpy(), atol=0.02)
    assert probe.spin_until(lambda: probe.cloud is not None, 20.0)
    points = read_xyz(probe.cloud)
    assert points.shape == (2048, 3)
    assert np.linalg.norm(points.mean(axis=0)[:2] - [0.5, -0.1]) < 0.05


def test_trajectory_is_followed(probe):
    goal = UR5.home.numpy() + np.array([0.3, -0.1, 0.2, 0.0, 0.1, 0.4])
    msg = JointTrajectory(joint_names=list(UR5.joint_names))
    msg.points = [JointTrajectoryPoint(positions=goal.tolist(), time_from_start=Duration(sec=1))]
    probe.trajectory.publish(msg)
    assert probe.spin_until(lambda: np.abs(probe.arm_positions() - goal).max() < 0.02, 15.0)


def test_execute_grasp_reports_collision_and_bad_input(probe):
    request = ExecuteGrasp.Request(grasp=Grasp())
    request.grasp.arm.name = list(UR5.joint_names)
    q = UR5.home.numpy().copy()
    q[1] = 0.6  # shoulder down through the table
    request.grasp.arm.position = q.tolist()
    request.grasp.hand.name = [f"joint_{i}.0" for i in range(16)]
    request.grasp.hand.position = [0.0] * 12 + [1.1, 0.0, 0.0, 0.0]
    response = probe.call(probe.execute, request)
    assert response.arm_collision and not response.success, response.message
    request.grasp.arm.name = ["elbow"]
    request.grasp.arm.position = [0.0]
    response = probe.call(probe.execute, request)
    assert not response.success and "lacks joints" in response.message


def test_reset_places_a_new_object(probe):
    response = probe.call(probe.reset, ResetSimulation.Request(object="primitive:cylinder:0.03,0.1"))
    assert response.success, response.message
    placed = UR5.home.numpy() + np.array([0.3, -0.2, 0.1, 0.0, 0.2, -0.4])
    response = probe.call(probe.reset, ResetSimulation.Request(arm_configuration=placed.tolist()))
    assert response.success, response.message
    assert probe.spin_until(lambda: np.abs(probe.arm_positions() - placed).max() < 0.02, 10.0)
    for bad, reason in (([0.0, 1.0], "needs 6"), ([0.0, 0.0, 0.0, 0.0, 0.0, 20.0], "outside the joint limits")):
        response = probe.call(probe.reset, ResetSimulation.Request(arm_configuration=bad))
        assert not response.success and reason in response.message, response.message
    response = probe.call(probe.reset, ResetSimulation.Request(object="no_such_object"))
    assert not response.success and "no_such_object" in response.message
    assert probe.execute.service_is_ready()
