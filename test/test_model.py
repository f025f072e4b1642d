"""The grasp model: scheduler, normalization, shipped weights, sampling API and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from armaware_ros.model import (
    CloudError,
    DDIMScheduler,
    GraspModel,
    GraspModelConfig,
    GraspModelWeightsError,
    GraspSampler,
    PoseNormalizer,
    load_grasp_model,
    save_grasp_model,
)
from armaware_ros.model.weights import default_weights_path


def box_cloud(n: int = 600, seed: int = 0) -> np.ndarray:
    """Points on the top and two visible sides of a 6 x 4 x 10 cm box on the table."""
    rng = np.random.default_rng(seed)
    half = np.array([0.03, 0.02, 0.05])
    pts = rng.uniform(-half, half, size=(n, 3))
    face = rng.integers(0, 3, n)
    pts[face == 0, 2] = half[2]
    pts[face == 1, 0] = -half[0]
    pts[face == 2, 1] = -half[1]
    pts[:, 2] += half[2]
    return pts.astype(np.float32)


@pytest.fixture(scope="module")
def sampler() -> GraspSampler:
    return GraspSampler(load_grasp_model())


# ---- scheduler -------------------------------------------------------------------------
def test_ddim_schedule_and_exact_reconstruction():
    sch = DDIMScheduler(num_inference_steps=10)
    assert sch.timesteps.tolist() == [999, 899, 799, 699, 599, 499, 399, 299, 199, 99]
    x0 = torch.randn(5, 9)
    noise = torch.randn(5, 9)
    x = sch.add_noise(x0, noise, torch.full((5,), 999))
    for t in sch.timesteps.tolist():
        # the true noise of x_t w.r.t. x0 is a perfect predictor: DDIM must land on x0
        abar = sch.alpha_bar(t)
        eps = (x - abar**0.5 * x0) / (1 - abar) ** 0.5
        out = sch.step(eps, t, x)
        assert torch.allclose(out.pred_original_sample, x0, atol=1e-4)
        assert 0.0 < out.beta_t < 1.0
        assert out.alpha_bar_prev > out.alpha_bar_t
        assert math.isclose(out.beta_t, 1 - out.alpha_bar_t / out.alpha_bar_prev)
        x = out.prev_sample
    assert out.prev_timestep == -1 and out.alpha_bar_prev == 1.0
    assert torch.allclose(x, x0, atol=1e-4)


def test_clipped_step_keeps_x0_in_range():
    sch = DDIMScheduler(num_inference_steps=10, clip_sample=[3.0] * 3 + [1.0] * 6)
    x = torch.full((2, 9), 5.0)
    out = sch.step(torch.full((2, 9), -50.0), 999, x)
    assert out.pred_original_sample[:, :3].max() <= 3.0 and out.pred_original_sample[:, 3:].max() <= 1.0
    abar = out.alpha_bar_t
    assert torch.allclose(x, abar**0.5 * out.pred_original_sample + (1 - abar) ** 0.5 * out.pred_noise, atol=1e-4)


def test_scheduler_rejects_bad_settings():
    with pytest.raises(ValueError, match="num_inference_steps"):
        DDIMScheduler(num_inference_steps=0)
    with pytest.raises(ValueError, match="not in the inference schedule"):
        DDIMScheduler(num_inference_steps=10).step(torch.zeros(1, 9), 5, torch.zeros(1, 9))


# ---- normalization ---------------------------------------------------------------------
def test_normalizer_round_trip_and_gradient_rule():
    torch.manual_seed(0)
    norm = PoseNormalizer(torch.tensor([0.4, -0.2, 0.1]), 0.1)
    v = torch.randn(8, 9)
    T = norm.to_matrix(v)
    v2 = norm.to_vector(T)
    assert torch.allclose(norm.to_matrix(v2), T, atol=1e-5)
    assert torch.allclose(v2[:, :3], v[:, :3], atol=1e-5)
    # d/dv of a function of the metric translation = scale * its metric gradient
    v = v.requires_grad_(True)
    g = (norm.to_matrix(v)[:, :3, 3] ** 2).sum()
    (grad_v,) = torch.autograd.grad(g, v)
    grad_p = 2 * norm.to_matrix(v)[:, :3, 3].detach()
    assert torch.allclose(grad_v[:, :3], norm.translation_gradient_to_vector(grad_p), atol=1e-5)


# ---- shipped weights and sampling ------------------------------------------------------
def test_single_cloud_farthest_points_match_the_batched_loop():
    """One cloud takes the numpy loop, a batch the torch loop: the same indices, ties included."""
    from armaware_ros.model.encoder import farthest_point_sample

    gen = torch.Generator().manual_seed(4)
    clouds = [torch.randn(2048, 3, generator=gen) * 0.1, torch.round(torch.rand(900, 3, generator=gen) * 20) / 100]
    for cloud in clouds:
        for count in (512, 32):
            batched = farthest_point_sample(torch.stack([cloud, cloud.flip(0)]), count)[0]
            single = farthest_point_sample(cloud[None], count)[0]
            assert torch.equal(single, batched)
            assert len(set(single.tolist())) == count


def test_shipped_weights_give_finite_poses_with_rotations(sampler):
    meta = sampler.model.metadata
    assert meta["hand"] == "allegro_right" and meta["training_command"] and meta["dataset_version"]
    out = sampler.sample(box_cloud(), np.eye(4), num_grasps=64, seed=0)
    assert out.wrist_poses.shape == (64, 4, 4) and out.joints.shape == (64, 16) and out.scores.shape == (64,)
    assert torch.isfinite(out.wrist_poses).all() and torch.isfinite(out.joints).all()
    R = out.wrist_poses[:, :3, :3]
    assert torch.allclose(R @ R.transpose(1, 2), torch.eye(3).expand(64, 3, 3), atol=1e-4)
    assert torch.allclose(torch.linalg.det(R), torch.ones(64), atol=1e-4)
    assert ((out.scores >= 0) & (out.scores <= 1)).all()
    # wrists stay near the object: x0_hat is clipped to 0.3 m per axis from the centroid
    centre = torch.as_tensor(box_cloud()).mean(0)
    assert (out.wrist_poses[:, :3, 3] - centre).abs().max() <= 0.3 + 1e-4
    assert (out.wrist_poses[:, :3, 3] - centre).norm(dim=1).median() < 0.15


def test_sampling_is_reproducible_for_a_seed(sampler):
    a = sampler.sample(box_cloud(), None, num_grasps=32, seed=7)
    b = sampler.sample(box_cloud(), None, num_grasps=32, seed=7)
    c = sampler.sample(box_cloud(), None, num_grasps=32, seed=8)
    assert torch.equal(a.wrist_poses, b.wrist_poses) and torch.equal(a.scores, b.scores)
    assert not torch.allclose(a.wrist_poses, c.wrist_poses)


def test_cloud_frame_and_transform_give_the_same_model_frame_grasps(sampler):
    cloud = box_cloud()
    yaw, shift = 0.7, np.array([0.5, -0.3, 0.8])
    c, s = math.cos(yaw), math.sin(yaw)
    model_to_cloud = np.array([[c, -s, 0, shift[0]], [s, c, 0, shift[1]], [0, 0, 1, shift[2]], [0, 0, 0, 1]])
    cloud_in_camera = cloud @ model_to_cloud[:3, :3].T + model_to_cloud[:3, 3]
    direct = sampler.sample(cloud, None, num_grasps=16, seed=3)
    via = sampler.sample(cloud_in_camera, np.linalg.inv(model_to_cloud), num_grasps=16, seed=3)
    assert torch.allclose(direct.wrist_poses, via.wrist_poses, atol=2e-3)
    in_cloud = sampler.sample(cloud_in_camera, np.linalg.inv(model_to_cloud), 16, seed=3, frame="cloud")
    back = torch.as_tensor(model_to_cloud, dtype=torch.float32) @ direct.wrist_poses
    assert torch.allclose(in_cloud.wrist_poses, back, atol=2e-3)


def test_guided_sampler_building_blocks(sampler):
    cond = sampler.prepare(box_cloud())
    x = sampler.initial_noise(10, seed=0)
    for t in sampler.timesteps:
        step = sampler.denoise_step(cond, x, t)
        assert step.pred_original_sample.shape == (10, 9) and 0 < step.beta_t < 1
        x = step.prev_sample
    out = sampler.finish(cond, x)
    # finish fits the hands to the cloud: each pose moved only back along its palm normal
    assert torch.allclose(out.pose_vectors, cond.normalizer.to_vector(out.wrist_poses), atol=1e-5)
    raw = cond.normalizer.to_matrix(x)
    assert torch.allclose(out.wrist_poses[:, :3, :3], raw[:, :3, :3], atol=1e-5)
    moved = out.wrist_poses[:, :3, 3] - raw[:, :3, 3]
    back = -raw[:, :3, 0]  # palm normal = +x of palm_link
    assert torch.allclose(moved, (moved * back).sum(-1, keepdim=True) * back, atol=1e-5)
    assert ((moved * back).sum(-1) >= -1e-6).all()
    unfitted = GraspSampler(sampler.model, fit_to_cloud=False).finish(cond, x)
    assert torch.allclose(unfitted.wrist_poses, raw, atol=1e-6)
    ranked = out.ranked()
    assert (ranked.scores[:-1] >= ranked.scores[1:]).all()


@pytest.mark.parametrize(
    "cloud, message",
    [
        (np.zeros((31, 3)) + np.arange(31)[:, None] * 0.01, "at least 32"),
        (np.where(np.arange(300)[:, None] == 5, np.nan, box_cloud(300)), "NaN"),
        (np.full((500, 3), 0.2), "identical"),
        (np.zeros((100, 2)), r"shape \(N, 3\)"),
    ],
)
def test_bad_clouds_give_clear_errors(sampler, cloud, message):
    with pytest.raises(CloudError, match=message):
        sampler.sample(cloud, None, 4)


def test_bad_transform_gives_clear_error(sampler):
    with pytest.raises(CloudError, match="rotation"):
        sampler.sample(box_cloud(), np.diag([2.0, 1, 1, 1]), 4)


# ---- weights files ---------------------------------------------------------------------
def test_missing_weights_file_is_named(tmp_path):
    path = tmp_path / "nope.pt"
    with pytest.raises(FileNotFoundError, match=str(path)):
        load_grasp_model(path)


def test_corrupt_weights_files_are_named(tmp_path):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"this is not a torch file")
    with pytest.raises(GraspModelWeightsError, match="garbage.pt.*corrupt"):
        load_grasp_model(garbage)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(default_weights_path().read_bytes()[:5000])
    with pytest.raises(GraspModelWeightsError, match="truncated.pt"):
        load_grasp_model(truncated)
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(GraspModelWeightsError, match="other.pt.*format"):
        load_grasp_model(other)
    small = GraspModel(GraspModelConfig(feature_dim=16, denoiser_hidden=16))
    mismatched = save_grasp_model(small, tmp_path / "mismatch.pt")
    blob = torch.load(mismatched, weights_only=True)
    blob["config"]["feature_dim"] = 32
    torch.save(blob, mismatched)
    with pytest.raises(GraspModelWeightsError, match="mismatch.pt.*architecture"):
        load_grasp_model(mismatched)
