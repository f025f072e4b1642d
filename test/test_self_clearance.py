"""The self-collision term (guidance/self_clearance.py, SamplerOptions.self_collision): its
clearance is the named pairs' sphere distance, it keeps q* off self-colliding IK branches, its
closed-form gradient matches finite differences, and an arm without pairs is refused by name."""

from __future__ import annotations

import pytest
import torch

from armaware_ros.evaluation.synthetic_model import box_cloud, synthetic_grasp_model
from armaware_ros.guidance import ArmAwareSampler
from armaware_ros.guidance.arm_value import ArmConstraints, CostWeights
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.scene.scene_file import load_scene

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def panda():
    return load_arm("panda")


@pytest.fixture(scope="module")
def constraints(panda):
    return ArmConstraints(panda, load_scene("s4_partition"), hand_spheres=True)


def _random_q(panda, n: int, seed: int) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    return panda.lower + (panda.upper - panda.lower) * torch.rand(n, panda.dof, generator=gen, dtype=torch.float64)


def test_the_self_clearance_is_the_smallest_gap_between_the_named_links_spheres(panda, constraints):
    q = _random_q(panda, 64, seed=1)
    fk = panda.fk(q)
    hand = panda.hand.sphere_centres(None, dtype=torch.float64)
    d, _ = constraints._self.clearance(fk, hand)
    arm_c = panda.spheres.world_centres(fk)  # (B, S, 3), every arm sphere
    Rw, pw = fk.R[:, panda.wrist_frame], fk.p[:, panda.wrist_frame]
    hand_c = torch.einsum("bij,sj->bsi", Rw, hand) + pw[:, None]

    def spheres(link):
        arm_rows = [i for i, n in enumerate(panda.spheres.link_names) if n == link]
        hand_rows = [i for i, n in enumerate(panda.hand.spheres.link_names) if n == link]
        return (torch.cat([arm_c[:, arm_rows], hand_c[:, hand_rows]], dim=1),
                torch.cat([panda.spheres.radius[arm_rows], panda.hand.spheres.radius[hand_rows]]))

    expected = torch.full((64,), float("inf"), dtype=torch.float64)
    for a, b in panda.config["self_collision_pairs"]:
        (ca, ra), (cb, rb) = spheres(a), spheres(b)
        gap = (ca[:, :, None] - cb[:, None]).norm(dim=-1) - ra[:, None] - rb[None]
        expected = torch.minimum(expected, gap.flatten(1).min(dim=1).values)
    torch.testing.assert_close(d, expected)
    assert (d < 0).any() and (d > 0).any()


def test_the_term_keeps_q_star_off_self_colliding_branches(panda, constraints):
    q = _random_q(panda, 400, seed=2)
    x = panda.wrist_pose(q)
    lam = torch.full((400,), 30.0, dtype=torch.float64)
    plain = constraints.evaluate(x, CostWeights(lambda_c=lam, alpha=0.7), gradient=False)
    with_self = constraints.evaluate(x, CostWeights(lambda_c=lam, alpha=0.7, use_self_collision=True), gradient=False)
    assert plain.self_clearance is None
    fk = panda.fk(plain.q)
    d_plain, _ = constraints._self.clearance(fk, panda.hand.sphere_centres(None, dtype=torch.float64))
    moved = (d_plain < 0) & (with_self.self_clearance > 0)
    assert moved.sum() >= 10  # poses whose q* folded the arm into itself, and another branch does not
    assert (with_self.branch[moved] != plain.branch[moved]).all()
    assert (with_self.f >= plain.f - 1e-12).all()
    assert (with_self.self_clearance >= torch.minimum(d_plain, with_self.self_clearance)).all()


def test_the_self_clearance_gradient_in_the_joints_matches_finite_differences(panda, constraints):
    """d d_self / dq at the closest pair, which the closed-form gradient maps through (J^T J +
    lambda_q^2 I)^-1 J^T as it does the scene term's (the Panda's IK holds q7 on a grid, so g's own
    finite differences in the pose follow another path through the joints than J's pseudo-inverse)."""
    q = _random_q(panda, 300, seed=3)
    local = panda.hand.sphere_centres(None, dtype=torch.float64)
    d, pair = constraints._self.clearance(panda.fk(q), local)
    near = (d > -0.03) & (d < 0.03)
    q, pair = q[near][:32], pair[near][:32]
    fk = panda.fk(q)
    grad = constraints._self.gradient(fk, local, pair, panda.tree, panda.tree.joint_axes(fk))
    eps, fd = 1e-6, torch.zeros_like(q)
    same = torch.ones(q.shape[0], dtype=torch.bool)
    for j in range(panda.dof):
        dq = torch.zeros_like(q)
        dq[:, j] = eps
        (hi, p_hi), (lo, p_lo) = (constraints._self.clearance(panda.fk(q + s * dq), local) for s in (1.0, -1.0))
        same &= (p_hi == pair) & (p_lo == pair)
        fd[:, j] = (hi - lo) / (2 * eps)
    assert same.sum() >= 24
    torch.testing.assert_close(grad[same], fd[same], rtol=1e-5, atol=1e-7)


def test_the_term_moves_the_guidance_gradient(panda, constraints):
    """With the term, grad g gains (J^+)^T slope d d_self / dq where the pair is near contact, and
    keeps its other parts: the scene-only gradient is what remains with the term's slope at zero."""
    q = _random_q(panda, 300, seed=4)
    x = panda.wrist_pose(q)
    lam = torch.full((300,), 30.0, dtype=torch.float64)
    on = constraints.evaluate(x, CostWeights(lambda_c=lam, alpha=0.7, kappa=2000.0, use_self_collision=True))
    off = constraints.evaluate(x, CostWeights(lambda_c=lam, alpha=0.7, kappa=2000.0))
    same_q = (on.branch == off.branch)
    touching = same_q & (on.self_clearance < 0.0)
    far = same_q & (on.self_clearance > 0.012)  # slope below e^-24 (links 5 and 7 are never 17 mm apart)
    assert touching.sum() >= 5 and far.sum() >= 5
    assert ((on.grad_twist[touching] - off.grad_twist[touching]).norm(dim=-1) > 1e-3).all()
    torch.testing.assert_close(on.grad_twist[far], off.grad_twist[far], rtol=1e-6, atol=1e-8)


def test_an_arm_without_pairs_is_refused_by_name():
    ur5 = load_arm("ur5")
    sampler = ArmAwareSampler(synthetic_grasp_model(), ur5, "s1_corridor")
    with pytest.raises(ValueError, match="self_collision_pairs"):
        sampler.sample(box_cloud((0.6, 0.0, 0.25)), num_candidates=4, seed=0, options={"self_collision": True})


def test_the_panda_samples_with_the_term_and_its_margin(panda):
    from armaware_ros.guidance import load_sampler_options

    assert load_sampler_options(arm="panda").self_collision_margin == 0.015  # config/sampler.yaml, arms
    assert not load_sampler_options(arm="panda").self_collision
    sampler = ArmAwareSampler(synthetic_grasp_model(), panda, "s4_partition")
    cloud = box_cloud((0.46, 0.0, 0.2))
    off = sampler.sample(cloud, num_candidates=8, seed=0)
    on = sampler.sample(cloud, num_candidates=8, seed=0, options={"self_collision": True})
    assert on.wrist_poses.shape == (8, 4, 4) and not (on.wrist_poses == off.wrist_poses).all()
