"""Offscreen PNG of a hand-object grasp (MuJoCo Renderer; headless with MUJOCO_GL=osmesa or egl).
A dataset grasp from the command line: armaware_ros.data.render_grasp."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco  # noqa: E402

from armaware_ros.sim.grasp_world import GraspWorld  # noqa: E402


def write_png(model, data, camera, options, path: str | Path, width: int, height: int) -> Path:
    """Render one offscreen frame of (model, data) from `camera` and save it as a PNG."""
    from PIL import Image

    renderer = mujoco.Renderer(model, height=height, width=width)
    try:
        renderer.update_scene(data, camera=camera, scene_option=options)
        pixels = renderer.render()
    finally:
        renderer.close()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(pixels)).save(path)
    return path


def render_grasp(world: GraspWorld, wrist_pose7, joints, path: str | Path, width: int = 320, height: int = 240,
                 azimuth: float | None = None, elevation: float = -25.0, distance: float = 0.42) -> Path:
    """Write a PNG of the hand at `wrist_pose7` with finger `joints` and the object at rest.
    The camera looks at the object from the side, across the hand's approach (azimuth None),
    so that neither hides the other. The world must have been built with visuals=True to
    show the hand's meshes (otherwise its collision geoms are drawn)."""
    world.reset(wrist_pose7, joints)
    cam = mujoco.MjvCamera()
    parts = np.concatenate(world.object_parts)
    centre = (parts.min(0) + parts.max(0)) / 2
    hand = world.data.mocap_pos[world.hand_mocap]
    if azimuth is None:
        side = hand[:2] - centre[:2]
        azimuth = float(np.degrees(np.arctan2(side[1], side[0]))) + 90.0 if np.linalg.norm(side) > 1e-6 else 135.0
    cam.lookat[:] = 0.7 * centre + 0.3 * hand
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    options = mujoco.MjvOption()
    options.geomgroup[:] = 0
    options.geomgroup[0] = options.geomgroup[1] = 1
    if not any(world.model.geom_group == 1):  # no visual meshes: show the collision geoms
        options.geomgroup[3] = 1
    return write_png(world.model, world.data, cam, options, path, width, height)
