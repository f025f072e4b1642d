"""The guided sampler: closed-form gradients, options, reproducibility, and guided FR > RS FR.

Uses the real arm / scene / sampler code and a grasp model trained in seconds on a
synthetic approach distribution (armaware_ros.evaluation.synthetic_model), so that it runs
before the shipped weights exist.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from armaware_ros.evaluation.synthetic_model import box_cloud, synthetic_grasp_model
from armaware_ros.guidance import ArmAwareSampler, load_sampler_options
from armaware_ros.guidance.arm_value import PRUNE_MIN_POSES, ArmConstraints, CostWeights
from armaware_ros.guidance.context import compiles_models
from armaware_ros.guidance.denoising import guidance_after_fit, iterations_rows, pose_guidance, splits_batch
from armaware_ros.guidance.pose_gradient import (
    apply_twist,
    gradient_at_pivot,
    palm_point_nullspace,
    twist_step,
    twist_step_to_vector,
    twist_to_vector_gradient,
)
from armaware_ros.guidance.start_noise import choice_schedule, choose_start, choose_start_noise, reused_steps
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.model.normalization import PoseNormalizer
from armaware_ros.scene.scene_file import load_scene

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def ur5():
    return load_arm("ur5")


@pytest.fixture(scope="module")
def corridor_sampler(ur5):
    return ArmAwareSampler(synthetic_grasp_model(), ur5, "s1_corridor")


def _perturb(x: torch.Tensor, xi: torch.Tensor) -> torch.Tensor:
    """(Exp(w) R, p + v) for twists xi = (v, w)."""
    from pytorch_kinematics import transforms as pkt

    out = x.clone()
    out[:, :3, :3] = pkt.so3_exp_map(xi[:, 3:]) @ x[:, :3, :3]
    out[:, :3, 3] = x[:, :3, 3] + xi[:, :3]
    return out


def test_options_defaults_overrides_and_errors():
    o = load_sampler_options()
    assert o.num_inference_steps == 10 and o.gradient_at == "x0"
    assert load_sampler_options(kappa=50.0).kappa == 50.0
    with pytest.raises(ValueError, match="unknown sampler option"):
        load_sampler_options(kapa=1.0)
    with pytest.raises(ValueError, match="alpha"):
        o.replace(alpha=1.5)
    with pytest.raises(ValueError, match="gradient_at"):
        o.replace(gradient_at="noise")
    for key, bad in (("guidance_space", "twist"), ("guidance_pivot", "palm"), ("apply_at", "x1"),
                     ("step_schedule", "cosine"), ("guidance_iterations", 0), ("max_step_m", 0.0),
                     ("max_step_rad_end", 0.0), ("unguided_final_steps", -1), ("max_step_m_after_fit", 0.0),
                     ("unguided_first_fraction", 1.0), ("self_recurrence", -1), ("self_recurrence_steps", -1),
                     ("self_recurrence_noise", "none")):
        with pytest.raises(ValueError, match=key):
            o.replace(**{key: bad})
    with pytest.raises(ValueError, match="max_step_rad_end"):
        o.replace(max_step_rad=None, max_step_rad_end=0.1)


def test_shipped_per_arm_options_and_the_sampler_uses_its_arms(ur5):
    def arm_keys(o):
        return (o.guidance_length, o.max_step_rad, o.unguided_final_steps, o.guidance_after_fit, o.lambda_s,
                o.guidance_iterations, o.eta_lambda, o.iterations_until_feasible)

    # config/sampler.yaml, arms.ur5
    ur5_keys = (0.05, 2.0, 1, 20, 0.25, 2, 0.0, False)
    assert arm_keys(load_sampler_options(arm="ur5")) == ur5_keys
    # arms.panda: no dual update, 20 steps after the fit (twenty-seventh session), iterations until
    # feasible (twenty-eighth); the rest the top level's
    assert arm_keys(load_sampler_options()) == (0.1, 0.2, 0, 5, 1.0, 5, 300.0, False)
    assert arm_keys(load_sampler_options(arm="panda")) == (0.1, 0.2, 0, 20, 1.0, 5, 0.0, True)
    sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, "s1_corridor")
    assert arm_keys(sampler.options) == ur5_keys
    cloud = box_cloud((0.59, 0.0, 0.25))
    base = sampler.sample(cloud, num_candidates=8, seed=1)
    # a dict of overrides starts from the sampler's per-arm options, not from the file's top level
    same = sampler.sample(cloud, num_candidates=8, seed=1, options={"kappa": sampler.options.kappa})
    np.testing.assert_array_equal(base.pose_vectors, same.pose_vectors)


def test_per_arm_options(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("kappa: 50.0\narms:\n  ur5: {kappa: 20.0}\n")
    assert load_sampler_options(f, arm="ur5").kappa == 20.0 and load_sampler_options(f, arm="x").kappa == 50.0
    assert load_sampler_options(f, arm="ur5", kappa=7.0).kappa == 7.0  # overrides win
    f.write_text("arms:\n  ur5: {kapa: 20.0}\n")
    with pytest.raises(ValueError, match="arms.ur5"):
        load_sampler_options(f)
    f.write_text("arms: [ur5]\n")
    with pytest.raises(ValueError, match="'arms' must map"):
        load_sampler_options(f)


def test_rotation_clip_schedule():
    o = load_sampler_options(max_step_rad=1.0, max_step_rad_end=None)
    assert [o.rotation_clip(i) for i in (0, 9, None)] == [1.0, 1.0, 1.0]
    s = o.replace(max_step_rad_end=0.1)
    assert s.rotation_clip(0) == 1.0 and s.rotation_clip(None) == 0.1
    assert s.rotation_clip(9) == pytest.approx(0.1) and s.rotation_clip(3) == pytest.approx(0.7)


def test_translation_clip_after_the_fit():
    o = load_sampler_options(max_step_m=0.001, max_step_m_after_fit=None)
    assert [o.translation_clip(i) for i in (0, 9, None)] == [0.001, 0.001, 0.001]
    s = o.replace(max_step_m_after_fit=0.005)
    assert [s.translation_clip(i) for i in (0, 9, None)] == [0.001, 0.001, 0.005]


def test_guided_denoising_steps():
    o = load_sampler_options(num_inference_steps=10, guided_steps=None, unguided_first_fraction=0.0,
                             unguided_final_steps=0)
    assert all(o.guides_step(i) for i in range(10))
    assert [i for i in range(10) if o.replace(unguided_final_steps=2).guides_step(i)] == list(range(8))
    assert [i for i in range(10) if o.replace(guided_steps=3).guides_step(i)] == [0, 1, 2]
    assert [i for i in range(10) if o.replace(unguided_first_fraction=0.4, unguided_final_steps=1).guides_step(i)] == \
        [4, 5, 6, 7, 8]
    assert [i for i in range(5) if o.replace(num_inference_steps=5, unguided_first_fraction=0.4).guides_step(i)] == \
        [2, 3, 4]
    assert not any(o.replace(guided_steps=9, unguided_final_steps=10).guides_step(i) for i in range(10))


def test_self_recurrence_rounds_per_step():
    o = load_sampler_options(num_inference_steps=10, guided_steps=None, unguided_first_fraction=0.0,
                             unguided_final_steps=1, self_recurrence=2)
    assert [o.recurrences(i) for i in range(10)] == [2] * 9 + [0]  # never at an unguided step
    assert [o.replace(self_recurrence_steps=3).recurrences(i) for i in range(10)] == [2, 2, 2] + [0] * 7
    assert not any(o.replace(self_recurrence=0).recurrences(i) for i in range(10))


def test_self_recurrence_is_seeded_and_records_one_row_per_step(corridor_sampler):
    """The re-noised rounds draw their noise from the request's seed: the same seed gives the
    same grasps, and the history keeps one row per denoising step (the step's last round)."""
    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = {"self_recurrence": 1}
    a = corridor_sampler.sample(cloud, num_candidates=8, seed=4, options=opts, record_history=True)
    b = corridor_sampler.sample(cloud, num_candidates=8, seed=4, options=opts)
    np.testing.assert_array_equal(a.pose_vectors, b.pose_vectors)
    assert a.history["f_colli"].shape == (10, 8)
    base = corridor_sampler.sample(cloud, num_candidates=8, seed=4, options={"self_recurrence": 0})
    off = corridor_sampler.sample(cloud, num_candidates=8, seed=4, options={"self_recurrence": 1,
                                                                             "self_recurrence_steps": 0})
    np.testing.assert_array_equal(base.pose_vectors, off.pose_vectors)


def test_guided_sampling_that_guides_no_step_warns_once(corridor_sampler, caplog):
    """The UR5's unguided final step with one denoising step (grasp_server ddim_steps:=1) leaves
    the loop unguided: the sampler says so, once per setting, and still samples."""
    cloud = box_cloud((0.6, 0.0, 0.05), seed=0)
    with caplog.at_level("WARNING", logger="armaware_ros.guidance.guided_sampler"):
        for _ in range(2):
            res = corridor_sampler.sample(cloud, num_candidates=4, seed=0,
                                          options={"num_inference_steps": 1, "unguided_final_steps": 1})
        corridor_sampler.sample(cloud, num_candidates=4, seed=0, options={"num_inference_steps": 2,
                                                                          "unguided_final_steps": 1})
    warned = [r.getMessage() for r in caplog.records if "guides none of its denoising steps" in r.getMessage()]
    assert len(warned) == 1 and "num_inference_steps=1" in warned[0], warned
    assert res.wrist_poses.shape == (4, 4, 4)


def test_the_compiled_path_fills_the_scene_caches_first_and_leaves_mesh_scenes_unpacked(ur5, tmp_path):
    import trimesh

    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    c._prepare_caches()  # before the first compiled call: graphs traced on empty caches guard on them
    assert c._kernel._packed is not None and c._kernel._packed[0] is c.scene
    assert {key[0] for key in c.scene._stacked} == {torch.float32, torch.float64}
    trimesh.creation.box(extents=(0.2, 0.2, 0.2)).export(tmp_path / "box.stl")
    (tmp_path / "scene.yaml").write_text(
        f"obstacles:\n  - {{id: m, type: mesh, file: {tmp_path / 'box.stl'}, pose: {{xyz: [0.5, 0.0, 0.3]}}}}\n")
    meshes = ArmConstraints(ur5, load_scene(tmp_path / "scene.yaml"), hand_spheres=True)
    meshes._prepare_caches()  # the clearance kernel refuses to pack meshes; a mesh scene is queried instead
    assert meshes._kernel._packed is None


def test_closed_form_gradient_matches_finite_differences(ur5):
    """Collision + joint terms at reachable poses, tiny damping: grad g equals dg/dxi."""
    scene = load_scene("s1_corridor")
    c = ArmConstraints(ur5, scene, hand_spheres=True)
    gen = torch.Generator().manual_seed(3)
    q = torch.tensor([0.0, -1.0, 1.6, -2.2, -1.5708, 0.0], dtype=torch.float64) + 0.2 * torch.randn(
        24, 6, generator=gen, dtype=torch.float64)
    x = ur5.wrist_pose(q)
    q_cur = torch.tensor([0.1, -1.2, 1.5, -1.9, -1.5, 0.2], dtype=torch.float64)
    w = CostWeights(lambda_c=torch.tensor(3.0), kappa=30.0, lambda_q=1e-5, lambda_s=0.5)
    val = c.evaluate(x, w, q_cur=q_cur, q_ref=q_cur, gradient=True)
    eps = 1e-4  # the scene SDF is evaluated in float32
    fd = torch.zeros(x.shape[0], 6, dtype=torch.float64)
    same = torch.ones(x.shape[0], dtype=torch.bool)
    for i in range(6):
        xi = torch.zeros(x.shape[0], 6, dtype=torch.float64)
        xi[:, i] = eps
        hi = c.evaluate(_perturb(x, xi), w, q_cur=q_cur, q_ref=q_cur, gradient=False)
        lo = c.evaluate(_perturb(x, -xi), w, q_cur=q_cur, q_ref=q_cur, gradient=False)
        same &= (hi.branch == val.branch) & (lo.branch == val.branch)
        fd[:, i] = (hi.f - lo.f) / (2 * eps)
    assert same.sum() >= 12
    err = (val.grad_twist[same] - fd[same]).norm(dim=-1)
    scale = fd[same].norm(dim=-1).clamp_min(1e-3)
    rel = err / scale
    # The min over spheres is not smooth where the closest sphere changes: allow a few such poses.
    assert float((rel < 2e-3).double().mean()) >= 0.8, rel
    assert float(rel.median()) < 2e-4, rel


def test_robot_spheres_are_the_sphere_model_the_evaluation_uses(ur5):
    """ArmConstraints.robot_spheres (PD's projection differentiates it): its arm spheres give the
    clearance arm_clearance gives, its hand spheres the one hand_clearance gives."""
    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    gen = torch.Generator().manual_seed(5)
    q = torch.tensor([0.0, -1.0, 1.6, -2.2, -1.5708, 0.0], dtype=torch.float64) + 0.4 * torch.randn(
        16, 6, generator=gen, dtype=torch.float64)
    hand = torch.rand(16, ur5.hand.dof, generator=gen, dtype=torch.float64) * 0.8
    fk = ur5.fk(q)
    centres, radii, frames = c.robot_spheres(fk, hand)
    n_arm = ArmConstraints(ur5, c.scene, hand_spheres=False).robot_spheres(fk)[1].shape[0]
    assert 0 < n_arm < radii.shape[0]
    assert centres.shape == (16, radii.shape[0], 3) and frames.shape == radii.shape
    assert (frames[n_arm:] == ur5.wrist_frame).all()
    d = c.sphere_distance(centres) - radii
    arm, _ = c.arm_clearance(type(fk)(fk.R[:, None], fk.p[:, None]))
    torch.testing.assert_close(d[:, :n_arm].min(-1).values, arm[:, 0], atol=1e-5, rtol=0)
    hand_d, _ = c.hand_clearance(ur5.wrist_pose(q), ur5.hand.sphere_centres(hand))
    torch.testing.assert_close(d[:, n_arm:].min(-1).values, hand_d, atol=1e-5, rtol=0)


def test_compiled_evaluation_matches_the_eager_one(ur5):
    """SamplerOptions.compile_constraints: the torch.compile'd evaluation gives the same q*, g
    and gradient (float64 throughout, the clearance kernel in float32 either way)."""
    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    gen = torch.Generator().manual_seed(5)
    q = torch.tensor([0.0, -1.0, 1.6, -2.2, -1.5708, 0.0], dtype=torch.float64) + 0.3 * torch.randn(
        16, 6, generator=gen, dtype=torch.float64)
    x = ur5.wrist_pose(q)
    x[:, :3, 3] += 0.3 * torch.rand(16, 3, generator=gen, dtype=torch.float64)  # some out of reach
    q_cur = torch.tensor([0.1, -1.2, 1.5, -1.9, -1.5, 0.2], dtype=torch.float64)
    w = CostWeights(lambda_c=torch.full((16,), 30.0, dtype=torch.float64))
    eager = c.evaluate(x, w, q_cur=q_cur)
    compiled = c.evaluate_compiled(x, w, q_cur=q_cur)
    assert c._compiled_evaluate.compiled, "the compiled path fell back to eager evaluation"
    unchecked = c.evaluate_compiled(x, w, q_cur=q_cur, check=False)  # the sampler's call: the same graph
    assert torch.equal(unchecked.f, compiled.f) and torch.equal(unchecked.grad_twist, compiled.grad_twist)
    bad = x.clone()
    bad[0, 0, 3] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        c.evaluate_compiled(bad, w, q_cur=q_cur)
    torch.testing.assert_close(compiled.branch, eager.branch)
    # the float32 clearance kernel may round differently inside the larger compiled graph
    torch.testing.assert_close(compiled.f, eager.f, rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(compiled.grad_twist, eager.grad_twist, rtol=1e-4, atol=1e-5)
    assert eager.clearance.lt(0).any()  # the collision branch of the gradient is exercised


def _poses_near_the_arm(ur5, B: int, seed: int, far: int):
    """B wrist poses of configurations near a working pose, the first `far` moved 0.3 m out of
    reach, random hand joints, and the generator that drew them."""
    gen = torch.Generator().manual_seed(seed)
    q = torch.tensor([0.0, -1.0, 1.6, -2.2, -1.5708, 0.0], dtype=torch.float64) + 0.5 * torch.randn(
        B, 6, generator=gen, dtype=torch.float64)
    x = ur5.wrist_pose(q)
    x[:far, :3, 3] += 0.3  # out of reach
    hand = 0.3 * torch.rand(B, 16, generator=gen, dtype=torch.float64)
    return x, hand, gen


def test_compiled_evaluation_of_a_large_batch_keeps_the_branch_pruning(ur5):
    """From PRUNE_MIN_POSES poses on, evaluate_compiled runs two graphs around the eager pruned
    clearance: the same q*, g and gradient as the eager evaluation, through both graphs, with
    branches skipped."""
    from armaware_ros.guidance.arm_value import PRUNE_MIN_POSES

    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    B = PRUNE_MIN_POSES
    x, hand, _ = _poses_near_the_arm(ur5, B, seed=3, far=50)
    q_cur = torch.tensor([0.1, -1.2, 1.5, -1.9, -1.5, 0.2], dtype=torch.float64)
    w = CostWeights(lambda_c=torch.full((B,), 30.0, dtype=torch.float64), alpha=0.7)
    eager = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand)
    rows = []
    inner = c._arm_clearance_rows
    c._arm_clearance_rows = lambda fk, r, dtype: (rows.append(r.numel()), inner(fk, r, dtype))[1]
    compiled = c.evaluate_compiled(x, w, q_cur=q_cur, hand_joints=hand, check=False)
    assert c._compiled_terms.compiled and c._compiled_value.compiled and not c._compiled_evaluate.compiled
    assert sum(rows) < B * 8  # pruned: the graph evaluates the first branch, eager the rest
    torch.testing.assert_close(compiled.branch, eager.branch)
    torch.testing.assert_close(compiled.q, eager.q, rtol=0, atol=1e-9)
    torch.testing.assert_close(compiled.f, eager.f, rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(compiled.clearance, eager.clearance, rtol=0, atol=1e-6)
    torch.testing.assert_close(compiled.grad_twist, eager.grad_twist, rtol=1e-4, atol=1e-5)
    assert eager.clearance.lt(0).any() and eager.clearance.gt(0).any()
    no_gradient = c.evaluate_compiled(x, w, q_cur=q_cur, hand_joints=hand, gradient=False)
    assert no_gradient.grad_twist is None and torch.equal(no_gradient.f, compiled.f)


def test_compiled_pose_step_and_joint_regressor_match_the_eager_ones(corridor_sampler):
    """compile_constraints also compiles the guidance pose step and the hand-joint regressor:
    the same steps (gradients over five orders of magnitude, a non-finite row zeroed) and joints."""
    from armaware_ros.guidance import context

    gen = torch.Generator().manual_seed(11)
    v = torch.randn(24, 9, generator=gen)
    scales = torch.logspace(-2, 3, 24, dtype=torch.float64)[:, None]
    grad = torch.randn(24, 6, generator=gen, dtype=torch.float64) * scales
    grad[3] = float("nan")
    centroid = torch.tensor([0.6, 0.0, 0.1])
    for about_object in (True, False):
        args = (grad, v, centroid, 0.1, 5e-4, 0.1, 1e-3, 0.2, about_object)
        eager = context.guidance_pose_step(*args)
        compiled = context._compiled_pose_step(*args)
        assert context._compiled_pose_step.compiled
        torch.testing.assert_close(compiled, eager, rtol=1e-6, atol=1e-9)
        assert torch.equal(eager[3], torch.zeros(9)) and eager.abs().sum() > 0
    regressor = corridor_sampler.model.joint_regressor
    feature = torch.randn(1, corridor_sampler.model.config.feature_dim, generator=gen)
    predict = context._compiled_method(regressor, "predict")
    with torch.inference_mode():
        torch.testing.assert_close(predict(v, feature), regressor.predict(v, feature), rtol=1e-6, atol=1e-6)
    assert predict.compiled and context._compiled_method(regressor, "predict") is predict


@pytest.mark.parametrize("switch", [{}, {"use_collision": False}, {"use_reach": False}, {"use_joint": False}])
def test_branch_pruning_gives_the_full_evaluation(ur5, switch):
    """Clearances of branches that cannot be q* are skipped: g, q*, every term at q* and the
    gradient are bit-identical to evaluating all branches, and some branches are skipped."""
    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    x, hand, _ = _poses_near_the_arm(ur5, 200, seed=7, far=40)
    q_cur = torch.tensor([0.1, -1.2, 1.5, -1.9, -1.5, 0.2], dtype=torch.float64)
    w = CostWeights(lambda_c=torch.full((200,), 30.0, dtype=torch.float64), alpha=0.7, **switch)
    full = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand, prune_branches=False)
    pruned = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand, prune_branches=True)
    for name in ("q", "branch", "f", "f_reach", "f_colli", "f_joint", "f_c", "clearance", "arm_clearance",
                 "hand_clearance", "reach_error_m", "reach_error_rad", "within_limits", "grad_twist"):
        assert torch.equal(getattr(pruned, name), getattr(full, name)), name
    assert full.clearance.lt(0).any() and full.clearance.gt(0).any()
    rows = []
    inner = c._arm_clearance_rows
    c._arm_clearance_rows = lambda fk, r, dtype: (rows.append(r.numel()), inner(fk, r, dtype))[1]
    c.evaluate(x, w, q_cur=q_cur, hand_joints=hand, prune_branches=True)
    assert sum(rows) < 200 * 8


