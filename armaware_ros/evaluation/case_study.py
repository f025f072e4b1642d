"""The paper's case-study figure: the same start noise denoised with and without guidance.

    python -m armaware_ros.evaluation.case_study --arm ur5 [--synthetic-model]

For S1 (collision), B (reachability) and R (joint proximity): one test object placed in
the scene, the same initial noise for `guided` and `rs`, and the constraint losses at q* of
x0_hat over the denoising steps, then of the finished sample ("end"); for collision the
penetration max(0, -clearance), which is zero when clear. The paper draws one
start noise per scene; which one is ours is fixed by a rule that does not look at the
curves: the first start noise (by index) that RS leaves infeasible and the guidance makes
feasible ("resolved"), and the first that both leave infeasible ("unresolved"), with the
counts of each beside them. Outputs: docs/images/case_study_<arm>_<scene>_losses.png (mean
over the candidates, and the two cases), docs/results/case_study_<arm>.json, and for S1
MuJoCo offscreen renders of the resolved case denoised with and without guidance
(docs/images/case_study_<arm>_s1_<method>.png).

The losses are those of the denoising: the samples are judged as they leave it, without
the cloud fit that the benchmark applies to every method afterwards (`--fit` judges and
renders the fitted grasps instead, and the curves' last point is the fitted grasp).
`--start-noise-choices K` gives both methods the start noise choice of guidance/start_noise.py
(the guided sampler's default, 8): the same chosen start noises for both, so that the figure shows
the guidance as the sampler runs it by default.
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


def render_case(arm, scene, q_arm, q_hand, object_parts, object_pose, path: Path) -> Path:
    """PNG of the robot in q_arm / q_hand among the scene's see-through obstacles, with the object."""
    from armaware_ros.sim.render_robot import render_robot
    from armaware_ros.sim.robot_world import RobotWorld

    world = RobotWorld(arm, scene, object_parts=object_parts, object_pose=object_pose)
    if world.object_qpos is not None:
        world.data.qpos[world.object_qpos:world.object_qpos + 3] = object_pose[:3, 3]
    return render_robot(world, q_arm, q_hand, path, lookat=(0.35, 0.0, 0.25), azimuth=120.0, distance=1.8)


FINAL_VALUES = {"f_reach": "f_reach", "f_colli": "f_colli", "f_joint": "f_joint", "clearance": "min_clearance"}


# What the figure draws for the collision constraint: the penetration max(0, -clearance), which is
# zero exactly when the spheres are clear. f_colli, its softplus surrogate, is log(2) / kappa at
# contact and 1/kappa log(1 + e^-kappa d) beyond: 5 mm of clearance still leave 0.005 (kappa 100).
PLOTTED = ("penetration", "f_reach", "f_joint")


def loss_curves(result) -> dict[str, np.ndarray]:
    """(T_N + 1, B) per loss: the history of the denoising steps, then the finished sample's
    value; and the penetration (m) from the clearance."""
    curves = {k: np.vstack([result.history[k], getattr(result, final)[None]]) for k, final in FINAL_VALUES.items()}
    curves["penetration"] = np.maximum(0.0, -curves["clearance"])
    return curves


