"""A GenerateGrasps request with a real PointCloud2 crosses DDS between two processes."""

import numpy as np
import pytest
import rclpy
import trimesh

from armaware_ros.nodes.client import GraspClient
from test.ros_processes import node_process


@pytest.fixture(scope="module")
def ros_context():
    rclpy.init()
    yield
    rclpy.shutdown()


def test_generate_grasps_round_trip(ros_context, tmp_path):
    box = trimesh.creation.box(extents=(0.06, 0.08, 0.12))
    points = box.sample(2048, seed=0) + np.array([0.5, 0.1, 0.06])
    with node_process("armaware_ros.nodes.grasp_server", log_path=tmp_path / "server.log") as server:
        client = GraspClient()
        try:
            assert client.wait_until_ready(30.0), (tmp_path / "server.log").read_text()
            response = client.generate(points, timeout_s=30.0)
            assert "2048 points" in response.message
            centroid = points.mean(axis=0)
            assert f"{centroid[0]:.3f}" in response.message
            bad = client.generate(points[:10], timeout_s=30.0)
            assert not bad.success and "at least 32" in bad.message
            unknown = client.generate(points, method="teleport", timeout_s=30.0)
            assert not unknown.success and "unknown method 'teleport'" in unknown.message
            assert server.poll() is None, "server died while serving bad requests"
        finally:
            client.destroy()
