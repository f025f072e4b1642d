"""The grasp execution check: dataset grasps hold, far-away and table-penetrating grasps
fail, and the verdict is deterministic."""

import numpy as np
import pytest

from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest
from armaware_ros.data.objects import convex_parts
from armaware_ros.sim.grasp_check import GraspCheck


@pytest.fixture(scope="module")
def check():
    return GraspCheck()


@pytest.fixture(scope="module")
def dataset_grasp(check):
    manifest = load_manifest(DEFAULT_ROOT)
    grasps = load_grasps(DEFAULT_ROOT, "train")
    i = int(np.flatnonzero(grasps.success)[0])
    entry = manifest.objects[int(grasps.object_index[i])]
    world = check.make_world(convex_parts(entry))
    return world, grasps.wrist_pose[i].astype(np.float64), grasps.hand_joints[i].astype(np.float64)


def test_dataset_grasp_succeeds(check, dataset_grasp):
    world, pose, joints = dataset_grasp
    result = check.check(world, pose, joints)
    assert result.success, result.reason
    assert result.max_translation <= check.config.max_translation
    assert result.max_rotation_deg <= check.config.max_rotation_deg


def test_grasp_shifted_away_fails(check, dataset_grasp):
    world, pose, joints = dataset_grasp
    centre = np.mean(np.concatenate(world.object_parts), axis=0)
    away = pose[:3] - centre
    away /= np.linalg.norm(away)
    shifted = pose.copy()
    shifted[:3] += 0.10 * away
    result = check.check(world, shifted, joints)
    assert not result.success
    assert result.reason.startswith("slipped") or result.reason == "knocked_away"


def test_grasp_penetrating_table_is_rejected(check, dataset_grasp):
    world, pose, joints = dataset_grasp
    sunk = pose.copy()
    sunk[2] = -0.03  # the palm's base 3 cm under the table top
    result = check.check(world, sunk, joints)
    assert not result.success
    assert result.reason == "penetration_table"
    assert result.penetration > check.config.penetration_tolerance


def test_same_verdict_twice(check, dataset_grasp):
    world, pose, joints = dataset_grasp
    first = check.check(world, pose, joints)
    second = check.check(world, pose, joints)
    assert first.success == second.success and first.reason == second.reason
    assert first.max_translation == second.max_translation
    np.testing.assert_array_equal(first.closed_joints, second.closed_joints)
    # a freshly built world gives the same verdict as a reused one
    other = check.make_world(world.object_parts)
    third = check.check(other, pose, joints)
    assert third.reason == first.reason and third.max_translation == pytest.approx(first.max_translation)


def test_bad_input_is_named(check, dataset_grasp):
    world, pose, joints = dataset_grasp
    with pytest.raises(ValueError, match="16 entries"):
        check.check(world, pose, joints[:5])
    with pytest.raises(ValueError, match="7 numbers"):
        check.check(world, pose[:6], joints)


def test_mujoco_warnings_go_to_the_log_and_still_count(capfd, caplog, tmp_path, monkeypatch):
    import logging

    import mujoco

    from armaware_ros.sim.grasp_check import mujoco_warnings_logged

    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body>"
                                           "</worldbody></mujoco>")
    data = mujoco.MjData(model)
    data.qvel[:] = 1e20  # diverges at the first step
    monkeypatch.chdir(tmp_path)  # where MuJoCo's own handler would write MUJOCO_LOG.TXT
    with caplog.at_level(logging.DEBUG, logger="armaware_ros.sim.grasp_check"), mujoco_warnings_logged():
        mujoco.mj_step(model, data)
    assert "WARNING" not in "".join(capfd.readouterr())
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert any("QVEL" in r.getMessage() for r in caplog.records)
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number == 1  # what GraspWorld.unstable reads
    assert mujoco.get_mju_user_warning() is None  # MuJoCo's own printing restored
