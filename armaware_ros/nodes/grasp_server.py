"""grasp_server: the GenerateGrasps service (thin rclpy layer over plain numpy / torch code)."""

from __future__ import annotations

import threading
import time

import numpy as np
import rclpy
from armaware_interfaces.srv import GenerateGrasps
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, PointCloud2

from armaware_ros.cloud_checks import CloudError, check_object_cloud
from armaware_ros.ros.conversions import MessageValueError, transform_to_matrix
from armaware_ros.ros.pointcloud2 import PointCloudError, read_xyz

METHODS = ("guided", "rejection", "projected", "refine")


def _int_param(description: str, low: int, high: int) -> ParameterDescriptor:
    return ParameterDescriptor(
        description=description, integer_range=[IntegerRange(from_value=low, to_value=high, step=1)]
    )


class GraspServer(Node):
    def __init__(self) -> None:
        super().__init__("grasp_server")
        self.declare_parameter("arm", "ur5", ParameterDescriptor(description="arm config name (config/arms)"))
        self.declare_parameter("cloud_topic", "/object_cloud",
                               ParameterDescriptor(description="object PointCloud2 topic"))
        self.declare_parameter("joint_states_topic", "/joint_states",
                               ParameterDescriptor(description="arm JointState topic"))
        self.declare_parameter("num_candidates", 40, _int_param("candidates sampled per request", 1, 10000))
        self.declare_parameter("num_grasps", 10, _int_param("ranked grasps returned per request", 1, 1000))
        self.declare_parameter("max_num_grasps", 1000, _int_param("largest num_grasps a request may ask", 1, 10000))
        self.declare_parameter("max_cloud_points", 1_000_000,
                               _int_param("largest cloud accepted, in points", 32, 50_000_000))
        self.declare_parameter("method", "guided",
                               ParameterDescriptor(description=f"default sampling method, one of {METHODS}"))
        self.add_on_set_parameters_callback(self._validate_parameters)

        self._lock = threading.Lock()
        self._latest_cloud: PointCloud2 | None = None
        self._latest_joints: JointState | None = None
        topics_group = MutuallyExclusiveCallbackGroup()
        self.create_subscription(PointCloud2, self._param("cloud_topic"), self._on_cloud,
                                 qos_profile_sensor_data, callback_group=topics_group)
        self.create_subscription(JointState, self._param("joint_states_topic"), self._on_joints, 10,
                                 callback_group=topics_group)
        # Reentrant: concurrent requests are served in parallel by the multi-threaded executor.
        self.create_service(GenerateGrasps, "~/generate_grasps", self._on_generate,
                            callback_group=ReentrantCallbackGroup())
        self.get_logger().info(f"grasp_server ready: arm={self._param('arm')}, service ~/generate_grasps")

    def _param(self, name: str):
        return self.get_parameter(name).value

    def _validate_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "method" and p.value not in METHODS:
                return SetParametersResult(successful=False, reason=f"method must be one of {METHODS}")
        return SetParametersResult(successful=True)

    def _on_cloud(self, msg: PointCloud2) -> None:
        with self._lock:
            self._latest_cloud = msg

    def _on_joints(self, msg: JointState) -> None:
        with self._lock:
            self._latest_joints = msg

    def _request_cloud_in_base(self, request) -> np.ndarray:
        cloud = request.cloud
        if cloud.width * cloud.height == 0:
            with self._lock:
                cloud = self._latest_cloud
            if cloud is None:
                raise CloudError(f"request cloud is empty and no cloud was received on {self._param('cloud_topic')}")
        raw_count = int(cloud.width * cloud.height)
        max_points = int(self._param("max_cloud_points"))
        if raw_count > max_points:
            raise CloudError(f"cloud has {raw_count} points, above the limit of {max_points}")
        points = check_object_cloud(read_xyz(cloud), max_points=max_points, raw_count=raw_count)
        T = transform_to_matrix(request.cloud_to_base, "cloud_to_base")
        return points @ T[:3, :3].T + T[:3, 3]

    def _on_generate(self, request, response):
        start = time.perf_counter()
        try:
            method = request.method or self._param("method")
            if method not in METHODS:
                raise ValueError(f"unknown method '{method}'; expected one of {METHODS}")
            max_grasps = int(self._param("max_num_grasps"))
            if request.num_grasps > max_grasps:
                raise ValueError(f"num_grasps={request.num_grasps} is above the limit of {max_grasps}")
            points = self._request_cloud_in_base(request)
            centroid = points.mean(axis=0)
            response.success = False
            response.message = (
                f"cloud accepted ({points.shape[0]} points, centroid "
                f"[{centroid[0]:.3f}, {centroid[1]:.3f}, {centroid[2]:.3f}] m in base); "
                f"method '{method}': the grasp sampling pipeline is not installed in this build yet"
            )
        except (CloudError, PointCloudError, MessageValueError, ValueError) as exc:
            response.success = False
            response.message = str(exc)
        response.elapsed_s = float(time.perf_counter() - start)
        self.get_logger().info(f"generate_grasps: success={response.success} ({response.elapsed_s * 1e3:.1f} ms): "
                               f"{response.message}")
        return response


def main(args=None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = GraspServer()
        executor = MultiThreadedExecutor(num_threads=4)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    main()
