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


AWAY = np.array([-0.579, -2.338, 2.334, -1.18, -2.282, 2.149])  # the demo's start before the twelfth session


@pytest.fixture(scope="module")
def corridor_pipeline():
    return GraspPipeline.load("ur5", "s1_corridor")


def test_a_folded_q_star_gets_another_branch_of_the_same_wrist_pose(corridor_pipeline):
    from armaware_ros.evaluation.synthetic_model import box_cloud

    pipe = corridor_pipeline
    sampler = pipe._file_sampler
    # Joint proximity to a configuration in another wrist branch pulls some candidates into folds
    # that the sphere model calls feasible (seed 1: one of 40).
    res = sampler.sample(box_cloud((0.6, 0.0, 0.26)), q_cur=AWAY, num_candidates=40, seed=1,
                         options={"use_joint": True})
    rows = res.feasible & pipe.self_collision.colliding(res.arm_joints, res.hand_joints)
    assert rows.any()
    before = res.arm_joints.copy()
    replaced = pipe._rebranch(sampler, res, rows, AWAY)
    assert len(replaced) >= 1 and set(replaced) <= set(np.flatnonzero(rows))
    assert not pipe.self_collision.colliding(res.arm_joints[replaced], res.hand_joints[replaced]).any()
    assert (np.abs(res.arm_joints[replaced] - before[replaced]).max(axis=1) > 0.1).all()
    assert (res.min_clearance[replaced] > 0).all() and (res.reach_error_m[replaced] < 1e-6).all()
    untouched = np.setdiff1d(np.arange(len(res)), replaced)
    assert np.array_equal(res.arm_joints[untouched], before[untouched])


def test_the_pipeline_returns_no_feasible_grasp_that_collides_with_itself(corridor_pipeline):
    from armaware_ros.evaluation.synthetic_model import box_cloud

    pipe = corridor_pipeline
    for seed in (1, 3):
        result = pipe.generate(GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=40,
                                            num_candidates=40, seed=seed, use_joint_proximity=True, q_reference=AWAY))
        expected = pipe.self_collision.colliding(result.arm_joints, result.hand_joints)
        assert result.self_collision.tolist() == expected.tolist()
        assert not (result.feasible & result.self_collision).any()
        assert result.num_feasible == int(result.feasible.sum())  # all 40 candidates are returned
