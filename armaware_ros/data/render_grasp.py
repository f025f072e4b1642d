"""A PNG of one grasp of the dataset, rendered offscreen (MuJoCo; headless with MUJOCO_GL=osmesa).

    python -m armaware_ros.data.render_grasp --dataset data/grasps --split train --index 0 --out grasp.png
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")

from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest  # noqa: E402
from armaware_ros.data.objects import convex_parts  # noqa: E402
from armaware_ros.sim.grasp_check import GraspCheck  # noqa: E402
from armaware_ros.sim.render import render_grasp  # noqa: E402


def main(argv: list[str] | None = None) -> int:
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
