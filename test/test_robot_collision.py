"""The robot on its own meshes, against the scene and against itself: what the service's
feasibility stands on (the sphere model over-covers the links and never sees the arm fold into itself)."""

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from armaware_ros.evaluation.judges import CollisionJudge
from armaware_ros.evaluation.synthetic_model import box_cloud
from armaware_ros.grasp_request import GraspRequest
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.pipeline import GraspPipeline
from armaware_ros.scene.scene import Obstacle
from armaware_ros.scene.scene_file import load_scene
from armaware_ros.sim.robot_collision import RobotCollisionCheck

# A UR5 grasp configuration the guided sampler returned in S1 (twelfth session): wrist 1 turned
# back so far that the wrist and the hand base fold into the forearm.
FOLDED = [-0.12, -0.93, 1.94, 1.54, -2.03, 1.97]
START = yaml.safe_load(Path("config/fake_hardware.yaml").read_text())["fake_hardware"]["ros__parameters"][
    "start_configuration"]
AWAY = np.array([-0.579, -2.338, 2.334, -1.18, -2.282, 2.149])  # the demo's start before the twelfth session


@pytest.fixture(scope="module")
def ur5_check():
    return RobotCollisionCheck(load_arm("ur5"))


def test_a_folded_wrist_collides_and_usual_configurations_do_not(ur5_check):
    arm = ur5_check.world.arm
    assert any("forearm_link" in pair for pair in ur5_check.self_pairs(FOLDED))
    hits_obstacle, hits_itself = ur5_check.verdicts(np.array([FOLDED, arm.home.numpy().tolist(), START]))
    assert hits_itself.tolist() == [True, False, False]
    assert not hits_obstacle.any()  # the robot alone: there is nothing else to hit


def test_shallow_contacts_and_finger_contacts_are_not_counted():
    check = RobotCollisionCheck(load_arm("ur5"), self_tolerance=0.5)
    assert not check.self_colliding(np.array([FOLDED]))[0]  # the fold is a few cm deep, not 50
    panda = RobotCollisionCheck(load_arm("panda"))
    assert not panda.self_colliding(panda.world.arm.home.numpy()[None])[0]


def test_bad_shapes_raise(ur5_check):
    with pytest.raises(ValueError, match=r"arm joints must be \(B, 6\)"):
        ur5_check.verdicts(np.zeros((2, 7)))
    with pytest.raises(ValueError, match="3 hand configurations for 2 arm"):
        ur5_check.verdicts(np.zeros((2, 6)), np.zeros((3, 16)))


def test_the_scene_verdict_is_the_benchmark_judges():
    arm, scene = load_arm("ur5"), load_scene("s1_corridor")
    rng = np.random.default_rng(4)
    q = arm.home.numpy() + rng.normal(0.0, 0.8, (60, 6))
    hands = rng.uniform(0.0, 0.5, (60, 16))
    hits_obstacle, _ = RobotCollisionCheck(arm, scene).verdicts(q, hands)
    assert hits_obstacle.any() and not hits_obstacle.all()
    assert np.array_equal(~hits_obstacle, CollisionJudge(arm, scene).collision_free(q, hands))


@pytest.fixture(scope="module")
def corridor_pipeline():
    return GraspPipeline.load("ur5", "s1_corridor")


def test_a_folded_q_star_gets_another_branch_of_the_same_wrist_pose(corridor_pipeline):
    pipe = corridor_pipeline
    sampler = pipe._file_sampler
    check = pipe.collision_check(pipe._file_scene)
    # Joint proximity to a configuration in another wrist branch pulls some candidates into folds
    # that the sphere model calls feasible (seed 5: one of 40 at the UR5's sixteenth-session defaults;
    # seed 1, used before, has none at lambda_s 0.25). The candidates' own start noises: with the
    # shared start noise pool (twenty-fourth session) none of this request's 40 is folded.
    res = sampler.sample(box_cloud((0.6, 0.0, 0.26)), q_cur=AWAY, num_candidates=40, seed=5,
                         options={"use_joint": True, "start_noise_choices": 1})
    rows = res.feasible & check.self_colliding(res.arm_joints, res.hand_joints)
    assert rows.any()
    before = res.arm_joints.copy()
    alone = copy.deepcopy(res)
    replaced = pipe._rebranch(sampler, check, res, rows, AWAY)
    assert len(replaced) >= 1 and set(replaced) <= set(np.flatnonzero(rows))
    hits_obstacle, hits_itself = check.verdicts(res.arm_joints[replaced], res.hand_joints[replaced])
    assert not (hits_obstacle | hits_itself).any()
    assert (np.abs(res.arm_joints[replaced] - before[replaced]).max(axis=1) > 0.1).all()
    assert (res.reach_error_m[replaced] < 1e-6).all()
    untouched = np.setdiff1d(np.arange(len(res)), replaced)
    assert np.array_equal(res.arm_joints[untouched], before[untouched])
    # one candidate alone (padded to two rows for the hand's compiled helpers) gets the same branch
    first = np.zeros_like(rows)
    first[replaced[0]] = True
    assert pipe._rebranch(sampler, check, alone, first, AWAY).tolist() == [replaced[0]]
    np.testing.assert_allclose(alone.arm_joints[replaced[0]], res.arm_joints[replaced[0]])
    assert alone.min_clearance[replaced[0]] == pytest.approx(res.min_clearance[replaced[0]], abs=1e-6)


