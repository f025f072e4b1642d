"""Costs, q*, and the closed-form value gradient against autograd and finite differences."""

import pytest
import torch

from armaware_ros.constraints.value import ArmConstraint, ConstraintWeights
from armaware_ros.geometry.pose_vector import matrix_to_pose_vector, pose_vector_to_matrix
from armaware_ros.geometry.twist import apply_twist, skew
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.scene.scene_file import load_scene

torch.manual_seed(3)


@pytest.fixture(scope="module")
def scene():
    return load_scene("bench_six_obstacles")


@pytest.fixture(scope="module", params=["ur5", "panda"])
def constraint(request, scene):
    arm = load_arm(request.param)
    return ArmConstraint(arm, scene, ConstraintWeights(alpha=0.5, kappa=40.0, lambda_s=0.2, lambda_q=0.05))


def near_obstacle_poses(constraint, n, clearance=(-0.03, 0.12), reachable=True):
    """Wrist poses whose best configuration is close to an obstacle, so every term matters;
    with reachable=False, pushed 0.4 m outward so that no IK branch reaches them."""
    arm = constraint.arm
    q = arm.home + 0.5 * torch.randn(8 * n, arm.dof, dtype=torch.float64)
    x = arm.wrist_pose(q)
    if not reachable:
        x[:, :3, 3] += 0.4 * x[:, :3, 3] / x[:, :3, 3].norm(dim=1, keepdim=True)
    r = constraint.evaluate(x, arm.home, with_gradient=False)
    d = r.clearance.gather(1, r.best[:, None]).squeeze(1)
    keep = (d > clearance[0]) & (d < clearance[1])
    if not reachable:
        keep &= r.position_error > 0.05
    assert keep.sum() >= n
    return x[keep][:n]


def first_order_twist(x, xi):
    """x (+) xi to first order (exact derivative at xi = 0, and autograd-safe there)."""
    R = (torch.eye(3, dtype=x.dtype) + skew(xi[:, 3:])) @ x[:, :3, :3]
    out = x.clone()
    out[:, :3, :3] = R
    out[:, :3, 3] = x[:, :3, 3] + xi[:, :3]
    return out


@pytest.mark.parametrize("reachable", [True, False])
def test_closed_form_gradient_matches_autograd_of_the_composed_function(constraint, reachable):
    arm, w = constraint.arm, constraint.weights
    x = near_obstacle_poses(constraint, 24, reachable=reachable)
    q_cur = arm.home + 0.1
    lam = torch.linspace(0.5, 2.0, 24, dtype=torch.float64)
    r = constraint.evaluate(x, q_cur, lambda_c=lam)
    if not reachable:
        assert (r.position_error > 0.05).all()

    J = arm.wrist_jacobian(r.q_star)
    n = arm.dof
    J_pinv = torch.linalg.solve(J.transpose(1, 2) @ J + w.lambda_q**2 * torch.eye(n, dtype=torch.float64),
                                J.transpose(1, 2))
    xi = torch.zeros(24, 6, dtype=torch.float64, requires_grad=True)
    q = r.q_star + (J_pinv @ xi.unsqueeze(-1)).squeeze(-1)
    hand = constraint.spheres.hand_centres(None, torch.float64)
    f = constraint.costs(first_order_twist(x, xi), q[:, None], q_cur.expand(24, n), hand, lam, brute_force=True)
    f = f["f"][:, 0]
    assert torch.allclose(f.detach(), r.g, atol=1e-12)
    (auto,) = torch.autograd.grad(f.sum(), xi)
    assert torch.allclose(r.grad_twist, auto, atol=1e-9, rtol=1e-7)
    # the collision term is active in this set, not only reach and joint proximity
    assert (r.f_colli.gather(1, r.best[:, None]) > 1e-3).any()


def test_gradient_matches_finite_differences_of_g(scene):
    arm = load_arm("ur5")
    # tiny damping: J_l^+ -> J^-1, the exact derivative of the closed-form IK
    constraint = ArmConstraint(arm, scene, ConstraintWeights(kappa=40.0, lambda_s=0.2, lambda_q=1e-7))
    x = near_obstacle_poses(constraint, 30)
    q_cur = arm.home + 0.1
    r = constraint.evaluate(x, q_cur)
    h = 1e-6
    fd = torch.zeros(30, 6, dtype=torch.float64)
    same = torch.ones(30, dtype=torch.bool)
    for i in range(6):
        e = torch.zeros(30, 6, dtype=torch.float64)
        e[:, i] = h
        rp, rm = constraint.evaluate(apply_twist(x, e), q_cur), constraint.evaluate(apply_twist(x, -e), q_cur)
        fd[:, i] = (rp.g - rm.g) / (2 * h)
        for rr in (rp, rm):
            same &= (rr.best == r.best) & (rr.closest_sphere == r.closest_sphere)
    well_conditioned = torch.linalg.svdvals(arm.wrist_jacobian(r.q_star))[:, -1] > 0.05
    ok = same & well_conditioned
    assert ok.sum() >= 18
    err = (fd[ok] - r.grad_twist[ok]).abs().amax(dim=1) / (1e-3 + r.grad_twist[ok].abs().amax(dim=1))
    assert err.max() < 1e-3


