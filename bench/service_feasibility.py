"""What grasp_server's pipeline returns for the benchmark's objects: feasible candidates, and how
many of the top-ranked grasps are feasible and succeed in the execution check (docs/results.md).

    python bench/service_feasibility.py --arm ur5 --scenes s1,b,r --objects 20
    python bench/service_feasibility.py --scenes s1 --collision-check spheres --no-fit-rule --out x.json

The benchmark's objects, placements, clouds and seeds (seed 0), one request per object through
armaware_ros.pipeline.GraspPipeline with grasp_server's settings (fit_keeps_feasibility on, the mesh
collision verdict) unless told otherwise; joint proximity to the scene's reference configuration
where it has one (R; --no-proximity turns it off). Per scene: feasible candidates of all requests, the
top --top grasps of each request that are feasible (the pipeline's verdict) and succeed in the
execution check (armaware_ros.sim.grasp_check), and the objects with at least one such grasp; where
the scene has a reference configuration, also the mean joint distance 1/2 |q* - q_ref|^2 (rad^2) of
the requests' first feasible grasp and of their top feasible grasps. One JSON line per scene; --out
also writes them with the command.
"""

from __future__ import annotations

import argparse
import sys

import per_scene  # bench/per_scene.py, beside this script


def scene_figures(args, scene: str) -> dict:
    import numpy as np

    from armaware_ros.evaluation.bench_scene import load_bench_scene
    from armaware_ros.evaluation.benchmark import object_requests
    from armaware_ros.evaluation.judges import GraspJudge
    from armaware_ros.grasp_request import GraspRequest
    from armaware_ros.guidance.options import load_sampler_options
    from armaware_ros.kinematics.arm import load_arm
    from armaware_ros.model.weights import load_grasp_model
    from armaware_ros.pipeline import GraspPipeline

    arm, bench = load_arm(args.arm), load_bench_scene(scene, args.arm)
    options = load_sampler_options(arm=arm.name).replace(**dict(args.option))
    pipe = GraspPipeline(load_grasp_model(args.model), arm, bench.scene, options)
    judge = GraspJudge()
    q_ref = bench.reference_configuration(arm.name)
    proximity = q_ref is not None and args.proximity
    feasible = top_feasible = top_success = objects_served = 0
    first_distance, top_distance = [], []
    for req in object_requests(bench, args.dataset, args.objects):
        request = GraspRequest(points_base=req.cloud, num_grasps=args.top, num_candidates=args.candidates,
                               seed=req.seed, use_joint_proximity=proximity, q_reference=q_ref)
        ranked = pipe.generate(request, fit_keeps_feasibility=args.fit_rule, collision_check=args.collision_check)
        feasible += ranked.num_feasible
        ok = np.asarray(ranked.feasible, dtype=bool)
        success = np.zeros_like(ok)
        if ok.any():
            success[ok] = judge.success(req.entry, req.placement, ranked.wrist_poses[ok], ranked.hand_joints[ok])[0]
        top_feasible += int(ok.sum())
        if q_ref is not None and ok.any():  # ranked feasible first, so row 0 is the first feasible grasp
            first_distance.append(float(ranked.joint_distance[0]))
            top_distance.extend(ranked.joint_distance[ok].tolist())
        top_success += int(success.sum())
        objects_served += int(success.any())
        print(f"[{scene} {req.index + 1}/{args.objects}] feasible {ranked.num_feasible}/{args.candidates}, "
              f"top {args.top}: {int(ok.sum())} feasible, {int(success.sum())} succeed", file=sys.stderr, flush=True)
    distances = {}
    if q_ref is not None:
        distances = {"first_feasible_joint_distance_mean": float(np.mean(first_distance)) if first_distance else None,
                     "top_feasible_joint_distance_mean": float(np.mean(top_distance)) if top_distance else None}
    return {"arm": args.arm, "scene": bench.name, "objects": args.objects, "candidates": args.candidates,
            "top": args.top, "joint_proximity": proximity, **distances,
            "fit_keeps_feasibility": args.fit_rule, "collision_check": args.collision_check,
            "sampler_options": dict(args.option),
            "feasible_candidates": feasible, "top_feasible": top_feasible, "top_feasible_and_succeed": top_success,
            "objects_with_a_successful_top_grasp": objects_served}


def _option(text: str) -> tuple[str, object]:
    import yaml

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got '{text}'")
    return key.strip(), yaml.safe_load(value)


def main() -> None:
    p = per_scene.parser(__doc__, "s1,b,r")
    p.add_argument("--candidates", type=int, default=40, help="candidates per request (grasp_server's default)")
    p.add_argument("--top", type=int, default=5, help="ranked grasps per request that are judged")
    p.add_argument("--collision-check", default="meshes", choices=("meshes", "spheres"))
    p.add_argument("--no-fit-rule", dest="fit_rule", action="store_false",
                   help="fit_keeps_feasibility off (grasp_server turns it on)")
    p.add_argument("--no-proximity", dest="proximity", action="store_false",
                   help="no joint proximity in the scenes with a reference configuration (R); the distances "
                        "are still reported")
    p.add_argument("--option", type=_option, action="append", default=[], metavar="KEY=VALUE",
                   help="a sampler option over config/sampler.yaml (repeatable), e.g. guidance_after_fit=0")
    per_scene.run(p.parse_args(), "service_feasibility.py", scene_figures)


if __name__ == "__main__":
    main()
