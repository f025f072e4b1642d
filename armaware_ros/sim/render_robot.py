"""Offscreen PNG of the whole robot (arm in q, hand joints) in its scene, with the object."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco  # noqa: E402

from armaware_ros.sim.render import write_png  # noqa: E402
from armaware_ros.sim.robot_world import RobotWorld  # noqa: E402


def render_robot(world: RobotWorld, q_arm, q_hand, path: str | Path, lookat=None, width: int = 480,
                 height: int = 360, azimuth: float = 150.0, elevation: float = -30.0, distance: float = 1.3) -> Path:
    """Write a PNG of the robot placed (kinematically) at q_arm / q_hand; obstacles are drawn
    see-through. `lookat` defaults to the midpoint of the base and the wrist."""
    world.set_configuration(q_arm, q_hand)
    mujoco.mj_forward(world.model, world.data)
    if lookat is None:
        lookat = 0.5 * world.wrist_pose()[:3, 3]
    cam = mujoco.MjvCamera()
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    options = mujoco.MjvOption()
    options.geomgroup[3] = 1  # the hand's collision geoms (it has no visual meshes in this world)
    light = world.model.vis.headlight
    light.ambient[:], light.diffuse[:] = 0.45, 0.6
    return write_png(world.model, world.data, cam, options, path, width, height)