def test_an_evaluation_for_the_lowest_keeps_them_exact_and_skips_the_others(ur5):
    """lowest = (count, offset), the start noise choice's shared pool: g is exact wherever g + offset
    is among the count lowest, the same count lowest in the same order, +inf only where the bounds
    rule a pose out, and fewer branches evaluated than by the branch pruning alone."""
    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    B, count = 400, 60
    x, hand, gen = _poses_near_the_arm(ur5, B, seed=9, far=80)
    w = CostWeights(lambda_c=torch.full((B,), 30.0, dtype=torch.float64), alpha=0.7)
    offset = 0.5 * torch.rand(B, generator=gen, dtype=torch.float64)
    rows = []
    inner = c._arm_clearance_rows
    c._arm_clearance_rows = lambda fk, r, dtype: (rows.append(r.numel()), inner(fk, r, dtype))[1]
    full = c.evaluate(x, w, hand_joints=hand, gradient=False)
    pruned_rows, rows[:] = sum(rows), []
    lowest = c.evaluate(x, w, hand_joints=hand, gradient=False, lowest=(count, offset))
    assert sum(rows) < pruned_rows
    exact = torch.isfinite(lowest.f)
    assert torch.equal(lowest.f[exact], full.f[exact]) and (~exact).sum() > B // 2
    order = torch.argsort(full.f + offset, stable=True)[:count]
    assert exact[order].all()
    assert torch.equal(torch.argsort(lowest.f + offset, stable=True)[:count], order)
    assert torch.equal(c.evaluate(x, w, hand_joints=hand, gradient=False, lowest=(B, offset)).f, full.f)


