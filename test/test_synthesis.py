"""Synthesis of a handful of grasps on two objects, on the local pool and on local Ray."""

import json

import numpy as np
import pytest

from armaware_ros.data.dataset import load_grasps, load_manifest
from armaware_ros.data.synthesis import load_config, synthesize


def _tiny_config():
    config = load_config()
    config["objects"].update(num_random_urdf=1, num_primitives=1, package_objects=[])
    config["per_object"].update(target_successes=1, batch=3, max_candidates=3, max_tries_per_batch=200)
    return config


def _run(tmp_path, name, **kwargs):
    out, work = tmp_path / name, tmp_path / f"{name}_work"
    stats = synthesize(_tiny_config(), out, work, command="test", log=lambda s: None, **kwargs)
    return out, work, stats


def _arrays(out):
    return {split: load_grasps(out, split) for split in ("train", "test")}


def test_local_pool_and_ray_agree(tmp_path):
    pytest.importorskip("ray")
    out_pool, _, stats = _run(tmp_path, "pool", workers=2)
    manifest = load_manifest(out_pool)
    assert len(manifest.objects) == 2
    assert stats["objects_done"] == 2
    grasps = _arrays(out_pool)
    n = len(grasps["train"]) + len(grasps["test"])
    assert 1 <= n <= 6
    for g in grasps.values():
        assert g.wrist_pose.shape[1] == 7 and g.hand_joints.shape[1] == 16 and g.success.dtype == bool
    out_ray, _, _ = _run(tmp_path, "ray", ray_address="local", ray_num_cpus=1)
    ray_grasps = _arrays(out_ray)
    for split in ("train", "test"):
        np.testing.assert_array_equal(grasps[split].wrist_pose, ray_grasps[split].wrist_pose)
        np.testing.assert_array_equal(grasps[split].success, ray_grasps[split].success)


def test_resume_skips_finished_objects(tmp_path):
    out, work, _ = _run(tmp_path, "resume", workers=1)
    lines = []
    synthesize(_tiny_config(), out, work, workers=1, command="test", log=lines.append)
    assert any("2 of 2 objects already done; 0 to go" in line for line in lines)
    raw = json.loads((out / "manifest.json").read_text())
    assert raw["version"] == "grasps_v1" and raw["hand"] == "allegro_right"


def test_package_objects_added_to_the_config_are_appended_on_resume(tmp_path):
    out, work, _ = _run(tmp_path, "append", workers=1)
    before = load_manifest(out).objects
    config = _tiny_config()
    config["objects"]["package_objects"] = ["robosuite:models/assets/objects/meshes/lemon.stl"]
    lines = []
    synthesize(config, out, work, workers=1, command="test", log=lines.append)
    after = load_manifest(out).objects
    assert after[:2] == before and len(after) == 3
    assert after[2].id == "package_robosuite_lemon" and after[2].family == "package"
    assert after[2].split == "test"  # the only package object: its family's one test object
    assert any("2 of 3 objects already done; 1 to go" in line for line in lines)
    assert (load_grasps(out, "test").object_index == 2).sum() >= 1  # the lemon was synthesized


def test_raised_targets_continue_the_same_stream():
    from armaware_ros.data.objects import ObjectEntry, primitive_mesh, rest_pose
    from armaware_ros.data.synthesis import synthesize_object

    spec = "primitive:cylinder:0.03,0.10"
    entry = ObjectEntry("cylinder_t", "cylinder", spec, 1.0, rest_pose(primitive_mesh(spec)).tolist(), "train")
    small = dict(target_successes=100, batch=2, max_candidates=2, max_tries_per_batch=200)
    large = dict(small, max_candidates=4)
    first = synthesize_object(entry.to_json(), 0, 0, "allegro_right", small)
    continued = synthesize_object(entry.to_json(), 0, 0, "allegro_right", large, previous=first)
    direct = synthesize_object(entry.to_json(), 0, 0, "allegro_right", large)
    assert len(direct["success"]) == 4
    for key in ("wrist_pose", "hand_joints", "pregrasp_joints", "success"):
        np.testing.assert_array_equal(continued[key], direct[key])
