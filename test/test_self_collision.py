"""The robot against itself on its own meshes: what the sphere model and the guidance do not see."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from armaware_ros.grasp_request import GraspRequest
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.pipeline import GraspPipeline
from armaware_ros.sim.self_collision import SelfCollisionCheck

# A UR5 grasp configuration the guided sampler returned in S1 (twelfth session): wrist 1 turned
# back so far that the wrist and the hand base fold into the forearm.
FOLDED = [-0.12, -0.93, 1.94, 1.54, -2.03, 1.97]
START = yaml.safe_load(Path("config/fake_hardware.yaml").read_text())["fake_hardware"]["ros__parameters"][
    "start_configuration"]


@pytest.fixture(scope="module")
def ur5_check():
    return SelfCollisionCheck(load_arm("ur5"))


def test_a_folded_wrist_collides_and_usual_configurations_do_not(ur5_check):
    arm = ur5_check.world.arm
    assert any("forearm_link" in pair for pair in ur5_check.pairs(FOLDED))
    verdict = ur5_check.colliding(np.array([FOLDED, arm.home.numpy().tolist(), START]))
    assert verdict.tolist() == [True, False, False]


def test_shallow_contacts_and_finger_contacts_are_not_counted():
    check = SelfCollisionCheck(load_arm("ur5"), tolerance=0.5)
    assert not check.colliding(np.array([FOLDED]))[0]  # the fold is a few cm deep, not 50
    panda = SelfCollisionCheck(load_arm("panda"))
    assert not panda.colliding(panda.world.arm.home.numpy()[None])[0]


def test_bad_shapes_raise(ur5_check):
    with pytest.raises(ValueError, match=r"arm joints must be \(B, 6\)"):
        ur5_check.colliding(np.zeros((2, 7)))
    with pytest.raises(ValueError, match="3 hand configurations for 2 arm"):
        ur5_check.colliding(np.zeros((2, 6)), np.zeros((3, 16)))


def test_the_pipeline_ranks_self_colliding_grasps_as_infeasible():
    from armaware_ros.evaluation.synthetic_model import box_cloud

    pipe = GraspPipeline.load("ur5", "s1_corridor")
    # Joint proximity to a configuration in another wrist branch pulls some candidates into folds
    # that the sphere model calls feasible (seed 1: one of them).
    away = np.array([-0.579, -2.338, 2.334, -1.18, -2.282, 2.149])
    result = pipe.generate(GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=40, num_candidates=40,
                                        seed=1, use_joint_proximity=True, q_reference=away))
    expected = pipe.self_collision.colliding(result.arm_joints, result.hand_joints)
    assert result.self_collision.tolist() == expected.tolist()
    assert result.num_self_colliding_total >= 1
    assert not (result.feasible & result.self_collision).any()
    assert result.num_feasible == int(result.feasible.sum())  # all 40 candidates are returned
