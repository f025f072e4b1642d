"""Offscreen PNG of a hand-object grasp (MuJoCo Renderer; headless with MUJOCO_GL=osmesa or egl).

    python -m armaware_ros.sim.render --dataset data/grasps --split train --index 0 --out grasp.png
"""

from __future__ import annotations

import argparse
import os
import sys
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


def main(argv: list[str] | None = None) -> int:
    from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest
    from armaware_ros.data.objects import convex_parts
    from armaware_ros.sim.grasp_check import GraspCheck

    parser = argparse.ArgumentParser(description="Render a grasp of the dataset to a PNG.")
    parser.add_argument("--dataset", default=str(DEFAULT_ROOT))
    parser.add_argument("--split", default="train")
    parser.add_argument("--index", type=int, default=0, help="row in the split's npz")
    parser.add_argument("--out", required=True)
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args(argv)
    manifest = load_manifest(args.dataset)
    grasps = load_grasps(args.dataset, args.split)
    if not 0 <= args.index < len(grasps):
        raise SystemExit(f"--index {args.index} is outside the {len(grasps)} {args.split} grasps")
    entry = manifest.objects[int(grasps.object_index[args.index])]
    check = GraspCheck()
    world = check.make_world(convex_parts(entry), visuals=True)
    render_grasp(world, grasps.wrist_pose[args.index], grasps.hand_joints[args.index], args.out,
                 args.width, args.height)
    print(f"wrote {args.out} ({entry.id}, success={bool(grasps.success[args.index])})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