def _corridor_poses(ur5):
    """100 wrist poses near the UR5 with hand joints, a q_cur and the weights of the branch tests."""
    x, hand, _ = _poses_near_the_arm(ur5, 100, seed=8, far=0)
    q_cur = torch.tensor([0.1, -1.2, 1.5, -1.9, -1.5, 0.2], dtype=torch.float64)
    return x, hand, q_cur, CostWeights(lambda_c=torch.full((100,), 30.0, dtype=torch.float64), alpha=0.7)


def test_evaluation_at_a_given_branch(ur5):
    """branch_per_step's evaluation: at q*'s own branch it gives the full evaluation's values;
    at another branch that branch's q, whatever its cost."""
    c = ArmConstraints(ur5, load_scene("s1_corridor"), hand_spheres=True)
    x, hand, q_cur, w = _corridor_poses(ur5)
    full = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand)
    at = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand, branch=full.branch)
    for name in ("q", "branch", "f", "f_reach", "f_colli", "f_joint", "clearance", "grad_twist"):
        torch.testing.assert_close(getattr(at, name), getattr(full, name), rtol=1e-6, atol=1e-9, msg=name)
    other = (full.branch + 1) % 8
    moved = c.evaluate(x, w, q_cur=q_cur, hand_joints=hand, branch=other)
    assert torch.equal(moved.branch, other) and at.ik_solutions.shape == (100, 1, 6)
    torch.testing.assert_close(moved.q, full.ik_solutions[torch.arange(100), other])
    assert (moved.f >= full.f - 1e-9).all() and (moved.f > full.f + 1e-6).any()


def test_the_nearest_ik_order_keeps_the_branches_nearest_q_cur(ur5):
    """ik_order nearest: num_ik_solutions keeps the branches nearest q_cur in joints, so the kept
    set is not the solver's first K; over all branches q* and g are the solver order's."""
    scene = load_scene("s1_corridor")
    solver, nearest = ArmConstraints(ur5, scene), ArmConstraints(ur5, scene, ik_order="nearest")
    x, hand, q_cur, w = _corridor_poses(ur5)
    every = solver.evaluate(x, w, q_cur=q_cur, hand_joints=hand)
    two = nearest.evaluate(x, w, q_cur=q_cur, hand_joints=hand, num_ik_solutions=2)
    dist = ((every.ik_solutions - q_cur) ** 2).sum(-1)
    kept = every.ik_solutions.gather(1, dist.argsort(dim=1)[:, :2, None].expand(-1, -1, 6))
    torch.testing.assert_close(two.ik_solutions, kept)
    first_two = solver.evaluate(x, w, q_cur=q_cur, hand_joints=hand, num_ik_solutions=2)
    assert not torch.allclose(two.ik_solutions, first_two.ik_solutions)
    all_nearest = nearest.evaluate(x, w, q_cur=q_cur, hand_joints=hand)
    torch.testing.assert_close(all_nearest.q, every.q)
    torch.testing.assert_close(all_nearest.f, every.f)
    # q*'s branch is named by the solver's index, not by its position in the reordered set
    assert torch.equal(all_nearest.branch, every.branch)
    torch.testing.assert_close(two.q, every.ik_solutions[torch.arange(100), two.branch])


