"""The fit of sampled hands to the observed cloud: exact primitive depths, the fit's
guarantees (clear of the cloud, fingers stopped at first contact), and its effect on the
MuJoCo execution check."""

from __future__ import annotations

import collections

import numpy as np
import pytest
import torch
import trimesh

from armaware_ros.data import dataset
from armaware_ros.data.objects import convex_parts
from armaware_ros.geometry.pose_vector import matrix_to_pose7
from armaware_ros.model import GraspSampler, load_grasp_model
from armaware_ros.model.cloud_fit import CloudFitOptions, HandCloudFit, _backoff_stages, primitive_depth
from armaware_ros.sim.depth_camera import DepthCamera
from armaware_ros.sim.grasp_check import GraspCheck
from armaware_ros.sim.hand_model import HandModel


@pytest.fixture(scope="module")
def fit() -> HandCloudFit:
    return HandCloudFit("allegro_right", compile=False)


def random_rotation(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def open3d_signed_distance(mesh: trimesh.Trimesh, pts: np.ndarray) -> np.ndarray:
    """Signed distance to a closed mesh by open3d's RaycastingScene (negative inside)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(mesh.vertices.astype(np.float32)),
                        o3d.core.Tensor(mesh.faces.astype(np.uint32)))
    return scene.compute_signed_distance(o3d.core.Tensor(pts.astype(np.float32))).numpy()


def test_primitive_depth_matches_open3d_signed_distance():
    rng = np.random.default_rng(0)
    for _ in range(4):
        R, c = random_rotation(rng), rng.uniform(-0.05, 0.05, 3)
        half = rng.uniform(0.005, 0.03, 3)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, c
        box = trimesh.creation.box(extents=2 * half, transform=T)
        pts = c + rng.uniform(-0.05, 0.05, size=(300, 3))
        M = torch.tensor(np.vstack([R, -c @ R]))[None, None]  # [p, 1] @ M = R^T (p - c)
        depth = primitive_depth(M, torch.tensor(half)[None], torch.zeros(1), *torch.tensor(pts).T)
        expected = -open3d_signed_distance(box, pts).min()  # depth: positive inside
        assert float(depth) == pytest.approx(float(expected), abs=1e-5)
        # a sphere: the same kernel with zero half extents and a radius
        r = 0.02
        sphere = primitive_depth(M, torch.zeros(1, 3, dtype=torch.float64), torch.tensor([r]), *torch.tensor(pts).T)
        assert float(sphere) == pytest.approx(r - np.linalg.norm(pts - c, axis=1).min(), abs=1e-9)


def test_compiled_kernel_equals_eager(fit):
    compiled = HandCloudFit("allegro_right")
    rng = np.random.default_rng(1)
    T = torch.eye(4).repeat(6, 1, 1)
    T[:, :3, 3] = torch.tensor(rng.uniform(-0.05, 0.05, (6, 3)), dtype=torch.float32)
    q = torch.tensor(rng.uniform(0.0, 0.8, (6, 16)), dtype=torch.float32).clamp(
        torch.tensor(fit.config.lower, dtype=torch.float32), torch.tensor(fit.config.upper, dtype=torch.float32))
    pts = torch.tensor(rng.uniform(-0.1, 0.1, (400, 3)), dtype=torch.float32)
    a, _ = fit.depth(T, q, pts)
    b, _ = compiled.depth(T, q, pts)
    assert torch.allclose(a, b, atol=1e-6)


def box_surface(half=(0.03, 0.025, 0.05), n=1500, seed=0) -> torch.Tensor:
    mesh = trimesh.creation.box(extents=2 * np.asarray(half))
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return torch.tensor(pts + [0, 0, half[2]], dtype=torch.float32)


def test_fit_backs_off_until_clear_and_stops_fingers_at_first_contact(fit):
    pts = box_surface()
    o = fit.options
    # Palm facing -x toward the box's +x face (palm normal +x of palm_link -> world -x),
    # fingers up, pushed 1 cm into the box: the opened hand penetrates.
    R = torch.tensor([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]])
    poses = torch.eye(4).repeat(3, 1, 1)
    poses[:, :3, :3] = R
    palm_face = 0.0204  # half the palm box's thickness along the palm normal
    poses[:, :3, 3] = torch.tensor([[0.03 + palm_face - 0.01, 0.0, 0.07],
                                    [0.03 + palm_face + 0.002, 0.0, 0.07],
                                    [0.03 + palm_face - 0.02, 0.01, 0.05]])
    joints = torch.tensor(fit.config.open_pose, dtype=torch.float32).repeat(3, 1) + 0.3 * torch.tensor(
        fit.config.closing_direction, dtype=torch.float32)
    out = fit.fit(poses, joints, pts)
    assert out.fitted.all()
    opened = torch.maximum(out.joints - o.opening * fit._closing.float(), fit._lower.float())
    depth, _ = fit.depth(out.wrist_poses, torch.maximum(joints - o.opening * fit._closing.float(),
                                                        fit._lower.float()), pts)
    assert (depth.max(dim=1).values <= o.penetration_tolerance + 1e-6).all()
    assert out.backoff_m[0] >= 0.005 and out.backoff_m[2] >= out.backoff_m[0]
    # only along the approach (palm normal): the orientation is kept
    assert torch.allclose(out.wrist_poses[:, :3, :3], poses[:, :3, :3])
    moved = out.wrist_poses[:, :3, 3] - poses[:, :3, 3]
    assert torch.allclose(moved, out.backoff_m[:, None] * torch.tensor([1.0, 0, 0]), atol=1e-6)
    # first contact: a touching finger reaches the cloud at its joints; one step before it was
    # clear (up to the tolerance the opened hand is allowed)
    d_now, _ = fit.depth(out.wrist_poses, out.joints, pts)
    step_back = torch.maximum(out.joints - o.close_step * fit._closing.float(), opened)
    d_before, _ = fit.depth(out.wrist_poses, step_back, pts)
    assert out.touching.any()
    for b, f in zip(*torch.nonzero(out.touching).T.tolist(), strict=True):
        shapes = fit._shape_finger[f]
        assert d_now[b, shapes].max() > 0
        assert d_before[b, shapes].max() <= o.penetration_tolerance + 1e-6
    # a finger touching nothing closes at most max_extra_closing beyond the prediction
    limit = joints + o.max_extra_closing * fit._closing.float() + 1e-6
    assert (out.joints <= limit).all()


def test_each_hand_takes_its_first_clear_backoff_across_the_stages(fit):
    """Hands pushed 0-6 cm into the box need from none to all ten backoffs (and some more than ten):
    each gets the first backoff at which its opened hand is clear, as testing every backoff gives."""
    assert _backoff_stages(10) == [[1], [2, 3], [4, 5, 6, 7], [8, 9, 10]] and _backoff_stages(0) == []
    pts = box_surface()
    o = fit.options
    depths = torch.linspace(-0.002, 0.06, 24)
    poses = torch.eye(4).repeat(len(depths), 1, 1)
    poses[:, :3, :3] = torch.tensor([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]])
    poses[:, 0, 3] = 0.03 + 0.0204 - depths
    poses[:, 2, 3] = 0.07
    joints = torch.tensor(fit.config.open_pose, dtype=torch.float32).repeat(len(depths), 1)
    out = fit.fit(poses, joints, pts)
    opened = torch.maximum(joints - o.opening * fit._closing.float(), fit._lower.float())
    expected = []
    for b in range(len(depths)):
        clear = [k for k in range(o.backoff_steps + 1) if fit.depth(
            (poses[b] + torch.tensor([[0, 0, 0, k * o.backoff_step], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]))[None],
            opened[b:b + 1], pts)[0].max() <= o.penetration_tolerance]
        expected.append(clear[0] if clear else -1)
    expected = torch.tensor(expected)
    assert torch.equal(out.fitted, expected >= 0)
    torch.testing.assert_close(out.backoff_m, torch.where(expected > 0, expected * o.backoff_step, 0.0).float())
    assert {1, 2, 3}.issubset(set(expected.tolist())) and (expected >= 4).any() and (expected < 0).any()


def test_closing_all_steps_at_once_equals_the_stepwise_loop(fit):
    """The two closing paths (HandCloudFit._close_at_once for small batches, _close_stepwise
    for large ones) give bit-identical joints and contacts, over hands that touch the box, sit
    low enough for the support plane to stop a finger, or reach a joint limit."""
    pts = box_surface()
    rng = np.random.default_rng(3)
    B = 48
    poses = torch.eye(4).repeat(B, 1, 1)
    for b in range(B):
        yaw = rng.uniform(-np.pi, np.pi)
        R = torch.tensor([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        poses[b, :3, :3] = R.float() @ torch.tensor([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]])
        poses[b, :3, 3] = R.float() @ torch.tensor([0.055 + rng.uniform(0.0, 0.05), rng.uniform(-0.02, 0.02), 0.0])
        poses[b, 2, 3] = rng.uniform(-0.02, 0.09)
    closing = torch.tensor(fit.config.closing_direction, dtype=torch.float32)
    joints = torch.tensor(fit.config.open_pose, dtype=torch.float32) + torch.tensor(
        rng.uniform(0.0, 1.2, size=(B, fit.config.dof)), dtype=torch.float32) * closing
    stepwise = HandCloudFit(fit.config, CloudFitOptions(batched_closing_rows=0), compile=False)
    at_once = HandCloudFit(fit.config, CloudFitOptions(batched_closing_rows=10**6), compile=False)
    a, b = stepwise.fit(poses, joints, pts), at_once.fit(poses, joints, pts)
    assert torch.equal(a.joints, b.joints) and torch.equal(a.touching, b.touching)
    assert torch.equal(a.wrist_poses, b.wrist_poses) and torch.equal(a.fitted, b.fitted)
    assert a.fitted.sum() > B // 2 and 0 < a.touching.sum() < a.touching[a.fitted].numel()


def test_fit_keeps_grasps_it_cannot_clear(fit):
    pts = box_surface()
    poses = torch.eye(4)[None].clone()
    poses[0, :3, 3] = torch.tensor([0.0, 0.0, 0.05])  # palm centred inside the box, facing +x
    tight = HandCloudFit(fit.config, CloudFitOptions(backoff_steps=1), compile=False)
    joints = torch.tensor(fit.config.open_pose, dtype=torch.float32)[None]
    out = tight.fit(poses, joints, pts)
    assert not out.fitted[0] and not out.touching[0].any()
    assert torch.equal(out.wrist_poses, poses) and torch.equal(out.joints, joints)


def test_fit_reduces_penetration_failures_in_the_execution_check():
    """Three held-out test objects, 20 samples each: the fit removes most of the samples the
    check rejects for penetrating the object, and does not lose successes overall."""
    manifest = dataset.load_manifest("data/grasps")
    entries = [e for e in manifest.objects if e.split == "test"][:3]
    model = load_grasp_model()
    raw_sampler, fit_sampler = GraspSampler(model, fit_to_cloud=False), GraspSampler(model)
    check = GraspCheck(HandModel(manifest.hand))
    camera = DepthCamera()
    counts = {"raw": collections.Counter(), "fit": collections.Counter()}
    for k, entry in enumerate(entries):
        cloud = camera.random_views(dataset.object_mesh(entry), np.random.default_rng([5, k]), 1, 512)[0]
        world = check.make_world(convex_parts(entry))
        for name, sampler in (("raw", raw_sampler), ("fit", fit_sampler)):
            out = sampler.sample(cloud, None, 20, seed=k)
            assert torch.isfinite(out.wrist_poses).all() and torch.isfinite(out.joints).all()
            pose7 = matrix_to_pose7(out.wrist_poses.double()).numpy()
            for b in range(20):
                counts[name][check.check(world, pose7[b], out.joints[b].double().numpy()).reason] += 1
    raw, fitted = counts["raw"], counts["fit"]
    assert raw["penetration_object"] >= 5  # the failure the fit is for (27 here when written)
    assert fitted["penetration_object"] <= raw["penetration_object"] // 3
    assert fitted["success"] >= raw["success"]
