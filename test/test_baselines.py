"""RS, PD and PSR on the same backbone: documented fields, reproducibility, behaviour."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from armaware_ros.evaluation.synthetic_model import box_cloud, synthetic_grasp_model
from armaware_ros.guidance import METHODS, ArmAwareSampler, SampleResult, canonical_method, sample

torch.set_num_threads(1)

FIELDS_2D = {"wrist_poses": (4, 4), "hand_joints": (16,), "arm_joints": (6,), "pose_vectors": (9,)}
FIELDS_1D = ["ik_branch", "scores", "f", "f_reach", "f_colli", "f_joint", "min_clearance", "reach_error_m",
             "reach_error_rad", "within_limits", "reach_feasible", "collision_free", "feasible"]


@pytest.fixture(scope="module")
def sampler():
    return ArmAwareSampler(synthetic_grasp_model(), "ur5", "s2_corner")


@pytest.fixture(scope="module")
def results(sampler):
    cloud = box_cloud((0.62, 0.12, 0.25))
    return {m: sampler.sample(cloud, num_candidates=24, seed=3, method=m, record_history=True) for m in METHODS}


@pytest.mark.parametrize("method", METHODS)
def test_every_method_returns_the_documented_fields(results, method):
    r = results[method]
    assert isinstance(r, SampleResult) and r.method == method and len(r) == 24
    for name, tail in FIELDS_2D.items():
        assert getattr(r, name).shape == (24, *tail), name
    for name in FIELDS_1D:
        assert getattr(r, name).shape == (24,), name
    assert np.isfinite(r.wrist_poses).all() and np.isfinite(r.arm_joints).all()
    R = r.wrist_poses[:, :3, :3]
    np.testing.assert_allclose(R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-5)
    np.testing.assert_array_equal(r.feasible, r.reach_feasible & r.collision_free)
    np.testing.assert_array_equal(r.collision_free, r.min_clearance > 0)
    assert r.history["f_colli"].ndim == 2 and r.history["f_colli"].shape[1] == 24
    assert r.timings["constraints"] > 0 and r.arm_joint_names and len(r.hand_joint_names) == 16
    # the eager evaluation's parts, consecutive inside the "constraints" total; RS and PD judge
    # their samples without a gradient of g
    names = ("ik", "fk", "clearance") + (("gradient",) if method in ("guided", "psr") else ())
    parts = [r.timings[f"constraints.{p}"] for p in names]
    assert min(parts) > 0 and sum(parts) <= r.timings["constraints"]
    assert ("constraints.gradient" in r.timings) == (method in ("guided", "psr"))


def test_projected_denoising_ends_on_the_arm(results):
    pd = results["pd"]
    assert pd.reach_feasible.mean() >= 0.9  # the final pose is FK(q) of a joint configuration


def test_refinement_starts_from_the_unguided_samples(results):
    assert not np.allclose(results["psr"].pose_vectors, results["rs"].pose_vectors)
    assert results["psr"].f_colli.mean() < results["rs"].f_colli.mean()


def test_baselines_are_reproducible(sampler):
    cloud = box_cloud((0.62, 0.12, 0.25))
    for m in ("pd", "psr"):
        a = sampler.sample(cloud, num_candidates=8, seed=4, method=m)
        b = sampler.sample(cloud, num_candidates=8, seed=4, method=m)
        np.testing.assert_array_equal(a.wrist_poses, b.wrist_poses)


def test_method_aliases_and_one_call_entry_point():
    assert canonical_method("rejection") == "rs" and canonical_method("projected") == "pd"
    assert canonical_method("refine") == "psr"
    r = sample("rejection", synthetic_grasp_model(), box_cloud((0.62, 0.12, 0.25)), "ur5", "s2_corner",
               num_candidates=4, seed=0)
    assert r.method == "rs" and len(r) == 4


def test_pd_options_change_the_result(sampler):
    cloud = box_cloud((0.62, 0.12, 0.25))
    a = sampler.sample(cloud, num_candidates=8, seed=1, method="pd")
    b = sampler.sample(cloud, num_candidates=8, seed=1, method="pd", options={"pd_joint_samples": 2})
    c = sampler.sample(cloud, num_candidates=8, seed=1, method="psr", options={"psr_iterations": 3})
    d = sampler.sample(cloud, num_candidates=8, seed=1, method="psr")
    assert not np.allclose(a.pose_vectors, b.pose_vectors)
    assert not np.allclose(c.pose_vectors, d.pose_vectors)