def test_a_given_branch_is_the_solvers_branch_under_a_reordered_ik_order(ur5):
    """branch_per_step and reach_stop_alternating follow q*'s branch from pose to pose: under
    ik_order nearest the positions change with the pose, so the branch is the solver's index, and
    it is evaluated even where num_ik_solutions would no longer keep it."""
    scene = load_scene("s1_corridor")
    solver, nearest = ArmConstraints(ur5, scene), ArmConstraints(ur5, scene, ik_order="nearest")
    x, hand, q_cur, w = _corridor_poses(ur5)
    every = solver.evaluate(x, w, q_cur=q_cur, hand_joints=hand)
    branch = (every.branch + 3) % 8
    at = nearest.evaluate(x, w, q_cur=q_cur, hand_joints=hand, branch=branch, num_ik_solutions=2)
    same = solver.evaluate(x, w, q_cur=q_cur, hand_joints=hand, branch=branch)
    assert torch.equal(at.branch, branch)
    for name in ("q", "f", "f_reach", "f_colli", "clearance", "grad_twist"):
        torch.testing.assert_close(getattr(at, name), getattr(same, name), rtol=1e-6, atol=1e-9, msg=name)
    kept = nearest.evaluate(x, w, q_cur=q_cur, hand_joints=hand, num_ik_solutions=2)
    assert not torch.isin(branch, kept.branch).all()  # some of them outside the 2 nearest


def test_the_valid_first_ik_order_keeps_the_first_valid_branches(ur5):
    """ik_order valid_first: num_ik_solutions keeps the first valid branches (exact, in the limits),
    which are the solver's first where those are valid and others where they are not."""
    scene = load_scene("s1_corridor")
    solver, valid = ArmConstraints(ur5, scene), ArmConstraints(ur5, scene, ik_order="valid_first")
    x, hand, q_cur, w = _corridor_poses(ur5)
    sols = ur5.ik(x, q_cur)
    two = valid.evaluate(x, w, q_cur=q_cur, hand_joints=hand, num_ik_solutions=2)
    torch.testing.assert_close(two.ik_solutions, sols.valid_first().q[:, :2])
    first_two = solver.evaluate(x, w, q_cur=q_cur, hand_joints=hand, num_ik_solutions=2)
    same = sols.valid[:, :2].all(dim=1)
    assert same.any() and not same.all()
    torch.testing.assert_close(two.ik_solutions[same], first_two.ik_solutions[same])
    assert not torch.allclose(two.ik_solutions[~same], first_two.ik_solutions[~same])


