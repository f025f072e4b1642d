"""Metrics formulas and the MuJoCo judges (collision on the robot's meshes, execution check frames)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from armaware_ros.data.objects import ObjectEntry, rest_pose
from armaware_ros.evaluation.judges import CollisionJudge, GraspJudge
from armaware_ros.evaluation.metrics import GraspVerdicts, compute_metrics
from armaware_ros.geometry.pose_vector import matrix_to_pose7
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.scene.scene import Obstacle, Scene


def test_metric_formulas_on_hand_made_verdicts():
    v = GraspVerdicts()
    # object 0: 4 grasps; feasible = [T, F, T, F]; success on the first only
    v.add(0, [1, 0, 1, 1], [1, 0, 1, 0], [1, 1, 1, 0], [1, 0, 0, 0], [0.1, 0.2, 0.3, 0.4])
    # object 1: 2 grasps, none feasible
    v.add(1, [0, 0], [0, 1], [1, 1], [0, 0], [0.5, 0.6])
    m = compute_metrics(v)
    assert m["CFR"] == pytest.approx(100 * 3 / 6)
    assert m["RFR"] == pytest.approx(100 * 5 / 6)
    assert m["FR"] == pytest.approx(100 * 2 / 6)
    assert m["GSR"] == pytest.approx(50.0)
    assert m["SR"] == pytest.approx(m["FR"] * m["GSR"] / 100)
    assert m["OSR"] == pytest.approx(50.0)
    assert m["AJP"] == pytest.approx(0.1)
    assert m["sphere_disagreement_pct"] == pytest.approx(100 * 2 / 6)
    assert compute_metrics(v, joint_proximity=False)["AJP"] is None
    assert "FR_self_free" not in m  # per-grasp files from before the self verdict was recorded


def test_self_collision_metrics_where_recorded():
    v = GraspVerdicts()
    # feasible = [T, F, T, T]; the third folds into itself
    v.add(0, [1, 0, 1, 1], [1, 0, 1, 1], [1, 1, 1, 1], [1, 0, 0, 1], [0.0] * 4, [0, 1, 1, 0])
    m = compute_metrics(v)
    assert m["FR"] == pytest.approx(75.0) and m["FR_self_free"] == pytest.approx(50.0)
    assert m["self_colliding_of_feasible_pct"] == pytest.approx(100 / 3)
    v.add(1, [1], [1], [1], [0], [0.0])  # an object without the verdict: not reported at all
    assert "FR_self_free" not in compute_metrics(v)


def test_gsr_is_undefined_without_feasible_grasps():
    v = GraspVerdicts()
    v.add(0, [0, 0], [0, 0], [1, 1], [0, 0], [0, 0])
    m = compute_metrics(v)
    assert m["GSR"] is None and m["FR"] == 0.0 and m["OSR"] == 0.0


def test_collision_judge_uses_the_robot_meshes():
    arm = load_arm("ur5")
    home = arm.home.numpy()
    hand = arm.hand.open_pose.numpy()
    wrist = arm.wrist_pose(arm.home.unsqueeze(0))[0].numpy()
    forearm = arm.fk(arm.home).p[arm.tree.frame_index("forearm_link")].numpy()
    far = Obstacle("far_box", "box", np.eye(4), size=(0.1, 0.1, 0.1))
    far.pose[:3, 3] = [2.0, 2.0, 2.0]
    at_hand = Obstacle("at_hand", "box", np.eye(4), size=(0.05, 0.05, 0.05))
    at_hand.pose[:3, 3] = wrist[:3, 3]
    at_forearm = Obstacle("at_forearm", "sphere", np.eye(4), radius=0.03)
    at_forearm.pose[:3, 3] = forearm
    q = np.stack([home, home])
    h = np.stack([hand, hand])
    assert CollisionJudge(arm, Scene([far])).collision_free(q, h).all()
    assert not CollisionJudge(arm, Scene([far, at_hand])).collision_free(q, h).any()
    assert not CollisionJudge(arm, Scene([at_forearm])).collision_free(q, h).any()
    free, itself = CollisionJudge(arm, Scene([far])).verdicts(np.stack([home, [-0.12, -0.93, 1.94, 1.54, -2.03, 1.97]]),
                                                              h)
    assert free.all() and itself.tolist() == [False, True]  # the second: wrist folded into the forearm


def test_grasp_judge_expresses_the_wrist_pose_in_the_object_frame():
    import trimesh

    from armaware_ros.data.objects import primitive_mesh

    spec = "primitive:box:0.05,0.05,0.08"
    T = rest_pose(primitive_mesh(spec))
    entry = ObjectEntry(id="box_test", family="box", mesh=spec, scale=1.0, rest_pose=T.tolist(), split="test")
    judge = GraspJudge()
    placement = np.eye(4)
    placement[:3, :3] = trimesh.transformations.rotation_matrix(0.7, [0, 0, 1])[:3, :3]
    placement[:3, 3] = [0.6, -0.1, 0.2]
    table_pose = np.eye(4)
    table_pose[:3, 3] = [-0.09, 0.0, 0.05]  # palm_link beside the box, fingers up
    joints = np.asarray(judge.check.hand.config.open_pose)
    ok, why = judge.success(entry, placement, (placement @ table_pose)[None], joints[None])
    direct = judge.check.check(judge.world(entry), matrix_to_pose7(torch.as_tensor(table_pose)).numpy(), joints)
    assert ok[0] == direct.success and why[0] == direct.reason