@pytest.mark.parametrize("collision_check", ["meshes", "spheres"])
def test_no_feasible_grasp_has_the_robot_in_the_scene_or_in_itself(corridor_pipeline, collision_check):
    pipe = corridor_pipeline
    check = pipe.collision_check(pipe._file_scene)
    for seed in (1, 3):
        result = pipe.generate(GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=40,
                                            num_candidates=40, seed=seed, use_joint_proximity=True, q_reference=AWAY),
                               collision_check=collision_check)
        hits_obstacle, hits_itself = check.verdicts(result.arm_joints, result.hand_joints)
        assert result.self_collision.tolist() == hits_itself.tolist()
        assert not (result.feasible & result.self_collision).any()
        assert result.num_feasible == int(result.feasible.sum())  # all 40 candidates are returned
        if collision_check == "meshes":
            assert not (result.feasible & hits_obstacle).any()
        else:
            assert (result.min_clearance[result.feasible] > 0).all()
        # every candidate is feasible, out of reach, in the scene, or feasible but for itself
        assert (result.num_feasible + result.num_unreachable_total + result.num_colliding_total
                + result.num_self_colliding_total) == result.candidates
        lower, upper = pipe.arm.lower.numpy() - 1e-9, pipe.arm.upper.numpy() + 1e-9
        inside = ((result.arm_joints >= lower) & (result.arm_joints <= upper)).all(1)
        reached = (result.reach_error_m <= 0.005) & (result.reach_error_rad <= 0.02) & inside
        assert result.num_unreachable_total == int((~reached).sum())
        if collision_check == "meshes":
            assert result.num_colliding_total == int((hits_obstacle & reached).sum())
            counts = result.collision_counts
            assert all(1 <= n <= result.num_colliding_total for n in counts.values())
            assert (sum(counts.values()) >= result.num_colliding_total) and list(counts.values()) == sorted(
                counts.values(), reverse=True)
        else:
            assert result.collision_counts is None
        if result.num_colliding_total:
            assert f"{result.num_colliding_total} reached with the robot in the scene" in result.infeasibility_summary()


def test_the_start_noise_choice_and_the_guided_steps_are_set_per_request(corridor_pipeline):
    request = GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=40, num_candidates=40, seed=2)
    default = corridor_pipeline.generate(request).wrist_poses
    kept = {"start_noise_evaluator": -1.0, "unguided_first_fraction": -1.0, "iterations_until_feasible": None}
    np.testing.assert_array_equal(corridor_pipeline.generate(request, **kept).wrist_poses, default)
    # each against the UR5's defaults (shared, 0.05, 0.4, off)
    for change in ({"start_noise_pool": "candidate"}, {"start_noise_evaluator": 0.0}, {"unguided_first_fraction": 0.0},
                   {"iterations_until_feasible": True}):
        assert not np.array_equal(corridor_pipeline.generate(request, **change).wrist_poses, default), change
    with pytest.raises(ValueError, match="start_noise_pool"):
        corridor_pipeline.generate(request, start_noise_pool="global")
    with pytest.raises(ValueError, match="unguided_first_fraction"):
        corridor_pipeline.generate(request, unguided_first_fraction=1.0)


def test_meshes_accept_grasps_the_spheres_over_cover(corridor_pipeline):
    """The same candidates (same seed): every grasp the spheres call feasible stays feasible on the
    meshes unless the meshes see a collision, and some the spheres reject are clear on the meshes.
    Without the guidance after the fit, which moves the sphere-infeasible candidates until the
    spheres clear them and so leaves the spheres less to reject."""
    pipe = corridor_pipeline
    check = pipe.collision_check(pipe._file_scene)
    mesh_feasible = sphere_feasible = gained = 0
    for seed in (2, 4, 5):  # over a few requests: in one, the spheres may happen to reject nothing the meshes clear
        request = GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=40, num_candidates=40, seed=seed)
        meshes, spheres = (pipe.generate(request, collision_check=c, guidance_after_fit=0)
                           for c in ("meshes", "spheres"))
        if seed == 2:  # the default takes its steps after the fit
            assert not np.array_equal(pipe.generate(request).wrist_poses, meshes.wrist_poses)
        by_pose = {m.tobytes(): f for m, f in zip(meshes.wrist_poses, meshes.feasible, strict=True)}
        on_meshes = np.array([by_pose[s.tobytes()] for s in spheres.wrist_poses])
        gained += int((on_meshes & ~spheres.feasible).sum())
        lost = spheres.feasible & ~on_meshes  # the meshes must see the robot in the scene there
        if lost.any():
            hits_obstacle, _ = check.verdicts(spheres.arm_joints[lost], spheres.hand_joints[lost])
            assert hits_obstacle.all()
        mesh_feasible, sphere_feasible = mesh_feasible + meshes.num_feasible, sphere_feasible + spheres.num_feasible
    assert mesh_feasible > sphere_feasible and gained > 0
    with pytest.raises(ValueError, match="collision_check must be one of"):
        pipe.generate(request, collision_check="voxels")


