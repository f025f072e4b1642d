"""armaware-client: call grasp_server's GenerateGrasps service and print the ranked grasps.

`GraspClient` is the small Python API (in the spirit of nav2_simple_commander) for task
planners; `main` is the command line around it.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import rclpy
from armaware_interfaces.srv import GenerateGrasps
from rclpy.node import Node

from armaware_ros.cloud_files import load_cloud_file
from armaware_ros.ros.pointcloud2 import create_cloud_xyz


class GraspClient:
    """Blocking client for grasp_server; owns a small node of its own."""

    def __init__(self, server: str = "/grasp_server", node_name: str = "armaware_client") -> None:
        self.node = Node(node_name)
        self._generate = self.node.create_client(GenerateGrasps, f"{server}/generate_grasps")

    def wait_until_ready(self, timeout_s: float = 10.0) -> bool:
        return self._generate.wait_for_service(timeout_sec=timeout_s)

    def generate(self, points: np.ndarray | None, frame_id: str = "base", num_grasps: int = 0,
                 num_candidates: int = 0, method: str = "", seed: int = 0,
                 use_joint_proximity: bool = False, timeout_s: float = 60.0):
        """Request grasps for `points` (N, 3) in `frame_id`; None uses the server's latest cloud."""
        request = GenerateGrasps.Request()
        if points is not None:
            request.cloud = create_cloud_xyz(points, frame_id=frame_id)
        request.num_grasps = num_grasps
        request.num_candidates = num_candidates
        request.method = method
        request.seed = seed
        request.use_joint_proximity = use_joint_proximity
        future = self._generate.call_async(request)
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=timeout_s)
        if not future.done():
            raise TimeoutError(f"no response from {self._generate.srv_name} within {timeout_s} s")
        return future.result()

    def destroy(self) -> None:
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
    parser.add_argument("--cloud", help="object cloud file (.npy, .ply, .pcd); omitted: the server's latest")
    parser.add_argument("--frame-id", default="base")
    parser.add_argument("--server", default="/grasp_server")
    parser.add_argument("--num-grasps", type=int, default=0)
    parser.add_argument("--num-candidates", type=int, default=0)
    parser.add_argument("--method", default="")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for the service")
    args = parser.parse_args(argv)

    points = load_cloud_file(args.cloud) if args.cloud else None
    rclpy.init()
    client = GraspClient(server=args.server)
    try:
        if not client.wait_until_ready(args.timeout):
            print(f"error: service {args.server}/generate_grasps not available after {args.timeout} s",
                  file=sys.stderr)
            return 2
        response = client.generate(points, frame_id=args.frame_id, num_grasps=args.num_grasps,
                                   num_candidates=args.num_candidates, method=args.method, seed=args.seed,
                                   timeout_s=args.timeout)
        print(format_response(response))
        return 0 if response.success else 1
    finally:
        client.destroy()
        rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
