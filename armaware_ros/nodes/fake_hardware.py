"""fake_hardware: a MuJoCo-simulated arm + hand + scene + object behind ROS 2 interfaces.

Publishes  /joint_states (arm and hand, steady rate), <cloud_topic> (the object's partial cloud
           from a simulated depth camera, in the base frame)
Subscribes ~/joint_trajectory (trajectory_msgs/JointTrajectory, arm joints, position control)
Services   ~/execute_grasp (armaware_interfaces/srv/ExecuteGrasp), ~/reset (ResetSimulation)
"""

from __future__ import annotations

import sys
import threading

import numpy as np
from armaware_interfaces.srv import ExecuteGrasp, ResetSimulation
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, PointCloud2
from trajectory_msgs.msg import JointTrajectory

from armaware_ros.ros.conversions import MessageValueError, joint_positions
from armaware_ros.ros.node_runner import spin_node
from armaware_ros.ros.pointcloud2 import create_cloud_xyz
from armaware_ros.sim.object_camera import ObjectCamera
from armaware_ros.simulated_cell import build_fake_robot


def _rate(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=description,
                               floating_point_range=[FloatingPointRange(from_value=0.1, to_value=500.0, step=0.0)])


class FakeHardware(Node):
    def __init__(self) -> None:
        super().__init__("fake_hardware")
        self.declare_parameter("arm", "ur5", ParameterDescriptor(description="arm config name", read_only=True))
        self.declare_parameter("scene", "s1_corridor", ParameterDescriptor(description="scene config name"))
        self.declare_parameter("object", "primitive:box:0.05,0.06,0.12",
                               ParameterDescriptor(description="manifest object id or primitive:<shape>:<sizes>"))
        self.declare_parameter("object_xy", [0.6, 0.0], ParameterDescriptor(description="object x, y in base (m)"))
        self.declare_parameter("object_yaw", 0.0, ParameterDescriptor(description="object yaw (rad)"))
        self.declare_parameter("base_frame", "base", ParameterDescriptor(description="frame of published clouds"))
        self.declare_parameter("cloud_topic", "/object_cloud", ParameterDescriptor(description="cloud topic"))
        self.declare_parameter("joint_state_rate", 50.0, _rate("joint state publishing rate (Hz)"))
        self.declare_parameter("cloud_rate", 1.0, _rate("object cloud publishing rate (Hz)"))
        self.declare_parameter("camera_seed", 0, ParameterDescriptor(description="seed of the camera viewpoint"))
        self.declare_parameter("start_configuration", [0.0],
                               ParameterDescriptor(description="arm joints at start and reset; [0.0]: home"))

        self._lock = threading.Lock()  # the simulation is stepped by one callback at a time
        self._load(self._p("scene"), self._p("object"), np.asarray(self._p("object_xy"), float), self._p("object_yaw"))

        self._joints_pub = self.create_publisher(JointState, "/joint_states", 10)
        self._cloud_pub = self.create_publisher(PointCloud2, self._p("cloud_topic"), qos_profile_sensor_data)
        # The simulation's callbacks run one at a time; the camera has its own group so that
        # ray casting never holds up the joint states. A grasp execution simulates its whole
        # motion at once (faster than real time), and joint states resume after it.
        sim = MutuallyExclusiveCallbackGroup()
        self.create_timer(1.0 / self._p("joint_state_rate"), self._tick, callback_group=sim)
        self.create_timer(1.0 / self._p("cloud_rate"), self._publish_cloud,
                          callback_group=MutuallyExclusiveCallbackGroup())
        self.create_subscription(JointTrajectory, "~/joint_trajectory", self._on_trajectory, 10, callback_group=sim)
        self.create_service(ExecuteGrasp, "~/execute_grasp", self._on_execute, callback_group=sim)
        self.create_service(ResetSimulation, "~/reset", self._on_reset, callback_group=sim)
        self.get_logger().info(f"fake_hardware ready: arm={self._p('arm')} scene={self._p('scene')} "
                               f"object={self._p('object')}")

    def _p(self, name: str):
        return self.get_parameter(name).value

    def _load(self, scene: str, object_spec: str, xy: np.ndarray, yaw: float,
              arm_configuration: list[float] | None = None) -> None:
        robot, placed = build_fake_robot(self._p("arm"), scene, object_spec, xy=xy, yaw=yaw)
        camera = None
        if placed is not None:
            camera = ObjectCamera(placed.mesh_table, placed.table_to_base, seed=int(self._p("camera_seed")))
        if arm_configuration:
            robot.reset(arm_configuration, "arm_configuration")
        else:
            start = list(self._p("start_configuration"))
            if start != [0.0]:
                robot.reset(start, "start_configuration")
        with self._lock:
            self.robot, self.scene_name, self.object_spec, self.camera = robot, scene, object_spec, camera
            self._last_step_time = self.get_clock().now()

    def _tick(self) -> None:
        now = self.get_clock().now()
        with self._lock:
            dt = min((now - self._last_step_time).nanoseconds * 1e-9, 0.1)
            self._last_step_time = now
            if dt > 0:
                self.robot.step(dt)
            names, q, v = self.robot.joint_state()
        msg = JointState(name=names, position=q.tolist(), velocity=v.tolist())
        msg.header.stamp = now.to_msg()
        self._joints_pub.publish(msg)

    def _publish_cloud(self) -> None:
        with self._lock:
            camera, pose = self.camera, self.robot.object_pose()
        if camera is None:
            return
        try:
            points = camera.capture(pose)
        except RuntimeError as exc:  # e.g. the object was knocked out of view: keep the node alive
            self.get_logger().warning(f"no object cloud published: {exc}", throttle_duration_sec=5.0)
            return
        self._cloud_pub.publish(create_cloud_xyz(points, frame_id=self._p("base_frame"),
                                                 stamp=self.get_clock().now().to_msg()))

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        try:
            points = []
            for p in msg.points:
                state = JointState(name=list(msg.joint_names), position=list(p.positions))
                q = joint_positions(state, self.robot.arm.joint_names, "trajectory point")
                points.append((p.time_from_start.sec + p.time_from_start.nanosec * 1e-9, q))
            with self._lock:
                self.robot.set_trajectory(points)
        except (MessageValueError, ValueError) as exc:
            self.get_logger().error(f"trajectory rejected: {exc}")

    def _on_execute(self, request, response):
        g = request.grasp
        try:
            q_arm = joint_positions(g.arm, self.robot.arm.joint_names, "grasp.arm")
            q_hand = joint_positions(g.hand, self.robot.world.hand_joint_names, "grasp.hand")
            with self._lock:
                result = self.robot.execute_grasp(q_arm, q_hand)
            response.success, response.message = result.success, result.message
            response.lift_height, response.arm_collision = float(result.lift_height), result.arm_collision
        except (MessageValueError, ValueError) as exc:
            response.success, response.message = False, str(exc)
        self.get_logger().info(f"execute_grasp: {response.message}")
        return response

    def _on_reset(self, request, response):
        scene = request.scene or self.scene_name
        object_spec = request.object or self.object_spec
        p = request.object_position
        xy = np.array([p.x, p.y]) if (p.x, p.y) != (0.0, 0.0) else np.asarray(self._p("object_xy"), float)
        try:
            self._load(scene, object_spec, xy, float(request.object_yaw), list(request.arm_configuration))
            response.success, response.message = True, f"scene {scene}, object {object_spec} at {xy.round(3).tolist()}"
        except (FileNotFoundError, ValueError) as exc:
            response.success, response.message = False, str(exc)
        self.get_logger().info(f"reset: {response.message}")
        return response


def main(args=None) -> int:
    return spin_node(FakeHardware, "fake_hardware", args, num_threads=3)


if __name__ == "__main__":
    sys.exit(main())
