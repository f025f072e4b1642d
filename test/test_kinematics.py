"""Arm and hand kinematics against pytorch-kinematics and finite differences (float64)."""

import pytest
import pytorch_kinematics as pk
import torch

from armaware_ros.assets import resolve
from armaware_ros.kinematics.arm import load_arm
from armaware_ros.kinematics.hand import HandModel

torch.manual_seed(0)


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request):
    return load_arm(request.param)


def random_q(arm, n):
    lo, hi = arm.lower.clamp(min=-3.0), arm.upper.clamp(max=3.0)
    return lo + (hi - lo) * torch.rand(n, arm.dof, dtype=torch.float64)


def test_fk_of_every_link_matches_pytorch_kinematics(arm):
    q = random_q(arm, 64)
    fk = arm.fk(q)
    chain = pk.build_chain_from_urdf(resolve(arm.urdf_spec).read_bytes()).to(dtype=torch.float64)
    ref = chain.forward_kinematics(q if chain.n_joints == arm.dof else torch.cat(
        [q, torch.zeros(q.shape[0], chain.n_joints - arm.dof, dtype=torch.float64)], dim=1))
    assert chain.get_joint_parameter_names()[: arm.dof] == arm.joint_names
    for f, name in enumerate(arm.tree.frame_names[:-1]):  # the last frame is the hand mount
        T_ref = ref[name].get_matrix()
        assert torch.allclose(fk.matrix(f), T_ref, atol=1e-6), name
    # the wrist frame is the flange composed with the configured mount
    T_wrist = ref[arm.flange_link].get_matrix() @ arm.mount
    assert torch.allclose(arm.wrist_pose(q), T_wrist, atol=1e-6)


def test_wrist_jacobian_matches_pytorch_kinematics_and_finite_differences(arm):
    q = random_q(arm, 16)
    J = arm.wrist_jacobian(q)
    chain = pk.build_serial_chain_from_urdf(resolve(arm.urdf_spec).read_bytes(), arm.flange_link,
                                            arm.base_link).to(dtype=torch.float64)
    J_ref = chain.jacobian(q, locations=arm.mount[:3, 3].expand(q.shape[0], 3))
    assert torch.allclose(J, J_ref, atol=1e-6)
    h = 1e-6
    for i in range(arm.dof):
        dq = torch.zeros_like(q)
        dq[:, i] = h
        Tp, Tm = arm.wrist_pose(q + dq), arm.wrist_pose(q - dq)
        v = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
        dR = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h) @ arm.wrist_pose(q)[:, :3, :3].transpose(1, 2)
        w = torch.stack([dR[:, 2, 1], dR[:, 0, 2], dR[:, 1, 0]], dim=1)
        assert torch.allclose(J[:, :3, i], v, atol=1e-7)
        assert torch.allclose(J[:, 3:, i], w, atol=1e-7)


def test_point_jacobian_on_a_link_matches_finite_differences(arm):
    q = random_q(arm, 8)
    frame = arm.tree.frame_index(arm.tree.frame_names[3])
    offset = torch.tensor([0.02, -0.03, 0.05], dtype=torch.float64)

    def point(qq):
        fk = arm.fk(qq)
        return (fk.R[:, frame] @ offset) + fk.p[:, frame]

    fk = arm.fk(q)
    J = arm.tree.point_jacobian(fk, torch.full((8,), frame), point(q))
    h = 1e-6
    for i in range(arm.dof):
        dq = torch.zeros_like(q)
        dq[:, i] = h
        assert torch.allclose(J[:, :3, i], (point(q + dq) - point(q - dq)) / (2 * h), atol=1e-7)


def test_hand_fk_matches_pytorch_kinematics():
    arm = load_arm("ur5")
    hand: HandModel = arm.hand
    q = hand.tree.lower + (hand.tree.upper - hand.tree.lower) * torch.rand(8, hand.dof, dtype=torch.float64)
    chain = pk.build_chain_from_urdf(resolve(hand.urdf_spec).read_bytes()).to(dtype=torch.float64)
    names = chain.get_joint_parameter_names()
    q_pk = q[:, [hand.tree.joint_names.index(n) for n in names]]
    ref = chain.forward_kinematics(q_pk)
    fk = hand.tree.forward(q)
    for f, name in enumerate(hand.tree.frame_names):
        # pytorch-kinematics parses URDF origins in float32, hence 1e-6 and not 1e-12
        assert torch.allclose(fk.matrix(f), ref[name].get_matrix(), atol=1e-6), name


def test_bad_arm_inputs_raise_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown arm 'ur42'"):
        load_arm("ur42")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_arm(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    text = (resolve_config("ur5")).read_text().replace(
        "example-robot-data:ur_description/urdf/ur5_robot.urdf", "example-robot-data:ur_description/urdf/nope.urdf")
    spheres = resolve_config("ur5").parent / "ur5_spheres.yaml"
    bad.write_text(text.replace("spheres: ur5_spheres.yaml", f"spheres: {spheres}"))
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        load_arm(bad)
    arm = load_arm("ur5")
    with pytest.raises(ValueError, match="6 joint values"):
        arm.fk(torch.zeros(3, 5, dtype=torch.float64))


def resolve_config(name):
    from armaware_ros.kinematics.config_paths import find_config

    return find_config("arms", name)


def test_compiled_forward_equals_forward():
    from armaware_ros.kinematics.arm import load_arm

    arm = load_arm("ur5")
    hand = arm.hand
    q = hand.open_pose + 0.3 * torch.rand(7, hand.dof, dtype=torch.float64)
    a, b = hand.tree.forward(q), hand.tree.compiled_forward(q)
    assert torch.allclose(a.R, b.R, atol=1e-12) and torch.allclose(a.p, b.p, atol=1e-12)
    # the compiled form writes the 3x3 products as sums (fusible): equal to rounding
    q_arm = arm.home + torch.rand(9, arm.dof, dtype=torch.float64) - 0.5
    eager, compiled = arm.tree.forward(q_arm), arm.tree.compiled_forward(q_arm)
    assert torch.allclose(eager.R, compiled.R, atol=1e-12) and torch.allclose(eager.p, compiled.p, atol=1e-12)
    # batched sphere centres go through their own compiled function
    centres = hand.sphere_centres(q)
    assert hand._compiled_centres.compiled
    torch.testing.assert_close(centres, hand.spheres.world_centres(a), rtol=0, atol=1e-12)
    # the open pose's centres are cached, and a copy is handed out
    c = hand.sphere_centres(None)
    c += 1.0
    assert torch.allclose(hand.sphere_centres(None), hand.spheres.world_centres(hand.tree.forward(hand.open_pose)))
