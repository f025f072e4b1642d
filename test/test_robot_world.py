"""The MuJoCo robot world agrees with the arm's kinematics and sees real collisions."""

import numpy as np
import pytest
import torch

from armaware_ros.kinematics.arm import load_arm
from armaware_ros.scene.scene import Obstacle, Scene
from armaware_ros.sim.robot_world import RobotWorld


@pytest.mark.parametrize("arm_name", ["ur5", "panda"])
def test_mujoco_wrist_pose_matches_arm_fk(arm_name):
    arm = load_arm(arm_name)
    world = RobotWorld(arm, Scene([], name="empty"))
    rng = np.random.default_rng(0)
    lower, upper = arm.lower.numpy(), arm.upper.numpy()
    for _ in range(10):
        q = rng.uniform(np.maximum(lower, -3.0), np.minimum(upper, 3.0))
        world.set_configuration(q, np.zeros(16))
        expected = arm.wrist_pose(torch.tensor(q, dtype=torch.float64)).numpy()
        np.testing.assert_allclose(world.wrist_pose(), expected, atol=1e-6)


def test_collision_with_an_obstacle_on_the_forearm():
    arm = load_arm("ur5")
    q = arm.home.numpy()
    probe = RobotWorld(arm, Scene([], name="empty"))
    probe.set_configuration(q)
    elbow = probe.data.xpos[probe.model.body("forearm_link").id].copy()
    ball = np.eye(4)
    ball[:3, 3] = elbow
    hit = RobotWorld(arm, Scene([Obstacle("ball", "sphere", ball, radius=0.08)], name="hit"))
    assert hit.in_collision(q)
    assert {c.other for c in hit.contacts()} == {"ball"}
    ball[:3, 3] = elbow + np.array([0.0, 0.0, 2.0])
    miss = RobotWorld(arm, Scene([Obstacle("ball", "sphere", ball, radius=0.08)], name="miss"))
    assert not miss.in_collision(q)


@pytest.mark.parametrize("arm_name", ["ur5", "panda"])
def test_nothing_of_the_urdf_beyond_the_flange_only_the_mounted_hand(arm_name):
    # The Panda URDF carries the Franka gripper on panda_link8; the Allegro hand replaces it.
    arm = load_arm(arm_name)
    world = RobotWorld(arm, Scene([], name="empty"))
    robot = {name for name, is_robot in zip(world._body_names, world._robot_body, strict=True) if is_robot}
    assert not {"panda_hand", "panda_leftfinger", "panda_rightfinger"} & robot
    beyond = {name for name in robot if not name.startswith("mounted_")} - set(arm.tree.frame_names)
    assert beyond <= {"ee_link", "base"}, beyond  # the UR URDF's frame-only links
    world.set_configuration(arm.home.numpy(), None)
    assert world.self_contacts() == []
