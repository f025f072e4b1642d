"""The simulated depth camera sees only the visible side of an object."""

import numpy as np
import trimesh

from armaware_ros.sim.depth_camera import DepthCamera


def _box(extents=(0.06, 0.08, 0.10)):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation([0, 0, extents[2] / 2])
    return box


def test_only_visible_faces_are_seen():
    half = np.array([0.03, 0.04, 0.05])
    box = _box()
    camera = DepthCamera(noise=False)
    eye = np.array([0.45, 0.25, 0.35])
    points = camera.capture(box, eye, np.array([0.0, 0.0, 0.05]))
    assert len(points) > 1000
    local = points - np.array([0, 0, 0.05])
    # every point lies on the box surface ...
    gap = np.abs(np.abs(local) - half)
    assert (gap.min(axis=1) < 1e-4).all()
    # ... on a face that faces the camera (each point is assigned to its nearest face)
    axis = gap.argmin(axis=1)
    sign = np.sign(local[np.arange(len(local)), axis])
    normals = np.zeros_like(local)
    normals[np.arange(len(local)), axis] = sign
    assert np.all(np.einsum("ij,ij->i", eye - points, normals) > 0)
    # the far faces (-x, -y) and the bottom are never seen
    assert not ((axis == 0) & (sign < 0)).any()
    assert not ((axis == 1) & (sign < 0)).any()
    assert not ((axis == 2) & (sign < 0)).any()
    assert {(0, 1), (1, 1), (2, 1)} <= set(zip(axis.tolist(), sign.astype(int).tolist(), strict=True))


def test_random_views_are_fixed_size_cropped_and_seeded():
    box = _box()
    camera = DepthCamera()
    a = camera.random_views(box, np.random.default_rng(3), views=3, points=512)
    b = camera.random_views(box, np.random.default_rng(3), views=3, points=512)
    assert a.shape == (3, 512, 3) and a.dtype == np.float32
    np.testing.assert_array_equal(a, b)
    assert (a[..., 2] > camera.options.crop_height).all()
    # noise stays small: within 1 cm of the box
    assert (np.abs(a[..., :2]) < np.array([0.03, 0.04]) + 0.01).all()