def test_request_obstacles_are_in_the_mesh_check(corridor_pipeline):
    """A request's obstacle around the object: the mesh check holds it, so nothing is feasible."""
    pipe = corridor_pipeline
    pose = np.eye(4)
    pose[:3, 3] = (0.6, 0.0, 0.26)
    block = Obstacle(id="request_block", kind="box", pose=pose, size=(0.3, 0.3, 0.3))
    check = pipe.collision_check(pipe.scene.compose([block]))
    assert any(o.id == "request_block" for o in check.scene.obstacles)
    assert pipe.collision_check(pipe.scene.compose([block])) is check  # the same obstacles: kept
    larger = Obstacle(id="request_block", kind="box", pose=pose, size=(0.3, 0.3, 0.4))
    assert pipe.collision_check(pipe.scene.compose([larger])) is not check
    result = pipe.generate(GraspRequest(points_base=box_cloud((0.6, 0.0, 0.26)), num_grasps=5, num_candidates=10,
                                        extra_obstacles=[block]))
    assert result.num_feasible == 0
    assert not pipe.collision_check(pipe._file_scene).scene.obstacles[-1].id.startswith("request")


def test_a_mesh_obstacle_is_served_by_the_sphere_verdict_and_refused_by_the_mesh_one(corridor_pipeline):
    import trimesh

    from armaware_ros.scene.mesh_sdf import MeshSdf

    pipe = corridor_pipeline
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    pose = np.eye(4)
    pose[:3, 3] = [0.5, 0.35, 0.3]
    crate = Obstacle("crate", "mesh", pose, mesh=MeshSdf(box.vertices, box.faces))
    request = GraspRequest(points_base=box_cloud((0.59, 0.0, 0.25)), num_grasps=4, num_candidates=16,
                           extra_obstacles=[crate])
    ranked = pipe.generate(request, collision_check="spheres")
    assert len(ranked.feasible) == 4
    assert not (ranked.feasible & ranked.self_collision).any()
    with pytest.raises(ValueError, match="mesh obstacles.*collision_check 'spheres'"):
        pipe.generate(request, collision_check="meshes")


def test_obstacle_penetrations_name_the_parts_where_the_verdict_hits():
    arm, scene = load_arm("ur5"), load_scene("s1_corridor")
    rng = np.random.default_rng(4)
    q = arm.home.numpy() + rng.normal(0.0, 0.8, (60, 6))
    hands = rng.uniform(0.0, 0.5, (60, 16))
    check = RobotCollisionCheck(arm, scene)
    hits_obstacle, _ = check.verdicts(q, hands)
    where = check.obstacle_penetrations(q, hands)
    assert [bool(w) for w in where] == hits_obstacle.tolist()
    assert hits_obstacle.any() and not hits_obstacle.all()
    # the pairs and depths are those of MuJoCo's contacts, deepest per pair
    for qi, hi, w in zip(q, hands, where, strict=True):
        check.world.set_configuration(qi, hi)
        deep = [c for c in check.world.contacts() if c.distance < -check.obstacle_tolerance]
        assert set(w) == {(c.robot_body, c.other) for c in deep}
        if deep:
            assert max(w.values()) == -min(c.distance for c in deep)
    ids = {o.id for o in scene.obstacles}
    bodies = {check.world.model.body(i).name for i in range(check.world.model.nbody)}
    for w in where:
        for (body, obstacle), depth in w.items():
            assert body in bodies and obstacle in ids and depth > 0.0
    counts = RobotCollisionCheck.pair_counts(where)
    assert sum(1 for w in where if w) <= sum(counts.values())
    assert all(pair.split(" / ")[0] == "hand" or not pair.startswith("mounted_") for pair in counts)
    # a tolerance deeper than every contact leaves nothing
    deepest = max(d for w in where for d in w.values())
    assert not any(RobotCollisionCheck(arm, scene, obstacle_tolerance=deepest + 1e-6).obstacle_penetrations(q, hands))