def test_the_sampler_takes_the_ik_order_option(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    first = corridor_sampler.sample(cloud, num_candidates=16, seed=2, options={"num_ik_solutions": 2})
    other = corridor_sampler.sample(cloud, num_candidates=16, seed=2,
                                    options={"num_ik_solutions": 2, "ik_order": "nearest"})
    assert not np.allclose(first.pose_vectors, other.pose_vectors)
    with pytest.raises(ValueError, match="ik_order"):
        load_sampler_options(ik_order="random")


def test_reach_gradient_points_back_into_the_workspace(ur5):
    c = ArmConstraints(ur5, load_scene("b_boundary"), hand_spheres=False)
    x = ur5.wrist_pose(ur5.home.expand(4, 6).clone())
    x[:, 0, 3] = torch.tensor([1.3, 1.5, 1.7, 2.0])  # far beyond the UR5's reach along x
    val = c.evaluate(x, CostWeights(lambda_c=torch.tensor(1.0), use_collision=False), gradient=True)
    assert bool((val.reach_error_m > 0.3).all())
    assert bool((val.grad_twist[:, 0] > 0).all())  # descending moves the pose back toward the base


def test_twist_to_vector_gradient_matches_finite_differences():
    gen = torch.Generator().manual_seed(0)
    v = torch.randn(8, 9, generator=gen, dtype=torch.float64)
    norm = PoseNormalizer(torch.tensor([0.5, 0.0, 0.1], dtype=torch.float64), 0.1)
    T0 = norm.to_matrix(v)
    g = torch.randn(8, 6, generator=gen, dtype=torch.float64)
    from pytorch_kinematics import transforms as pkt

    def h(vv):  # the first-order function whose twist gradient at T0 is g
        T = norm.to_matrix(vv)
        rot = pkt.matrix_to_axis_angle(T[:, :3, :3] @ T0[:, :3, :3].transpose(-1, -2))
        return (g[:, :3] * T[:, :3, 3]).sum(-1) + (g[:, 3:] * rot).sum(-1)

    analytic = twist_to_vector_gradient(g, v, norm)
    eps = 1e-6
    for i in range(9):
        dv = torch.zeros_like(v)
        dv[:, i] = eps
        fd = (h(v + dv) - h(v - dv)) / (2 * eps)
        assert torch.allclose(analytic[:, i], fd, atol=1e-6)


def test_evaluator_twist_gradient_matches_finite_differences(corridor_sampler):
    import copy

    import torch.nn.functional as F

    from armaware_ros.guidance.grasp_quality import evaluator_twist_gradient

    evaluator = copy.deepcopy(corridor_sampler.model.evaluator).double()
    gen = torch.Generator().manual_seed(3)
    norm = PoseNormalizer(torch.tensor([0.6, 0.0, 0.25], dtype=torch.float64), 0.1)
    v = torch.randn(6, 9, generator=gen, dtype=torch.float64)
    joints = 0.3 * torch.rand(6, 16, generator=gen, dtype=torch.float64)
    feature = torch.randn(1, evaluator.mlp[0].in_features - 25, generator=gen, dtype=torch.float64)

    def loss(T):
        return -F.logsigmoid(evaluator(norm.to_vector(T), joints, feature))

    T0 = norm.to_matrix(v)
    analytic = evaluator_twist_gradient(evaluator, v, joints, feature, norm)
    assert analytic.dtype == torch.float64 and analytic.abs().max() > 1e-3
    eps = 1e-6
    for i in range(6):
        xi = torch.zeros(6, 6, dtype=torch.float64)
        xi[:, i] = eps
        fd = (loss(_perturb(T0, xi)) - loss(_perturb(T0, -xi))) / (2 * eps)
        assert torch.allclose(analytic[:, i], fd, atol=1e-5, rtol=1e-4), i


def test_evaluator_guidance_alone_is_guidance(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    # one start noise: the choice scores by the evaluator too, so it would pick other noises than RS's
    off = {"use_reach": False, "use_collision": False, "use_joint": False, "start_noise_choices": 1}
    unguided = corridor_sampler.sample(cloud, num_candidates=16, seed=2, options=off)
    rs = corridor_sampler.sample(cloud, num_candidates=16, seed=2, method="rs")
    evaluator = corridor_sampler.sample(cloud, num_candidates=16, seed=2, options={**off, "evaluator_guidance": 1.0})
    assert np.array_equal(unguided.pose_vectors, rs.pose_vectors)
    assert not np.allclose(evaluator.pose_vectors, unguided.pose_vectors)


def test_the_start_noise_is_the_best_of_its_choices_by_g(corridor_sampler):
    from armaware_ros.guidance.start_noise import START_NOISE_SEED

    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = corridor_sampler.options.replace(start_noise_choices=3, start_noise_steps=2, start_noise_pool="candidate",
                                            start_noise_evaluator=0.0)
    ctx = corridor_sampler.context(cloud, None, opts)
    x_T = ctx.sampler.initial_noise(12, 5)
    chosen = choose_start_noise(ctx, x_T, 5, 3)
    choices = [x_T] + [ctx.sampler.initial_noise(12, 5 + START_NOISE_SEED + k) for k in (1, 2)]

    def g(x):  # g at x0_hat after two unguided steps, as the choice judges it
        for t in ctx.sampler.timesteps[:2]:
            out = ctx.sampler.denoise_step(ctx.cond, x, t)
            x = out.prev_sample
        return ctx.evaluate(out.pred_original_sample, torch.full((12,), opts.lambda_c_init, dtype=torch.float64),
                            gradient=False).f

    f = torch.stack([g(c) for c in choices])
    best = f.argmin(dim=0)
    assert torch.equal(chosen, torch.stack(choices)[best, torch.arange(12)])
    assert len(set(best.tolist())) > 1  # not always the first
    assert torch.equal(choose_start_noise(ctx, x_T, 5, 1), x_T)
    assert opts.start_noise_choices_for("guided") == 3 and opts.start_noise_choices_for("rs") == 1
    with pytest.raises(ValueError, match="start_noise_steps"):
        opts.replace(start_noise_steps=11)
    for key in ("start_noise_choices", "baseline_start_noise_choices"):
        with pytest.raises(ValueError, match=key):
            opts.replace(**{key: 0})


def test_a_large_request_starts_from_the_kept_draws_after_their_unguided_steps(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = corridor_sampler.options.replace(start_noise_choices=2, start_noise_evaluator=0.0)
    B = PRUNE_MIN_POSES
    ctx = corridor_sampler.context(cloud, None, opts, B)
    first = opts.unguided_first_steps()
    assert first >= 2 and not opts.guides_step(first - 1) and opts.guides_step(first)
    assert reused_steps(ctx, B, guided=True, record=False) == first
    assert reused_steps(ctx, B, guided=False, record=False) == len(ctx.sampler.timesteps)  # RS: every step
    assert reused_steps(ctx, B - 1, guided=True, record=False) == 0  # small requests take them again
    assert reused_steps(ctx, B, guided=True, record=True) == 0  # the history evaluates every step
    coarse = corridor_sampler.context(cloud, None, opts.replace(start_noise_inference_steps=3), B)
    assert reused_steps(coarse, B, guided=True, record=False) == 0  # not the method's schedule
    x_T = ctx.sampler.initial_noise(B, 5)
    start = choose_start(ctx, x_T, 5, 2, first)
    assert start.steps == first
    x = choose_start_noise(ctx, x_T, 5, 2)
    assert not torch.equal(x, x_T)
    for t in ctx.sampler.timesteps[:first]:  # the method's own unguided steps from the kept noise
        x = ctx.sampler.denoise_step(ctx.cond, x, t).prev_sample
    torch.testing.assert_close(start.x, x, rtol=0, atol=1e-6)
    assert choose_start(ctx, x_T, 5, 1, first).steps == 0  # no choice: nothing was denoised


def test_large_compiled_requests_take_the_networks_faster_forms(corridor_sampler):
    from armaware_ros.guidance.context import _compiled_method

    cloud = box_cloud((0.59, 0.0, 0.25))
    compiled = corridor_sampler.options.replace(compile_constraints=True)
    assert compiles_models(compiled, PRUNE_MIN_POSES) and not compiles_models(compiled, PRUNE_MIN_POSES - 1)
    assert not compiles_models(corridor_sampler.options, 1000)
    ctx = corridor_sampler.context(cloud, None, compiled, PRUNE_MIN_POSES)
    assert ctx.models_compiled and not corridor_sampler.context(cloud, None, compiled, 40).models_compiled
    x = ctx.sampler.initial_noise(PRUNE_MIN_POSES, 3)
    for t in ctx.sampler.timesteps[:2]:
        torch.testing.assert_close(ctx.predict_noise(x, t), ctx.sampler.predict_noise(ctx.cond, x, t),
                                   rtol=1e-5, atol=1e-5)
    assert _compiled_method(ctx.model.denoiser, "pose_mlp").compiled
    eager = corridor_sampler.context(cloud, None, corridor_sampler.options, PRUNE_MIN_POSES)
    joints = ctx.hand_joints(x)
    torch.testing.assert_close(joints, eager.hand_joints(x), rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(ctx.evaluator_logits(x, joints), eager.evaluator_logits(x, joints), rtol=1e-4,
                               atol=1e-4)


def _judged_draws(ctx, x_T, seed: int, K: int, steps: int | None = None):
    """The K x B draws of choose_start_noise and, of their unguided samples by a DDIM schedule of
    `steps` (None: the options' start_noise_inference_steps, or the sampler's schedule where that
    is null), g (lambda_c 30) and the evaluator's -log P(success), recomputed as the choice judges
    them."""
    import torch.nn.functional as F

    from armaware_ros.guidance.start_noise import START_NOISE_SEED

    B = x_T.shape[0]
    draws = torch.cat([x_T] + [ctx.sampler.initial_noise(B, seed + START_NOISE_SEED + k) for k in range(1, K)])
    scheduler = ctx.model.make_scheduler(steps or ctx.options.start_noise_inference_steps or len(ctx.sampler.timesteps))
    x = draws
    for t in scheduler.timesteps.tolist():
        out = scheduler.step(ctx.sampler.predict_noise(ctx.cond, x, t), t, x)
        x = out.prev_sample
    x0 = out.pred_original_sample
    joints = ctx.hand_joints(x0)
    f = ctx.evaluate(x0, torch.full((K * B,), 30.0, dtype=torch.float64), gradient=False, hand_joints=joints).f
    nlp = -F.logsigmoid(ctx.model.evaluator(x0, joints, ctx.cond.feature)).double()
    return draws, f, nlp


def test_a_shared_start_noise_pool_keeps_the_lowest_g_of_all_draws(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    per_candidate = corridor_sampler.options.replace(start_noise_choices=3, start_noise_pool="candidate",
                                                     start_noise_evaluator=0.0, lambda_c_init=30.0)
    shared = per_candidate.replace(start_noise_pool="shared")
    ctx = corridor_sampler.context(cloud, None, shared)
    x_T = ctx.sampler.initial_noise(12, 5)
    draws, f, _ = _judged_draws(ctx, x_T, 5, 3)
    order = torch.argsort(f, stable=True)[:12]
    chosen = choose_start_noise(ctx, x_T, 5, 3)
    assert torch.equal(chosen, draws[order])
    assert (order >= 12).any() and len(set((order % 12).tolist())) < 12  # some candidates' draws kept twice
    own = choose_start_noise(corridor_sampler.context(cloud, None, per_candidate), x_T, 5, 3)
    rows = [int(torch.nonzero((draws == r).all(dim=1))[0]) for r in own]
    assert f[order].sum() <= f[rows].sum()
    with pytest.raises(ValueError, match="start_noise_pool"):
        shared.replace(start_noise_pool="global")


def test_the_start_noise_choice_on_its_own_coarser_schedule_judges_its_samples(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = corridor_sampler.options.replace(start_noise_choices=3, start_noise_pool="shared",
                                            start_noise_evaluator=0.0, lambda_c_init=30.0,
                                            start_noise_inference_steps=3)
    ctx = corridor_sampler.context(cloud, None, opts)
    x_T = ctx.sampler.initial_noise(12, 5)
    assert choice_schedule(ctx)[0] == ctx.model.make_scheduler(3).timesteps.tolist() == [999, 666, 332]
    draws, f, _ = _judged_draws(ctx, x_T, 5, 3)
    chosen = choose_start_noise(ctx, x_T, 5, 3)
    assert torch.equal(chosen, draws[torch.argsort(f, stable=True)[:12]])
    _, f_fine, _ = _judged_draws(ctx, x_T, 5, 3, steps=10)
    assert not torch.allclose(f, f_fine)  # the 3-step samples are not the 10-step ones
    # never more steps than the sampling's own: at T_N or above, the sampler's schedule itself
    for n in (10, 12):
        steps, scheduler = choice_schedule(corridor_sampler.context(cloud, None, opts.replace(
            start_noise_inference_steps=n)))
        own = corridor_sampler.grasp_sampler(10)
        assert scheduler is own.scheduler and steps == own.timesteps
    with pytest.raises(ValueError, match="start_noise_inference_steps"):
        opts.replace(start_noise_inference_steps=0)
    with pytest.raises(ValueError, match="start_noise_inference_steps"):
        opts.replace(start_noise_steps=2)


def test_the_start_noise_evaluator_adds_its_weighted_minus_log_p_to_g(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = corridor_sampler.options.replace(start_noise_choices=3, start_noise_pool="shared",
                                            start_noise_evaluator=0.5, lambda_c_init=30.0)
    ctx = corridor_sampler.context(cloud, None, opts)
    x_T = ctx.sampler.initial_noise(12, 5)
    draws, f, nlp = _judged_draws(ctx, x_T, 5, 3)
    chosen = choose_start_noise(ctx, x_T, 5, 3)
    assert torch.equal(chosen, draws[torch.argsort(f + 0.5 * nlp, stable=True)[:12]])
    assert not torch.equal(chosen, draws[torch.argsort(f, stable=True)[:12]])
    with pytest.raises(ValueError, match="start_noise_evaluator"):
        opts.replace(start_noise_evaluator=-0.1)


def test_the_start_noise_choice_of_the_baselines_is_its_own_option(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    rs = corridor_sampler.sample(cloud, num_candidates=16, seed=2, method="rs")
    guided_only = corridor_sampler.sample(cloud, num_candidates=16, seed=2, method="rs",
                                          options={"start_noise_choices": 4})
    chosen = corridor_sampler.sample(cloud, num_candidates=16, seed=2, method="rs",
                                     options={"baseline_start_noise_choices": 4})
    assert np.array_equal(rs.pose_vectors, guided_only.pose_vectors)
    assert not np.allclose(rs.pose_vectors, chosen.pose_vectors)
    assert chosen.f.mean() < rs.f.mean()  # chosen by g: lower on average over 16 candidates


def test_evaluator_guidance_options():
    o = load_sampler_options()
    assert o.evaluator_guidance == 0.0 and o.evaluator_weight(after_fit=True) == 0.0
    o = o.replace(evaluator_guidance=2.0)
    assert o.evaluator_weight(after_fit=False) == 2.0 and o.evaluator_weight(after_fit=True) == 2.0
    o = o.replace(evaluator_guidance_after_fit=5.0)
    assert o.evaluator_weight(after_fit=False) == 2.0 and o.evaluator_weight(after_fit=True) == 5.0
    for key in ("evaluator_guidance", "evaluator_guidance_after_fit"):
        with pytest.raises(ValueError, match=key):
            o.replace(**{key: -1.0})


def test_pose_step_is_metric_clipped_per_part_and_pivots_about_the_object():
    gen = torch.Generator().manual_seed(3)
    norm = PoseNormalizer(torch.tensor([0.6, 0.0, 0.25], dtype=torch.float64), 0.1)
    R = torch.linalg.qr(torch.randn(6, 3, 3, generator=gen, dtype=torch.float64))[0]
    R = R * torch.sign(torch.linalg.det(R))[:, None, None]
    T = torch.eye(4, dtype=torch.float64).repeat(6, 1, 1)
    T[:, :3, :3] = R
    T[:, :3, 3] = norm.centroid + 0.1 * torch.randn(6, 3, generator=gen, dtype=torch.float64)
    v = norm.to_vector(T)
    # per-part clip: translation <= max_m (m), rotation <= max_rad (rad); gradient G_w / length^2
    G = torch.randn(6, 6, generator=gen, dtype=torch.float64) * 50
    xi = twist_step(G, 1.0, 0.1, 0.002, 0.1)
    assert torch.allclose(xi[:, :3].norm(dim=-1), torch.full((6,), 0.002, dtype=torch.float64))
    assert torch.allclose(xi[:, 3:].norm(dim=-1), torch.full((6,), 0.1, dtype=torch.float64))
    assert torch.allclose(twist_step(G, 1e-6, 0.1, None, None), -1e-6 * torch.cat([G[:, :3], G[:, 3:] / 0.01], -1))
    # the vector change is the exact move of the pose; about the centroid it keeps |p - c|
    c = norm.centroid
    xi = torch.cat([torch.zeros(6, 3, dtype=torch.float64), 0.3 * torch.randn(6, 3, generator=gen,
                                                                                 dtype=torch.float64)], -1)
    moved = norm.to_matrix(v + twist_step_to_vector(xi, v, norm, c))
    assert torch.allclose(moved, apply_twist(T, xi, c), atol=1e-12)
    assert torch.allclose((moved[:, :3, 3] - c).norm(dim=-1), (T[:, :3, 3] - c).norm(dim=-1), atol=1e-12)
    # the gradient about the pivot is the directional derivative of the wrist-twist gradient
    Gp = gradient_at_pivot(G, T, c)
    w = 1e-6 * torch.randn(6, 3, generator=gen, dtype=torch.float64)
    d = apply_twist(T, torch.cat([torch.zeros_like(w), w], -1), c)[:, :3, 3] - T[:, :3, 3]
    assert torch.allclose((Gp[:, 3:] * w).sum(-1), (G[:, :3] * d).sum(-1) + (G[:, 3:] * w).sum(-1), atol=1e-9)


def test_nullspace_projection_keeps_the_palm_point_fixed(ur5):
    gen = torch.Generator().manual_seed(1)
    x = ur5.wrist_pose(ur5.home + 0.3 * torch.randn(5, 6, generator=gen, dtype=torch.float64))
    palm = torch.tensor([0.0111, 0.0, -0.035], dtype=torch.float64)
    g = torch.randn(5, 6, generator=gen, dtype=torch.float64)
    p = palm_point_nullspace(g, x, palm)
    r = x[:, :3, :3] @ palm
    point_velocity = p[:, :3] + torch.linalg.cross(p[:, 3:], r)
    assert float(point_velocity.abs().max()) < 1e-12
    assert float((p - g).norm()) > 1e-3


def test_guided_feasible_rate_beats_rejection_sampling(corridor_sampler):
    guided, rs = [], []
    for k, centre in enumerate([(0.6, 0.0, 0.25), (0.61, 0.01, 0.25)]):
        cloud = box_cloud(centre, seed=k)
        guided.append(corridor_sampler.sample(cloud, num_candidates=64, seed=k, method="guided").feasible.mean())
        rs.append(corridor_sampler.sample(cloud, num_candidates=64, seed=k, method="rs").feasible.mean())
    assert np.mean(guided) > np.mean(rs) + 0.05, (guided, rs)


def test_same_seed_same_result_and_seed_matters(corridor_sampler):
    cloud = box_cloud((0.6, 0.0, 0.25))
    a = corridor_sampler.sample(cloud, num_candidates=16, seed=5)
    b = corridor_sampler.sample(cloud, num_candidates=16, seed=5)
    c = corridor_sampler.sample(cloud, num_candidates=16, seed=6)
    np.testing.assert_array_equal(a.wrist_poses, b.wrist_poses)
    np.testing.assert_array_equal(a.arm_joints, b.arm_joints)
    assert not np.allclose(a.wrist_poses, c.wrist_poses)


@pytest.mark.parametrize("change", [
    {"gradient_at": "xt"}, {"nullspace_projection": True}, {"lambda_c_init": 300.0},
    {"eta_lambda": 3000.0}, {"alpha": 0.9}, {"kappa": 20.0}, {"lambda_q": 0.5}, {"num_ik_solutions": 2},
    {"num_inference_steps": 5}, {"use_collision": False}, {"use_reach": False}, {"hand_spheres": False},
    {"guidance_space": "vector"}, {"guidance_space": "vector", "gradient_clip": 5.0}, {"pose_step_gain": 1e-2},
    {"guidance_length": 0.3}, {"max_step_m": 0.01}, {"max_step_rad": 0.05}, {"guidance_pivot": "wrist"},
    {"apply_at": "xt"}, {"step_schedule": "beta"}, {"guidance_iterations": 1}, {"guided_steps": 5},
    {"branch_per_step": True}, {"max_step_rad_end": 0.02}, {"unguided_final_steps": 2},
    {"self_recurrence": 1}, {"self_recurrence": 1, "self_recurrence_steps": 6},  # the first 4 of 10 are unguided
    {"self_recurrence": 1, "self_recurrence_noise": "predicted"},
    {"evaluator_guidance": 1.0}, {"evaluator_guidance_after_fit": 1.0}, {"start_noise_choices": 4},
    {"start_noise_choices": 4, "start_noise_steps": 3},
    {"start_noise_inference_steps": 3}, {"start_noise_inference_steps": 5},
    {"start_noise_pool": "candidate"}, {"start_noise_evaluator": 1.0},  # each against the default (shared, 0.05)
    {"guidance_iterations": 5, "iterations_until_feasible": True},  # against 5 iterations (the UR5's: 2)
    {"unguided_first_fraction": 0.0},  # against the default 0.4
])
def test_every_option_changes_the_result(corridor_sampler, change):
    cloud = box_cloud((0.59, 0.0, 0.25))
    base_options = {"guidance_iterations": 5} if "iterations_until_feasible" in change else None
    base = corridor_sampler.sample(cloud, num_candidates=16, seed=2, options=base_options)
    other = corridor_sampler.sample(cloud, num_candidates=16, seed=2, options=change)
    assert not np.allclose(base.pose_vectors, other.pose_vectors), change


def _counting(evaluate, rows: list):
    """`evaluate` that appends the number of candidates of each call to `rows`."""
    def counted(x, *args, **kwargs):
        rows.append(x.shape[0])
        return evaluate(x, *args, **kwargs)
    return counted


def test_iterations_until_feasible_stop_each_candidate_at_its_first_feasible_pose(corridor_sampler):
    """With iterations_until_feasible a candidate that an iteration finds feasible takes no further
    step; the others take the steps they take without the option, and only they are evaluated."""
    cloud = box_cloud((0.59, 0.0, 0.25))
    plain = corridor_sampler.options.replace(guidance_iterations=4, eta_lambda=0.0)
    until = plain.replace(iterations_until_feasible=True)
    v = torch.as_tensor(corridor_sampler.sample(cloud, num_candidates=64, seed=4, method="rs",
                                                options={"fit_to_cloud": False}).pose_vectors).float()
    lam = torch.full((64,), plain.lambda_c_init, dtype=torch.float64)
    moves, evaluated = {}, {}
    for name, opts in (("plain", plain), ("until", until)):
        ctx = corridor_sampler.context(cloud, None, opts)
        value = ctx.evaluate(v, lam, gradient=True)
        ctx.evaluate = _counting(ctx.evaluate, evaluated.setdefault(name, []))
        moves[name] = pose_guidance(ctx, v, value, lam, 1.0, step=0)[0]
    # the trajectory without the option, iteration by iteration: the first feasible pose of each candidate
    # the steps without the option, one by one: which candidates the first evaluated pose makes
    # feasible, and which no evaluated pose does
    ctx = corridor_sampler.context(cloud, None, plain)
    moved, value = v, ctx.evaluate(v, lam, gradient=True)
    never = torch.ones(64, dtype=torch.bool)
    for j in range(plain.guidance_iterations - 1):
        moved = moved + ctx.pose_step(ctx.guidance_gradient(value, lam, moved), moved, 0).to(v.dtype)
        value = ctx.evaluate(moved, lam, gradient=True)
        if j == 0:
            first_feasible, first_move = ctx.feasible(value), moved - v
        never &= ~ctx.feasible(value)
    assert first_feasible.any() and never.any()
    torch.testing.assert_close(moves["until"][first_feasible], first_move[first_feasible], rtol=0, atol=1e-7)
    assert not torch.allclose(moves["plain"][first_feasible], first_move[first_feasible])
    torch.testing.assert_close(moves["until"][never], moves["plain"][never], rtol=1e-5, atol=1e-6)
    assert evaluated["plain"] == [64] * 3
    assert evaluated["until"][0] == 64 and evaluated["until"][1] == int((~first_feasible).sum())
    assert sum(evaluated["until"]) < sum(evaluated["plain"])


def test_iterations_rows_keep_whole_batches_where_splitting_would_compile():
    active = torch.zeros(1000, dtype=torch.bool)
    active[:300] = True
    assert torch.equal(iterations_rows(active, compiled=False, batch=1000), torch.arange(300))
    assert torch.equal(iterations_rows(active, compiled=True, batch=1000), torch.arange(300))
    active[255:] = False  # below PRUNE_MIN_POSES, in a request of more: split, compiled too
    assert torch.equal(iterations_rows(active, compiled=True, batch=1000), torch.arange(255))
    assert torch.equal(iterations_rows(active[:300], compiled=True, batch=1000), torch.arange(255))
    service = torch.zeros(40, dtype=torch.bool)
    service[:10] = True  # the service's tens of candidates: never split when compiled
    assert iterations_rows(service, compiled=True, batch=40) is None
    assert torch.equal(iterations_rows(service, compiled=False, batch=40), torch.arange(10))
    one = torch.zeros(40, dtype=torch.bool)
    one[7] = True  # a batch of one compiles the eager evaluation's helpers again
    assert iterations_rows(one, compiled=False, batch=40) is None
    assert iterations_rows(torch.ones(40, dtype=torch.bool), compiled=False, batch=40) is None  # nothing to drop
    assert splits_batch(PRUNE_MIN_POSES, compiled=True) and not splits_batch(PRUNE_MIN_POSES - 1, compiled=True)
    assert splits_batch(2, compiled=False)


@pytest.mark.parametrize("candidates", [40, PRUNE_MIN_POSES + 44])
def test_compiled_steps_after_the_fit_take_the_infeasible_rows_of_large_requests(corridor_sampler, candidates):
    """With compile_constraints the steps after the fit evaluate only the candidates still infeasible
    in a request of PRUNE_MIN_POSES or more, the whole batch in the service's tens; either way the
    poses are those of the eager steps. The compiled evaluation is stood in for by the eager one: the
    rows it is given are what this checks (the compiled path's parity is checked elsewhere)."""
    cloud = box_cloud((0.59, 0.0, 0.25))
    opts = corridor_sampler.options.replace(guidance_after_fit=6, reach_steps_after_fit=0)
    v = torch.as_tensor(corridor_sampler.sample(cloud, num_candidates=candidates, seed=4, method="rs",
                                                options={"fit_to_cloud": False}).pose_vectors).float()
    eager = corridor_sampler.context(cloud, None, opts)
    joints = eager.hand_joints(v)
    infeasible = int((~eager.feasible(eager.evaluate(v, torch.full((candidates,), opts.lambda_c_init,
                                                                  dtype=torch.float64), gradient=False))).sum())
    assert 1 < infeasible < candidates
    compiled = corridor_sampler.context(cloud, None, opts.replace(compile_constraints=True))
    rows = []
    compiled.evaluate = _counting(eager.evaluate, rows)
    moved = guidance_after_fit(compiled, v, joints)
    torch.testing.assert_close(moved, guidance_after_fit(eager, v, joints), rtol=0, atol=1e-6)
    assert rows[0] == candidates
    if candidates >= PRUNE_MIN_POSES:
        assert rows[1] == infeasible and all(a >= b for a, b in zip(rows[:-1], rows[1:], strict=True))
    else:
        assert set(rows) == {candidates}


def test_joint_proximity_options_change_the_result(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    q_cur = np.array([0.0, -1.2, 1.9, -0.7, 1.5708, 0.0])
    on = corridor_sampler.sample(cloud, q_cur=q_cur, num_candidates=16, seed=2, options={"lambda_s": 5.0})
    off = corridor_sampler.sample(cloud, q_cur=q_cur, num_candidates=16, seed=2, options={"use_joint": False})
    assert not np.allclose(on.pose_vectors, off.pose_vectors)
    assert on.f_joint.mean() < off.f_joint.mean()


def test_history_records_the_losses_and_guidance_reduces_collision(corridor_sampler):
    cloud = box_cloud((0.6, 0.0, 0.25))
    # the dual update on (the UR5's default eta_lambda is 0: lambda_c stays at lambda_c_init)
    g = corridor_sampler.sample(cloud, num_candidates=32, seed=1, record_history=True, options={"eta_lambda": 300.0})
    r = corridor_sampler.sample(cloud, num_candidates=32, seed=1, method="rs", record_history=True)
    for res in (g, r):
        assert res.history["f_colli"].shape == (10, 32)
        assert list(res.history["timestep"]) == corridor_sampler.grasp_sampler(10).timesteps
    assert g.history["f_colli"][-1].mean() < r.history["f_colli"][-1].mean()
    steps = np.diff(g.history["lambda_c"], axis=0)
    assert bool((steps >= 0).all()) and bool((steps > 0).any())


def test_bad_inputs_raise(corridor_sampler):
    cloud = box_cloud((0.6, 0.0, 0.25))
    with pytest.raises(ValueError, match="unknown sampling method"):
        corridor_sampler.sample(cloud, method="magic")
    with pytest.raises(ValueError, match="q_cur"):
        corridor_sampler.sample(cloud, q_cur=[0.0, 1.0])
    with pytest.raises(ValueError, match="num_candidates"):
        corridor_sampler.sample(cloud, num_candidates=0)


def test_cloud_fit_options(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))
    runs = {name: corridor_sampler.sample(cloud, num_candidates=32, seed=3, method="rs", options=opts)
            for name, opts in {"raw": {"fit_to_cloud": False}, "fit": {},
                               "keep": {"fit_keeps_feasibility": True}}.items()}
    raw, fit, keep = runs["raw"], runs["fit"], runs["keep"]
    assert not np.allclose(raw.hand_joints, fit.hand_joints)
    # the fit moves a hand only back along its palm normal: orientations stay the network's
    np.testing.assert_allclose(raw.wrist_poses[:, :3, :3], fit.wrist_poses[:, :3, :3], atol=1e-5)
    moved = fit.wrist_poses[:, :3, 3] - raw.wrist_poses[:, :3, 3]
    along = np.einsum("bi,bi->b", moved, -raw.wrist_poses[:, :3, 0])
    np.testing.assert_allclose(np.linalg.norm(moved, axis=1), along, atol=1e-5)
    # fit_keeps_feasibility: no grasp feasible without the fit loses its feasibility
    assert keep.feasible[raw.feasible].all()
    assert keep.feasible.sum() >= max(raw.feasible.sum(), 1)


# The UR5's guidance while denoising before the twenty-fifth session (5 iterations per step, the dual
# update, every step guided as before the twenty-eighth). The tests of the steps after the fit below
# were built on the candidates it leaves; the lighter default leaves these requests' candidates
# feasible or in reach before those steps.
EARLIER_DENOISING = {"guidance_iterations": 5, "eta_lambda": 300.0, "unguided_first_fraction": 0.0}


def test_guidance_after_the_fit_moves_guided_grasps_only(corridor_sampler):
    cloud = box_cloud((0.59, 0.0, 0.25))

    def run(method, **options):
        return corridor_sampler.sample(cloud, num_candidates=32, seed=3, method=method,
                                       options={**EARLIER_DENOISING, **options})

    steps = corridor_sampler.options.guidance_after_fit  # the arm's default (config/sampler.yaml)
    assert steps > 0
    fit, after = run("guided", guidance_after_fit=0), run("guided", guidance_after_fit=steps)
    np.testing.assert_array_equal(run("guided").wrist_poses, after.wrist_poses)
    assert not np.allclose(fit.wrist_poses, after.wrist_poses)
    np.testing.assert_array_equal(after.hand_joints, fit.hand_joints)  # the fitted joints are held
    assert after.f.mean() < fit.f.mean()  # more descent steps on g (all constraints, lambda_c_init)
    assert "guidance_after_fit" in after.timings
    # only the candidates the fit left infeasible (sphere / IK verdict) are moved
    moved = ~np.isclose(after.wrist_poses, fit.wrist_poses, rtol=0, atol=1e-12).all(axis=(1, 2))
    assert moved.any() and not (moved & fit.feasible).any()
    assert after.feasible.sum() > fit.feasible.sum()
    # the translation clip after the fit: a step turns the hand about the object's centroid, which
    # keeps the wrist's distance from it, and translates it by at most the clip; so over the steps
    # that distance changes by at most steps x clip (1 mm), and a larger clip moves it further.
    # The denoising and the feasible candidates it left are untouched. Over 6 steps: with the UR5's
    # 20 most candidates are feasible before a 10 mm clip has moved them 20 mm.
    six = run("guided", guidance_after_fit=6)
    wide = run("guided", guidance_after_fit=6, max_step_m_after_fit=0.01)
    np.testing.assert_array_equal(wide.wrist_poses[fit.feasible], after.wrist_poses[fit.feasible])
    centroid = np.asarray(corridor_sampler.context(cloud, None, corridor_sampler.options).cond.normalizer.centroid)

    def distance_change(res):
        def distance(r):
            return np.linalg.norm(r.wrist_poses[:, :3, 3] - centroid, axis=1)

        return np.abs(distance(res) - distance(fit))

    clip = corridor_sampler.options.translation_clip()
    assert distance_change(after).max() <= steps * clip + 1e-9
    assert distance_change(six).max() <= 6 * clip + 1e-9
    assert distance_change(wide).max() > 6 * clip
    refit = run("guided", guidance_after_fit=5, refit_after_guidance=True)
    assert not np.allclose(refit.hand_joints, after.hand_joints)  # fitted again at the moved poses
    # with refit_keeps_feasibility the refit is kept only where it leaves a feasible grasp feasible
    kept = run("guided", guidance_after_fit=5, refit_after_guidance=True, refit_keeps_feasibility=True)
    five = run("guided", guidance_after_fit=5)
    assert kept.feasible[five.feasible].all()
    assert kept.feasible.sum() >= refit.feasible.sum()
    def same(a, b):
        return np.isclose(a, b, rtol=0, atol=1e-12).all(axis=1)

    refitted = same(kept.hand_joints, refit.hand_joints)
    assert refitted.any() and (refitted | same(kept.hand_joints, five.hand_joints)).all()
    np.testing.assert_array_equal(run("rs", guidance_after_fit=5).wrist_poses, run("rs").wrist_poses)
    with pytest.raises(ValueError, match="guidance_after_fit"):
        run("guided", guidance_after_fit=-1)


def test_reach_steps_after_the_fit_move_only_the_candidates_out_of_reach(ur5):
    # B: an object at the edge of the UR5's reach, where some guided candidates stay out of reach
    sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, "b_boundary")
    cloud = box_cloud((0.8, 0.0, 0.25))

    def run(**options):  # from the candidates' own start noise: the choice leaves none out of reach here
        return sampler.sample(cloud, num_candidates=32, seed=3, method="guided",
                              options={"start_noise_choices": 1, **options})

    before, after = run(reach_steps_after_fit=0), run(reach_steps_after_fit=30)
    targets = ~before.reach_feasible
    assert targets.any()
    moved = ~np.isclose(after.wrist_poses, before.wrist_poses, rtol=0, atol=1e-12).all(axis=(1, 2))
    assert moved.any() and not (moved & ~targets).any()
    np.testing.assert_array_equal(after.hand_joints, before.hand_joints)  # the fitted joints are held
    assert after.reach_feasible.sum() > before.reach_feasible.sum()
    assert after.feasible[before.feasible].all()
    with pytest.raises(ValueError, match="reach_steps_after_fit"):
        run(reach_steps_after_fit=-1)


def test_the_ur5s_reach_steps_stop_where_q_star_alternates(ur5):
    """reach_stop_alternating (the UR5's setting): in the corridor, candidates out of reach whose q*
    goes back and forth between two branches are left there; in B, where the reach steps converge
    on one branch, it changes nothing; without reach steps it changes nothing either."""
    def runs(scene, centre, **options):
        sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, scene)
        assert sampler.options.reach_stop_alternating  # config/sampler.yaml, arms: ur5
        cloud = box_cloud(centre)

        def run(**more):
            return sampler.sample(cloud, num_candidates=32, seed=3, method="guided",
                                  options={**EARLIER_DENOISING, **options, **more})

        return run(), run(reach_stop_alternating=False)

    def moved(a, b):
        return ~np.isclose(a.wrist_poses, b.wrist_poses, rtol=0, atol=1e-12).all(axis=(1, 2))

    without_steps, without_steps_off = runs("s1_corridor", (0.75, 0.0, 0.25), reach_steps_after_fit=0)
    np.testing.assert_array_equal(without_steps.wrist_poses, without_steps_off.wrist_poses)
    stop, go = runs("s1_corridor", (0.75, 0.0, 0.25), reach_steps_after_fit=30)
    targets = ~without_steps.reach_feasible
    assert moved(stop, go).any() and not (moved(stop, go) & ~targets).any()
    assert stop.reach_feasible.sum() < go.reach_feasible.sum()
    stop, go = runs("b_boundary", (0.88, 0.0, 0.25), reach_steps_after_fit=30)
    np.testing.assert_array_equal(stop.wrist_poses, go.wrist_poses)
    assert stop.reach_feasible.all()


def test_the_ur5_takes_reach_steps_by_default_and_none_without_the_reach_term(ur5):
    """config/sampler.yaml, arms: ur5: 30 reach steps after the fit; the "w/o reach" ablation
    takes none (a reach repair without the reach term would only be more collision steps)."""
    assert load_sampler_options(arm="ur5").reach_steps_after_fit == 30
    assert load_sampler_options(arm="panda").reach_steps_after_fit == 0
    sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, "s1_corridor")
    cloud = box_cloud((0.75, 0.0, 0.25))

    def run(**options):
        return sampler.sample(cloud, num_candidates=32, seed=3, options={**EARLIER_DENOISING, **options})

    no_reach = run(use_reach=False)
    np.testing.assert_array_equal(no_reach.wrist_poses, run(use_reach=False, reach_steps_after_fit=0).wrist_poses)
    default, without = run(), run(reach_steps_after_fit=0)
    assert not np.array_equal(default.wrist_poses, without.wrist_poses)
    assert default.reach_feasible.sum() >= without.reach_feasible.sum()


def test_a_candidate_stopped_where_q_star_alternates_stays_stopped(ur5, monkeypatch):
    """The reach steps keep at least two rows in the batch, so a stopped candidate can be evaluated
    again unmoved; it must not then start again (its q* on one branch twice looked settled, and
    two such candidates took turns for the rest of the 30 steps). Each candidate's evaluations
    are told apart by its hand joints, which the steps after the fit hold."""
    import armaware_ros.guidance.guided_sampler as guided_sampler
    from armaware_ros.guidance.denoising import guidance_after_fit

    calls = []

    def traced(ctx, v, hand_joints):
        evaluate = ctx.evaluate

        def logged(vv, lam, **kw):
            value = evaluate(vv, lam, **kw)
            calls.append((kw["hand_joints"].clone(), vv.clone(), value.branch.clone(), ctx.reach_ok(value).clone()))
            return value

        ctx.evaluate = logged
        return guidance_after_fit(ctx, v, hand_joints)

    monkeypatch.setattr(guided_sampler, "guidance_after_fit", traced)
    sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, "s1_corridor")
    steps = 6  # the UR5's before the twenty-fourth session: with its 20 the rule stops none of this request
    sampler.sample(box_cloud((0.75, 0.0, 0.25)), num_candidates=32, seed=1,
                   options={**EARLIER_DENOISING, "reach_steps_after_fit": 30, "guidance_after_fit": steps})
    tracks: dict[tuple, list] = {}
    for k, (joints, poses, branch, reached) in enumerate(calls):
        for j, x, b, ok in zip(joints, poses, branch.tolist(), reached.tolist(), strict=True):
            tracks.setdefault(tuple(j.tolist()), []).append((k, x, b, ok))
    stops = 0
    for track in tracks.values():
        for i in range(2, len(track)):
            (_, _, b0, _), (_, _, b1, _), (k, x, b, ok) = track[i - 2], track[i - 1], track[i]
            if k >= steps and not ok and b == b0 and b != b1:  # stopped here: never moved again
                stops += 1
                assert all(torch.equal(later[1], x) for later in track[i + 1:])
                break
    assert stops > 0


def test_the_fit_rule_judges_collisions_by_the_verdict_it_is_given(corridor_sampler):
    from armaware_ros.sim.robot_collision import RobotCollisionCheck

    cloud = box_cloud((0.59, 0.0, 0.25))
    check = RobotCollisionCheck(corridor_sampler.arm, corridor_sampler.scene)

    def run(options, collides=None):
        return corridor_sampler.sample(cloud, num_candidates=32, seed=3, method="rs", options=options,
                                       collides=collides)

    raw, fit = run({"fit_to_cloud": False}), run({})
    rule = {"fit_keeps_feasibility": True}
    # a verdict that calls every robot colliding leaves nothing feasible to keep: the plain fit
    np.testing.assert_array_equal(run(rule, lambda q, h: np.ones(len(q), bool)).wrist_poses, fit.wrist_poses)
    meshes = run(rule, check.collides)
    on_meshes = [res.reach_feasible & ~check.collides(res.arm_joints, res.hand_joints) for res in (raw, meshes)]
    assert on_meshes[1][on_meshes[0]].all() and on_meshes[1].sum() >= max(on_meshes[0].sum(), 1)


def test_the_predicted_noise_recurrence_inverts_an_unguided_step(corridor_sampler):
    """self_recurrence_noise = predicted takes x_{t-1} back to x_t with the step's own predicted
    noise: an unmoved step comes back to where it started (the fresh-noise round does not)."""
    from armaware_ros.guidance.denoising import invert_step, renoise

    sampler = corridor_sampler.grasp_sampler(10)
    cond = sampler.prepare(box_cloud((0.59, 0.0, 0.25)))
    x_t = sampler.initial_noise(8, 0)
    for t in sampler.timesteps[:4]:
        x_t = sampler.denoise_step(cond, x_t, t).prev_sample
    t = sampler.timesteps[4]
    out = sampler.denoise_step(cond, x_t, t)
    np.testing.assert_allclose(invert_step(out.prev_sample, out), x_t, atol=1e-5)
    fresh = renoise(out.prev_sample, out.beta_t, torch.Generator().manual_seed(0))
    assert not np.allclose(fresh, x_t, atol=1e-2)
