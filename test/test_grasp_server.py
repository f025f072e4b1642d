"""grasp_server as a real process over loopback DDS: ranked grasps, every bad input, load, faults."""

import subprocess
import sys
import threading

import numpy as np
import psutil
import pytest
import rclpy
from geometry_msgs.msg import Transform
from sensor_msgs.msg import JointState, PointCloud2, PointField

from armaware_ros.kinematics.arm import load_arm
from armaware_ros.nodes.client import GraspClient
from armaware_ros.ros.pointcloud2 import create_cloud_xyz
from armaware_ros.scene.scene_file import load_scene
from armaware_ros.sim.object_camera import ObjectCamera
from armaware_ros.sim.robot_collision import RobotCollisionCheck
from armaware_ros.simulated_cell import build_fake_robot
from test.ros_processes import node_process

UR5 = load_arm("ur5", with_spheres=False)
CLOUD_LIMIT = 5000


def object_cloud(spec: str = "primitive:box:0.05,0.06,0.12", xy=(0.6, 0.0), seed: int = 0) -> np.ndarray:
    _, placed = build_fake_robot("ur5", "s1_corridor", spec, xy=xy)
    return ObjectCamera(placed.mesh_table, placed.table_to_base, seed=seed).capture()


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    log = tmp_path_factory.mktemp("grasp_server") / "server.log"
    rclpy.init()
    with node_process("armaware_ros.nodes.grasp_server", "--ros-args", "--params-file",
                      "config/grasp_server.yaml", "-p", f"max_cloud_points:={CLOUD_LIMIT}",
                      log_path=log) as proc:
        client = GraspClient()
        assert client.wait_until_ready(240.0), f"grasp_server did not come up:\n{log.read_text()}"
        # the service is offered only after the warm-up generation (kernel compilation) ran
        assert "warm-up took" in log.read_text(), log.read_text()
        yield client, proc, log
        client.destroy()
        assert proc.poll() is None, f"grasp_server died:\n{log.read_text()}"
    rclpy.shutdown()


@pytest.fixture(scope="module")
def cloud():
    return object_cloud()


def test_ranked_grasps_for_an_object_in_the_corridor(server, cloud):
    client, _, _ = server
    response = client.generate(cloud, num_grasps=5, num_candidates=40, seed=7)
    assert response.success, response.message
    assert len(response.grasps) == 5 and response.candidates == 40
    assert 0 < response.feasible <= 40 and response.elapsed_s > 0
    if response.feasible < 40:  # the message says why the others are not feasible
        assert "not feasible:" in response.message, response.message
    feasible = [g.feasible for g in response.grasps]
    assert feasible == sorted(feasible, reverse=True), "feasible grasps must come first"
    meshes = RobotCollisionCheck(UR5, load_scene("s1_corridor"))  # the server's verdict (min_clearance: the spheres')
    for g in response.grasps:
        assert list(g.arm.name) == UR5.joint_names and len(g.arm.position) == 6
        assert len(g.hand.name) == 16 and len(g.hand.position) == 16
        q = g.wrist_pose.orientation
        assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-5
        if g.feasible:
            assert g.reach_error_m <= 0.005 and g.reach_error_rad <= 0.02
            assert not meshes.collides(np.array([g.arm.position]), np.array([g.hand.position]))[0]
            assert np.all(np.array(g.arm.position) >= UR5.lower.numpy() - 1e-6)
            assert np.all(np.array(g.arm.position) <= UR5.upper.numpy() + 1e-6)
    again = client.generate(cloud, num_grasps=5, num_candidates=40, seed=7)
    assert [g.wrist_pose for g in again.grasps] == [g.wrist_pose for g in response.grasps], "not reproducible"


def _cloud_without_z(n: int = 100) -> PointCloud2:
    msg = create_cloud_xyz(np.random.default_rng(0).normal(size=(n, 3)))
    msg.fields = msg.fields[:2] + [PointField(name="w", offset=8, datatype=7, count=1)]
    return msg


def _cloud_with_type(datatype: int) -> PointCloud2:
    msg = create_cloud_xyz(np.random.default_rng(0).normal(size=(100, 3)))
    msg.fields[2].datatype = datatype
    return msg


