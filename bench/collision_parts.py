"""Where the grasps the benchmark calls colliding touch the scene: which robot part against which
obstacle (docs/results.md, "Where the guided grasps still collide").

    python bench/collision_parts.py --arm ur5 --scenes s1,s2 --objects 40
    python bench/collision_parts.py --arm ur5 --scenes s1,s2,s3,b,r --objects 40 --out docs/results/diagnostics/x.json

The benchmark's objects, placements, clouds and seeds (seed 0), sampler defaults, 10 grasps per
object, guided and RS. Colliding as the benchmark's CFR judges it (MuJoCo: the robot's own
meshes penetrating an obstacle, armaware_ros.evaluation.judges.CollisionJudge's check;
`RobotCollisionCheck.inspect` gives the verdict and names the bodies in one pass). For each
colliding grasp: whether the hand, the arm or both penetrate, which part / obstacle pair
penetrates deepest, and every pair in contact with its depth; beside them, how many of those
grasps the sphere model called clear and how many grasps missed the reach check. Prints one
JSON line per scene; --out also writes them to a JSON file with the command.
"""

from __future__ import annotations

from collections import Counter, defaultdict

import numpy as np
import per_scene  # bench/per_scene.py, beside this script


def method_row(cell, requests, method: str) -> dict:
    counts, kinds, deepest = Counter(), Counter(), Counter()
    touching: dict[str, list[float]] = defaultdict(list)
    for req in requests:
        res = cell.sampler.sample(req.cloud, q_cur=cell.q_cur, num_candidates=10, seed=req.seed, method=method)
        check = cell.collision.check
        hits, _, penetrations = check.inspect(res.arm_joints, res.hand_joints)  # the CFR verdict's one pass
        counts["grasps"] += len(hits)
        counts["unreachable"] += int((~res.reach_feasible).sum())
        idx = np.nonzero(hits)[0]
        counts["colliding"] += len(idx)
        counts["colliding_but_spheres_clear"] += int(res.collision_free[idx].sum())
        for where in (penetrations[i] for i in idx):
            depth: dict[tuple[str, str], float] = {}
            for (body, obstacle), d in where.items():
                key = (check.part(body), obstacle)
                depth[key] = max(depth.get(key, 0.0), d)
            hand = any(part == "hand" for part, _ in depth)
            arm = any(part != "hand" for part, _ in depth)
            kinds["hand and arm" if hand and arm else "hand only" if hand else "arm only"] += 1
            deepest[" / ".join(max(depth, key=depth.get))] += 1
            for key, d in depth.items():
                touching[" / ".join(key)].append(d)
    pairs = sorted(touching.items(), key=lambda kv: -len(kv[1]))
    return {**counts, "kinds": dict(kinds.most_common()), "deepest": dict(deepest.most_common()),
            "touching": {k: {"grasps": len(v), "median_depth_mm": round(1000 * float(np.median(v)), 1)}
                         for k, v in pairs}}


def scene_row(args, scene: str) -> dict:
    from armaware_ros.evaluation.benchmark import bench_cell, object_requests

    cell = bench_cell(args.arm, scene, args.model)
    requests = list(object_requests(cell.bench, args.dataset, args.objects))
    out = {"arm": args.arm, "scene": cell.bench.name, "objects": args.objects}
    for method in ("guided", "rs"):
        out[method] = method_row(cell, requests, method)
    return out


def main() -> None:
    per_scene.run(per_scene.parser(__doc__, "s1,s2").parse_args(), "collision_parts.py", scene_row)


if __name__ == "__main__":
    main()