def test_descending_the_gradient_pulls_unreachable_poses_back(constraint):
    arm = constraint.arm
    x = arm.wrist_pose(arm.home.expand(16, arm.dof) + 0.3 * torch.randn(16, arm.dof, dtype=torch.float64))
    x[:, :3, 3] += 1.0 * x[:, :3, 3] / x[:, :3, 3].norm(dim=1, keepdim=True)  # 1 m outside the reach
    r = constraint.evaluate(x, arm.home)
    assert (r.position_error > 0.3).all() and torch.isfinite(r.grad_twist).all()
    step = -0.01 * r.grad_twist / r.grad_twist.norm(dim=1, keepdim=True)
    r2 = constraint.evaluate(apply_twist(x, step), arm.home)
    # the clamped nearest configuration does not move exactly as the damped least-squares
    # sensitivity assumes, so the step is a descent direction for most, not all, poses
    assert (r2.g < r.g).float().mean() >= 0.75
    assert r2.g.mean() < r.g.mean()
    assert r2.position_error.mean() < r.position_error.mean()


def test_q_star_is_the_argmin_of_f_over_the_solutions_inside_the_limits(constraint):
    arm = constraint.arm
    x = arm.wrist_pose(arm.home + 0.4 * torch.randn(64, arm.dof, dtype=torch.float64))
    r = constraint.evaluate(x, arm.home, with_gradient=False, all_branches=True)
    pruned = constraint.evaluate(x, arm.home, with_gradient=False)
    assert torch.equal(pruned.best, r.best) and torch.allclose(pruned.g, r.g, rtol=0, atol=1e-12)
    assert (pruned.f <= r.f + 1e-12).all()  # pruned branches report a lower bound of f ...
    eligible = pruned.solutions.within_limits | ~pruned.solutions.within_limits.any(dim=1, keepdim=True)
    assert (pruned.f >= pruned.g[:, None] - 1e-12)[eligible].all()  # ... that is still no better than q*
    assert torch.allclose(pruned.f[pruned.evaluated], r.f[pruned.evaluated], rtol=0, atol=1e-12)
    assert pruned.evaluated.float().mean() < 1.0
    f = torch.where(r.solutions.within_limits, r.f, torch.inf)
    has = r.solutions.within_limits.any(dim=1)
    assert torch.equal(r.best[has], f[has].argmin(dim=1))
    assert torch.allclose(r.g, r.f.gather(1, r.best[:, None]).squeeze(1))
    assert (r.position_error[has] < 1e-6).float().mean() > 0.9


def test_pose_vector_gradient_matches_autograd_through_the_pose_vector(constraint):
    arm, w = constraint.arm, constraint.weights
    x = near_obstacle_poses(constraint, 8)
    v = matrix_to_pose_vector(x)
    v = v + 0.05 * torch.randn_like(v) * torch.tensor([0.0] * 3 + [1.0] * 6, dtype=torch.float64)  # non-unit 6-D part
    x = pose_vector_to_matrix(v)
    r = constraint.evaluate(x, arm.home)
    grad_v = r.pose_vector_gradient(v)

    J = arm.wrist_jacobian(r.q_star)
    J_pinv = torch.linalg.solve(J.transpose(1, 2) @ J + w.lambda_q**2 * torch.eye(arm.dof, dtype=torch.float64),
                                J.transpose(1, 2))
    dv = torch.zeros_like(v, requires_grad=True)
    x2 = pose_vector_to_matrix(v + dv)
    # the twist that x2 is of x, to first order: v = dp, w = vee(dR R^T)
    dR = x2[:, :3, :3] @ x[:, :3, :3].transpose(1, 2)
    xi = torch.cat([x2[:, :3, 3] - x[:, :3, 3], 0.5 * torch.stack(
        [dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0], dR[:, 1, 0] - dR[:, 0, 1]], dim=1)], dim=1)
    q = r.q_star + (J_pinv @ xi.unsqueeze(-1)).squeeze(-1)
    hand = constraint.spheres.hand_centres(None, torch.float64)
    f = constraint.costs(x2, q[:, None], arm.home.expand(8, arm.dof), hand, torch.ones(8, dtype=torch.float64),
                         brute_force=True)
    (auto,) = torch.autograd.grad(f["f"].sum(), dv)
    assert torch.allclose(grad_v, auto, atol=1e-8, rtol=1e-6)


