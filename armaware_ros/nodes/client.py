"""armaware-client: call grasp_server's GenerateGrasps service and print the ranked grasps.

`GraspClient` is the small Python API (in the spirit of nav2_simple_commander) for task
planners: `wait_until_ready`, `generate`, `execute` (on the fake hardware); `main` is the
command line around it.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import rclpy
from armaware_interfaces.srv import ExecuteGrasp, GenerateGrasps
from geometry_msgs.msg import Transform
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2

from armaware_ros.cloud_files import load_cloud_file
from armaware_ros.ros.conversions import matrix_to_quaternion_xyzw
from armaware_ros.ros.pointcloud2 import create_cloud_xyz, read_xyz


def transform_msg(T: np.ndarray) -> Transform:
    msg = Transform()
    msg.translation.x, msg.translation.y, msg.translation.z = (float(v) for v in T[:3, 3])
    q = matrix_to_quaternion_xyzw(np.asarray(T[:3, :3], dtype=np.float64))
    msg.rotation.x, msg.rotation.y, msg.rotation.z, msg.rotation.w = (float(v) for v in q)
    return msg


class GraspClient:
    """Blocking client for grasp_server (and the fake hardware); owns a small node of its own."""

    def __init__(self, server: str = "/grasp_server", hardware: str = "/fake_hardware",
                 node_name: str = "armaware_client") -> None:
        self.node = Node(node_name)
        # An executor of its own: clients in several threads never share rclpy's global one.
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._generate = self.node.create_client(GenerateGrasps, f"{server}/generate_grasps")
        self._execute = self.node.create_client(ExecuteGrasp, f"{hardware}/execute_grasp")

    def wait_until_ready(self, timeout_s: float = 10.0) -> bool:
        return self._generate.wait_for_service(timeout_sec=timeout_s)

    def spin_once(self, timeout_sec: float = 0.05) -> None:
        """Process this client's pending callbacks (for callers that add subscriptions to `node`)."""
        self._executor.spin_once(timeout_sec=timeout_sec)

    def call(self, client, request, timeout_s: float):
        """Call any service client created on `node` and wait for its answer."""
        future = client.call_async(request)
        self._executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        if not future.done():
            client.remove_pending_request(future)
            raise TimeoutError(f"no response from {client.srv_name} within {timeout_s} s")
        return future.result()

    def generate(self, cloud: np.ndarray | PointCloud2 | None, frame_id: str = "base", num_grasps: int = 10,
                 num_candidates: int = 0, method: str = "", seed: int = 0, use_joint_proximity: bool = False,
                 cloud_to_base: np.ndarray | Transform | None = None, reference=None, extra_obstacles=(),
                 timeout_s: float = 60.0):
        """Request grasps for `cloud` ((N, 3) points or a PointCloud2 in `frame_id`; None: the
        server's latest cloud). `cloud_to_base` (4x4) maps it to the arm's base frame."""
        request = GenerateGrasps.Request()
        if isinstance(cloud, PointCloud2):
            request.cloud = cloud
        elif cloud is not None:
            request.cloud = create_cloud_xyz(np.asarray(cloud), frame_id=frame_id)
        if cloud_to_base is not None:
            request.cloud_to_base = cloud_to_base if isinstance(cloud_to_base, Transform) else transform_msg(
                cloud_to_base)
        if reference is not None:
            request.reference = reference
        request.extra_obstacles = list(extra_obstacles)
        request.num_grasps = num_grasps
        request.num_candidates = num_candidates
        request.method = method
        request.seed = seed
        request.use_joint_proximity = use_joint_proximity
        return self.call(self._generate, request, timeout_s)

    def execute(self, grasp, timeout_s: float = 120.0):
        """Execute a Grasp on the fake hardware (its ~/execute_grasp service)."""
        if not self._execute.wait_for_service(timeout_sec=10.0):
            raise TimeoutError(f"service {self._execute.srv_name} is not available")
        return self.call(self._execute, ExecuteGrasp.Request(grasp=grasp), timeout_s)

    def latest_cloud(self, topic: str, timeout_s: float = 10.0) -> np.ndarray:
        """(N, 3) points of the next cloud published on `topic` (sensor-data QoS)."""
        got: list[PointCloud2] = []
        sub = self.node.create_subscription(PointCloud2, topic, got.append, qos_profile_sensor_data)
        try:
            end = time.monotonic() + timeout_s
            while not got and time.monotonic() < end:
                self._executor.spin_once(timeout_sec=0.1)
        finally:
            self.node.destroy_subscription(sub)
        if not got:
            raise TimeoutError(f"no cloud on {topic} within {timeout_s} s")
        return read_xyz(got[-1])

    def destroy(self) -> None:
        self._executor.remove_node(self.node)
        self._executor.shutdown()
        self.node.destroy_node()


def format_response(response) -> str:
    lines = [
        f"success: {response.success}",
        f"message: {response.message}",
        f"candidates: {response.candidates}  feasible: {response.feasible}  elapsed: {response.elapsed_s:.3f} s",
    ]
    if response.grasps:
        lines.append(f"{'rank':>4} {'score':>6} {'feasible':>8} {'clear_m':>8} {'reach_m':>8} {'joint':>7}  wrist xyz")
        for rank, g in enumerate(response.grasps):
            p = g.wrist_pose.position
            lines.append(
                f"{rank:>4} {g.score:6.3f} {str(g.feasible):>8} {g.min_clearance:8.3f} {g.reach_error_m:8.4f} "
                f"{g.joint_distance:7.3f}  [{p.x:.3f}, {p.y:.3f}, {p.z:.3f}]"
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Request ranked grasps from grasp_server.")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--cloud", help="object cloud file (.npy, .ply, .pcd) in the base frame")
    source.add_argument("--topic", help="take one cloud from this PointCloud2 topic and send it")
    parser.add_argument("--frame-id", default="base")
    parser.add_argument("--server", default="/grasp_server")
    parser.add_argument("--hardware", default="/fake_hardware")
    parser.add_argument("--num-grasps", type=int, default=10)
    parser.add_argument("--num-candidates", type=int, default=0)
    parser.add_argument("--method", default="", help="guided | rejection | projected | refine")
    parser.add_argument("--joint-proximity", action="store_true", help="prefer grasps near the current joints")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--execute", action="store_true", help="execute the best grasp on the fake hardware")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for services")
    args = parser.parse_args(argv)

    points = load_cloud_file(args.cloud) if args.cloud else None
    rclpy.init()
    client = GraspClient(server=args.server, hardware=args.hardware)
    try:
        if not client.wait_until_ready(args.timeout):
            print(f"error: service {args.server}/generate_grasps not available after {args.timeout} s",
                  file=sys.stderr)
            return 2
        if args.topic:
            points = client.latest_cloud(args.topic, args.timeout)
        response = client.generate(points, frame_id=args.frame_id, num_grasps=args.num_grasps,
                                   num_candidates=args.num_candidates, method=args.method, seed=args.seed,
                                   use_joint_proximity=args.joint_proximity, timeout_s=args.timeout)
        print(format_response(response))
        if not response.success:
            return 1
        if args.execute:
            outcome = client.execute(response.grasps[0])
            print(f"execute best grasp: success={outcome.success} lift={outcome.lift_height:.3f} m "
                  f"arm_collision={outcome.arm_collision}: {outcome.message}")
            return 0 if outcome.success else 1
        return 0
    except (TimeoutError, FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        client.destroy()
        rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
