"""The simulated robot follows trajectories, sees arm-obstacle contacts and keeps the object on its support."""

import numpy as np
import pytest

from armaware_ros.scene.scene_file import load_scene
from armaware_ros.sim.object_camera import ObjectCamera
from armaware_ros.simulated_cell import build_fake_robot, object_entry, support_top


@pytest.fixture(scope="module")
def robot():
    fake, placed = build_fake_robot("ur5", "bench_six_obstacles", "primitive:box:0.05,0.06,0.12", xy=(0.5, -0.1))
    return fake, placed


def test_object_rests_on_the_support_surface(robot):
    fake, placed = robot
    fake.reset()
    z0 = fake.object_position()[2]
    fake.step(0.5)
    assert abs(fake.object_position()[2] - z0) < 2e-3, "object fell or jumped: its resting pose is wrong"
    # The table top of bench_six_obstacles is z = 0.
    assert placed.mesh_in_base().bounds[0][2] == pytest.approx(0.0, abs=1e-6)


def test_camera_sees_the_object_from_the_robot_side(robot):
    _, placed = robot
    camera = ObjectCamera(placed.mesh_table, placed.table_to_base, seed=0)
    cloud = camera.capture()
    assert cloud.shape == (2048, 3)
    lo, hi = placed.mesh_in_base().bounds
    assert np.all(cloud >= lo - 0.01) and np.all(cloud <= hi + 0.01)
    # The robot stands at the origin, so the camera sees the faces toward it, not the far side.
    assert cloud[:, 0].mean() < placed.table_to_base[0, 3]


def test_trajectory_following_reaches_the_goal(robot):
    fake, _ = robot
    fake.reset()
    goal = fake.arm.home.numpy() + np.array([0.4, -0.2, 0.3, 0.1, -0.2, 0.5])
    fake.set_trajectory([(0.5, fake.arm.home.numpy() + 0.5 * (goal - fake.arm.home.numpy())), (1.0, goal)])
    fake.step(1.5)
    np.testing.assert_allclose(fake.arm_positions(), goal, atol=0.01)
    with pytest.raises(ValueError, match="strictly increasing"):
        fake.set_trajectory([(1.0, goal), (0.5, goal)])


def test_execution_reports_arm_collision(robot):
    fake, _ = robot
    fake.reset()
    # Swing the shoulder down through the table: the arm must touch it on the way.
    q = fake.arm.home.numpy().copy()
    q[1] = 0.6
    result = fake.execute_grasp(q, fake.check.hand.config.open_pose)
    assert result.arm_collision and not result.success
    assert "table" in result.collided_with
    with pytest.raises(ValueError, match="outside the joint limits"):
        fake.execute_grasp(q + 100.0, fake.check.hand.config.open_pose)


def test_object_specs_and_support():
    scene = load_scene("bench_six_obstacles")
    assert support_top(scene, np.array([0.5, 0.0])) == pytest.approx(0.0)
    with pytest.raises(ValueError, match="not above the support surface"):
        support_top(scene, np.array([3.0, 0.0]))
    with pytest.raises(ValueError, match="unknown object 'no_such_object'"):
        object_entry("no_such_object")  # looked up in the real dataset manifest


def test_execution_reports_the_robot_running_into_itself():
    # From this start a straight joint line to a wrist-flipped configuration turns wrist 1 back
    # through the forearm (the demo's start and best grasp before the twelfth session).
    fake, _ = build_fake_robot("ur5", "s1_corridor", None)
    fake.reset(np.array([-0.579, -2.338, 2.334, -1.18, -2.282, 2.149]))
    out = fake.execute_grasp(np.array([-0.19, -0.97, 1.99, 1.66, -1.84, 1.99]), fake.check.hand.config.open_pose)
    assert out.arm_collision and not out.success
    assert any(c.startswith("itself (forearm_link / ") for c in out.collided_with), out.collided_with
