"""The paper's case-study figure: the same start noise denoised with and without guidance.

    python -m armaware_ros.evaluation.case_study --arm ur5 [--synthetic-model]

For S1 (collision), B (reachability) and R (joint proximity): one test object placed in
the scene, the same initial noise for `guided` and `rs`, the constraint losses at q* of
x0_hat over the denoising steps (docs/images/case_study_<arm>_<scene>_losses.png and
docs/results/case_study_<arm>.json with the per-step means), and for S1 MuJoCo offscreen
renders of one start noise denoised with and without guidance (the guided run's feasible
candidate closest to the object, and the same candidate of RS)
(docs/images/case_study_<arm>_s1_<method>.png).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "osmesa")

from armaware_ros.evaluation import benchmark  # noqa: E402
from armaware_ros.evaluation.plots import plot_loss_curves  # noqa: E402

SCENES = ("s1", "b", "r")


def render_robot(arm, scene, q_arm, q_hand, object_parts, object_pose, path: Path, width=480, height=360) -> Path:
    """PNG of the robot in q_arm / q_hand among the scene's obstacles and the object."""
    import mujoco
    from PIL import Image

    from armaware_ros.sim.robot_world import RobotWorld

    world = RobotWorld(arm, scene, object_parts=object_parts, object_pose=object_pose)
    world.model.vis.global_.offwidth = max(world.model.vis.global_.offwidth, width)
    world.model.vis.global_.offheight = max(world.model.vis.global_.offheight, height)
    m = world.model
    m.vis.headlight.ambient[:] = 0.45
    m.vis.headlight.diffuse[:] = 0.6
    for g in range(m.ngeom):  # see-through obstacles, orange object, light robot
        name = m.geom(g).name
        if name.startswith("obstacle/"):
            m.geom_rgba[g] = [0.35, 0.65, 0.4, 0.35]
        elif name.startswith("object_part"):
            m.geom_rgba[g] = [0.95, 0.5, 0.1, 1.0]
        else:
            m.geom_rgba[g] = [0.75, 0.75, 0.8, 1.0]
    world.set_configuration(q_arm, q_hand)
    if world.object_qpos is not None:
        world.data.qpos[world.object_qpos:world.object_qpos + 3] = object_pose[:3, 3]
        mujoco.mj_kinematics(world.model, world.data)
    renderer = mujoco.Renderer(world.model, height=height, width=width)
    try:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = [0.35, 0.0, 0.25]
        cam.distance, cam.azimuth, cam.elevation = 1.8, 120.0, -30.0
        opt = mujoco.MjvOption()
        opt.geomgroup[:] = 1
        renderer.update_scene(world.data, camera=cam, scene_option=opt)
        Image.fromarray(renderer.render()).save(path)
    finally:
        renderer.close()
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="armaware-case-study", description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--object", type=int, default=0, help="index into the test split")
    p.add_argument("--candidates", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--weights", default=None)
    p.add_argument("--synthetic-model", action="store_true")
    p.add_argument("--no-render", action="store_true")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sampler option override for the guided run (repeatable)")
    p.add_argument("--tag", default="", help="suffix of the output files, e.g. 'strong'")
    args = p.parse_args(argv)
    argv_list = sys.argv[1:] if argv is None else argv
    import torch

    from armaware_ros.data.dataset import load_manifest
    from armaware_ros.data.objects import convex_parts
    from armaware_ros.evaluation.bench_scene import load_bench_scene
    from armaware_ros.guidance import ArmAwareSampler
    from armaware_ros.kinematics.arm import load_arm

    torch.set_num_threads(1)
    if args.synthetic_model:
        from armaware_ros.evaluation.synthetic_model import synthetic_grasp_model

        model, model_name = synthetic_grasp_model(), "synthetic"
    else:
        from armaware_ros.model.weights import default_weights_path, load_grasp_model

        path = Path(args.weights) if args.weights else default_weights_path()
        model, model_name = load_grasp_model(path), str(path)
    arm = load_arm(args.arm)
    overrides = {}
    for item in args.set:
        if "=" not in item:
            raise SystemExit(f"--set {item!r}: expected KEY=VALUE")
        k, v = item.split("=", 1)
        overrides[k.strip()] = benchmark._parse_value(v.strip())
    suffix = f"_{args.tag}" if args.tag else ""
    entry = load_manifest().split("test")[args.object]
    summary = {"command": "python -m armaware_ros.evaluation.case_study " + " ".join(map(shlex.quote, argv_list)),
               "arm": args.arm, "object": entry.id, "model": model_name, "scenes": {}}
    for scene_key in SCENES:
        bench = load_bench_scene(scene_key)
        placement, cloud, _ = benchmark.object_request(bench, entry, args.object, args.seed)
        q_cur = bench.reference_configuration(arm.name)
        sampler = ArmAwareSampler(model, arm, bench.scene)
        runs = {m: sampler.sample(cloud, q_cur=q_cur, num_candidates=args.candidates, seed=args.seed, method=m,
                                  options=(overrides or None) if m == "guided" else None, record_history=True)
                for m in ("guided", "rs")}
        short = bench.name.split("_")[0]
        plot_loss_curves({m: r.history for m, r in runs.items()},
                         benchmark.IMAGES_DIR / f"case_study_{args.arm}{suffix}_{short}_losses.png",
                         f"{args.arm} in {bench.name}, {entry.id}, {args.candidates} candidates, same start noise")
        summary["scenes"][bench.name] = {
            m: {"feasible_pct": 100.0 * float(r.feasible.mean()),
                **{k: r.history[k].mean(axis=1).tolist() for k in ("f_reach", "f_colli", "f_joint", "clearance")}}
            for m, r in runs.items()}
        if scene_key == "s1" and not args.no_render:
            # One start noise, denoised both ways: the guided candidate whose palm ends closest to
            # the object among its feasible ones, and the same candidate index without guidance.
            g = runs["guided"]
            gap = np.linalg.norm(g.wrist_poses[:, :3, 3] - cloud.mean(axis=0), axis=1) + 10.0 * ~g.feasible
            i = int(np.argmin(gap))
            summary["rendered_candidate"] = i
            for m, r in runs.items():
                render_robot(arm, bench.scene, r.arm_joints[i], r.hand_joints[i], convex_parts(entry), placement,
                             benchmark.IMAGES_DIR / f"case_study_{args.arm}{suffix}_s1_{m}.png")
    summary["guided_overrides"] = overrides
    out = benchmark.RESULTS_DIR / f"case_study_{args.arm}{suffix}.json"
    out.write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps({s: {m: v["feasible_pct"] for m, v in d.items()} for s, d in summary["scenes"].items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