def representative_cases(guided_feasible: np.ndarray, rs_feasible: np.ndarray) -> dict:
    """The start noises to draw, by a rule fixed before the curves are seen: the first index
    that RS leaves infeasible and the guidance makes feasible (`resolved`), the first that
    both leave infeasible (`unresolved`); None where there is none. With the counts."""
    rs_bad = ~np.asarray(rs_feasible, dtype=bool)
    guided_ok = np.asarray(guided_feasible, dtype=bool)
    resolved = np.flatnonzero(rs_bad & guided_ok)
    unresolved = np.flatnonzero(rs_bad & ~guided_ok)
    return {"candidates": int(rs_bad.size), "rs_infeasible": int(rs_bad.sum()),
            "resolved_by_guidance": int(resolved.size), "broken_by_guidance": int((~rs_bad & ~guided_ok).sum()),
            "resolved": int(resolved[0]) if resolved.size else None,
            "unresolved": int(unresolved[0]) if unresolved.size else None}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="armaware-case-study", description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--object", type=int, default=0, help="index into the test split")
    p.add_argument("--candidates", type=int, default=64)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--weights", default=None)
    p.add_argument("--synthetic-model", action="store_true")
    p.add_argument("--no-render", action="store_true")
    p.add_argument("--fit", action="store_true", help="judge and render the grasps after the cloud fit")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="sampler option override for the guided run (repeatable)")
    p.add_argument("--start-noise-choices", type=int, default=1, metavar="K",
                   help="both methods start from the same start noise chosen from K draws per candidate "
                        "(start_noise_choices and baseline_start_noise_choices; 1: the drawn one, no choice)")
    p.add_argument("--tag", default="", help="suffix of the output files, e.g. 'strong'")
    p.add_argument("--results", default=str(benchmark.RESULTS_DIR), help="folder of the JSON")
    p.add_argument("--images", default=str(benchmark.IMAGES_DIR), help="folder of the PNGs")
    args = p.parse_args(argv)
    argv_list = sys.argv[1:] if argv is None else argv
    if args.candidates < 1:
        raise SystemExit(f"--candidates must be positive, got {args.candidates}")
    if args.start_noise_choices < 1:
        raise SystemExit(f"--start-noise-choices must be positive, got {args.start_noise_choices}")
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
        from armaware_ros.model.weights import default_weights_path, load_grasp_model, weights_label

        path = Path(args.weights) if args.weights else default_weights_path()
        model, model_name = load_grasp_model(path), weights_label(path)
    arm = load_arm(args.arm)
    overrides = {}
    for item in args.set:
        if "=" not in item:
            raise SystemExit(f"--set {item!r}: expected KEY=VALUE")
        k, v = item.split("=", 1)
        overrides[k.strip()] = benchmark._parse_value(v.strip())
    results_dir, images_dir = Path(args.results), Path(args.images)
    results_dir.mkdir(parents=True, exist_ok=True)
    suffix = f"_{args.tag}" if args.tag else ""
    test_split = load_manifest().split("test")
    if not 0 <= args.object < len(test_split):
        raise SystemExit(f"--object {args.object}: the test split has {len(test_split)} objects")
    entry = test_split[args.object]
    summary = {"command": "python -m armaware_ros.evaluation.case_study " + " ".join(map(shlex.quote, argv_list)),
               "arm": args.arm, "object": entry.id, "model": model_name, "candidates": args.candidates,
               "cloud_fit": args.fit, "start_noise_choices": args.start_noise_choices, "scenes": {}}
    fit = {"fit_to_cloud": args.fit}
    # The same start noise denoised with and without guidance. The choice denoises its draws without
    # guidance and scores them by the same g whatever the method, so with the same K for both methods
    # RS and the guided sampler start from the same chosen noises.
    k = args.start_noise_choices
    same_noise = {"start_noise_choices": k, "baseline_start_noise_choices": k}
    for scene_key in SCENES:
        bench = load_bench_scene(scene_key, args.arm)
        placement, cloud, _ = benchmark.object_request(bench, entry, args.object, args.seed)
        q_cur = bench.reference_configuration(arm.name)
        sampler = ArmAwareSampler(model, arm, bench.scene)
        common = {**fit, **same_noise}
        runs = {m: sampler.sample(cloud, q_cur=q_cur, num_candidates=args.candidates, seed=args.seed, method=m,
                                  options={**common, **overrides} if m == "guided" else common,
                                  record_history=True)
                for m in ("guided", "rs")}
        curves = {m: loss_curves(r) for m, r in runs.items()}
        cases = representative_cases(runs["guided"].feasible, runs["rs"].feasible)
        short = bench.name.split("_")[0]
        plot_loss_curves(curves, images_dir / f"case_study_{args.arm}{suffix}_{short}_losses.png",
                         f"{args.arm} in {bench.name}, {entry.id}, {args.candidates} candidates, same start noise"
                         + (f" (chosen from {k} draws)" if k > 1 else ""),
                         cases={k: cases[k] for k in ("resolved", "unresolved")}, last_is_final=True, keys=PLOTTED)
        cases["curves"] = {case: {m: {k: c[k][:, cases[case]].tolist() for k in c} for m, c in curves.items()}
                           for case in ("resolved", "unresolved") if cases[case] is not None}
        summary["scenes"][bench.name] = {
            **{m: {"feasible_pct": 100.0 * float(r.feasible.mean()), **{k: c.mean(axis=1).tolist() for k, c in
                                                                       curves[m].items()}}
               for m, r in runs.items()},
            "cases": cases}
        if scene_key == "s1" and not args.no_render and cases["resolved"] is not None:
            i = cases["resolved"]
            summary["rendered_candidate"] = i
            for m, r in runs.items():
                render_case(arm, bench.scene, r.arm_joints[i], r.hand_joints[i], convex_parts(entry), placement,
                             images_dir / f"case_study_{args.arm}{suffix}_s1_{m}.png")
    summary["guided_overrides"] = overrides
    out = results_dir / f"case_study_{args.arm}{suffix}.json"
    out.write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps({s: {"feasible %": {m: d[m]["feasible_pct"] for m in ("guided", "rs")},
                          "resolved": f"{d['cases']['resolved_by_guidance']} of {d['cases']['rs_infeasible']}"}
                      for s, d in summary["scenes"].items()}))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