def _bad_transform() -> Transform:
    t = Transform()
    t.rotation.w = 0.7
    return t


BAD_REQUESTS = {
    "empty_cloud_none_received": (dict(cloud=None), "no cloud was received"),
    "nan_points": (dict(cloud=np.full((100, 3), np.nan)), "0 valid points after dropping 100"),
    "inf_points": (dict(cloud=np.vstack([np.full((80, 3), np.inf), np.ones((20, 3))])), "20 valid points"),
    "too_few_points": (dict(cloud=np.random.default_rng(1).normal(size=(10, 3))), "at least 32"),
    "too_many_points": (dict(cloud=np.random.default_rng(1).normal(size=(CLOUD_LIMIT + 1, 3))),
                        f"above the limit of {CLOUD_LIMIT}"),
    "no_z_field": (dict(cloud=_cloud_without_z()), "no z field"),
    "unsupported_type": (dict(cloud=_cloud_with_type(42)), "unsupported PointField datatype 42"),
    "non_unit_quaternion": (dict(cloud_to_base=_bad_transform()), "not a unit quaternion"),
    "zero_grasps": (dict(num_grasps=0), "at least 1"),
    "too_many_grasps": (dict(num_grasps=5000), "above the limit"),
    "unknown_method": (dict(method="teleport"), "unknown method 'teleport'"),
    "wrong_reference_names": (dict(reference=JointState(name=["elbow"], position=[0.0])), "lacks joints"),
    "out_of_reach": (dict(cloud="far"), "out of reach"),
}


@pytest.mark.parametrize("case", sorted(BAD_REQUESTS))
def test_bad_input_is_answered_and_the_node_keeps_serving(server, cloud, case):
    client, proc, _ = server
    overrides, expected = BAD_REQUESTS[case]
    kwargs = dict(cloud=cloud, num_grasps=3, num_candidates=8, seed=1)
    kwargs.update(overrides)
    if isinstance(kwargs["cloud"], str):
        kwargs["cloud"] = cloud + np.array([3.0, 0.0, 0.0])  # 3 m beyond the object: no arm reaches it
    response = client.generate(**kwargs)
    assert not response.success
    assert expected in response.message, response.message
    assert proc.poll() is None


def test_four_concurrent_clients_get_independent_answers(server):
    _, _, _ = server
    clouds = [object_cloud(xy=(0.57 + 0.02 * i, 0.0), seed=i) for i in range(4)]
    alone, together = {}, {}
    clients = [GraspClient(node_name=f"armaware_client_{i}") for i in range(4)]
    try:
        for i, c in enumerate(clients):
            assert c.wait_until_ready(30.0)
            alone[i] = c.generate(clouds[i], num_grasps=3, num_candidates=16, seed=100 + i)

        def work(i):
            together[i] = clients[i].generate(clouds[i], num_grasps=3, num_candidates=16, seed=100 + i)

        threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120)
        for i in range(4):
            assert together[i].success, together[i].message
            assert [g.wrist_pose for g in together[i].grasps] == [g.wrist_pose for g in alone[i].grasps]
    finally:
        for c in clients:
            c.destroy()


def test_two_hundred_requests_do_not_grow_memory_or_threads(server, cloud):
    client, proc, _ = server
    process = psutil.Process(proc.pid)
    for i in range(20):
        client.generate(cloud, num_grasps=1, num_candidates=2, seed=i + 1)
    rss0, threads0 = process.memory_info().rss, process.num_threads()
    for i in range(200):
        response = client.generate(cloud, num_grasps=1, num_candidates=2, seed=i + 1)
        assert response.candidates == 2
    growth = process.memory_info().rss / rss0 - 1.0
    assert growth < 0.10, f"resident memory grew {growth * 100:.1f} % over 200 requests"
    assert process.num_threads() <= threads0


@pytest.mark.parametrize("param,value", [("weights", "/nonexistent/grasp_model.pt"),
                                         ("scene", "/nonexistent/scene.yaml")])
def test_missing_startup_file_exits_naming_it(param, value):
    proc = subprocess.run([sys.executable, "-m", "armaware_ros.nodes.grasp_server", "--ros-args", "-p",
                           f"{param}:={value}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert value in proc.stderr, proc.stderr