@pytest.fixture(scope="module")
def fused(constraint, scene):
    """The same constraint with the compiled clearance kernel (compiles on first use)."""
    return ArmConstraint(constraint.arm, scene, constraint.weights, clearance="fused")


@pytest.mark.parametrize("cap", [None, float("inf")])
@pytest.mark.parametrize("kernel", ["grouped", "fused"])
def test_clearance_kernels_equal_the_brute_force_minimum(constraint, fused, kernel, cap):
    arm = constraint.arm
    if kernel == "fused":
        constraint = fused
    x = arm.wrist_pose(arm.home + 0.6 * torch.randn(100, arm.dof, dtype=torch.float64))
    sol = arm.ik(x)
    fk = arm.fk(sol.q)
    q_hand = arm.hand.open_pose + 0.4 * torch.rand(100, arm.hand.dof, dtype=torch.float64)
    for hand in (constraint.spheres.hand_centres(None, torch.float64), arm.hand.sphere_centres(q_hand)):
        constraint.weights.clearance_cap = cap
        try:
            d, s = constraint.clearance(fk, hand, sol.exact)
            d_ref, s_ref = constraint.clearance_brute_force(fk, hand)
        finally:
            constraint.weights.clearance_cap = None
        # exact IK branches share the wrist pose to ~1e-11, hence not bit-identical
        assert torch.allclose(d, d_ref, rtol=0, atol=1e-9)
        below = d_ref < constraint.weights.cap
        assert below.float().mean() > 0.2
        assert torch.equal(s[below], s_ref[below])


def test_fused_and_grouped_kernels_give_the_same_value_and_gradient(constraint, fused):
    arm = constraint.arm
    x = near_obstacle_poses(constraint, 32)
    q_hand = arm.hand.open_pose + 0.3 * torch.rand(32, arm.hand.dof, dtype=torch.float64)
    a = constraint.evaluate(x, arm.home + 0.1, lambda_c=2.0, q_hand=q_hand)
    b = fused.evaluate(x, arm.home + 0.1, lambda_c=2.0, q_hand=q_hand)
    assert torch.equal(a.best, b.best)
    assert torch.allclose(a.g, b.g, rtol=0, atol=1e-12)
    assert torch.allclose(a.grad_twist, b.grad_twist, rtol=0, atol=1e-9)
    assert (a.f_colli.gather(1, a.best[:, None]) > 1e-3).any()


def test_fused_kernel_refuses_mesh_scenes():
    import trimesh

    from armaware_ros.scene.mesh_sdf import MeshSdf
    from armaware_ros.scene.scene import Obstacle, Scene

    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    scene = Scene([Obstacle("crate", "mesh", torch.eye(4, dtype=torch.float64).numpy(),
                            mesh=MeshSdf(mesh.vertices, mesh.faces))], name="crates")
    with pytest.raises(ValueError, match="crates.*mesh obstacles"):
        ArmConstraint(load_arm("ur5"), scene, clearance="fused")
    with pytest.raises(ValueError, match="clearance must be one of"):
        ArmConstraint(load_arm("ur5"), scene, clearance="octree")


def test_hand_joints_move_the_hand_spheres(constraint):
    arm = constraint.arm
    x = near_obstacle_poses(constraint, 8)
    closed = arm.hand.open_pose.clone()
    closed[[1, 2, 5, 6, 9, 10]] = 1.4
    r_open = constraint.evaluate(x, arm.home, with_gradient=False)
    r_closed = constraint.evaluate(x, arm.home, q_hand=closed.expand(8, -1), with_gradient=False)
    assert not torch.allclose(r_open.clearance.gather(1, r_open.best[:, None]),
                              r_closed.clearance.gather(1, r_closed.best[:, None]))


@pytest.mark.parametrize("kernel", ["grouped", "fused"])
def test_bad_constraint_inputs_raise(constraint, fused, kernel):
    constraint = fused if kernel == "fused" else constraint  # the fused path checks poses compiled
    arm = constraint.arm
    x = arm.wrist_pose(arm.home[None])
    skewed = x.clone()
    skewed[0, 0, 1] += 0.01
    with pytest.raises(ValueError, match="not orthonormal"):
        constraint.evaluate(skewed, arm.home)
    with pytest.raises(ValueError, match="q_cur"):
        constraint.evaluate(x, torch.zeros(arm.dof + 1, dtype=torch.float64))
    with pytest.raises(ValueError, match="NaN or inf"):
        constraint.evaluate(x * float("nan"), arm.home)
    with pytest.raises(ValueError, match="empty batch"):
        constraint.evaluate(x[:0], arm.home)
    with pytest.raises(ValueError, match="hand joints"):
        constraint.evaluate(x, arm.home, q_hand=torch.zeros(1, 3, dtype=torch.float64))
    with pytest.raises(ValueError, match="alpha"):
        ConstraintWeights(alpha=1.5)
