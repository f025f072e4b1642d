"""How many grasps the benchmark calls feasible have the robot colliding with itself (docs/results.md).

    python bench/self_collision.py --arm ur5 --scenes s1,s2,s3,b,r --objects 20
    python bench/self_collision.py --arm panda --scenes s1,s4 --objects 20 --out docs/results/diagnostics/x.json

The benchmark's objects, placements, clouds and seeds (seed 0), sampler defaults, 10 grasps per
object, guided and RS. Feasible as the benchmark judges it: MuJoCo's robot meshes clear of the
obstacles and the reach check. Self-collision as grasp_server judges it
(armaware_ros.sim.robot_collision: robot-robot contacts deeper than 2 mm on the robot's own
meshes, finger on finger not counted). Prints one JSON line per scene: the counts, the IK
branches of the feasible grasps that self-collide and the body pairs in contact; --out also
writes them to a JSON file with the command.
"""

from __future__ import annotations

from collections import Counter

import per_scene  # bench/per_scene.py, beside this script


def scene_counts(args, scene: str) -> dict:
    arm, objects, dataset, model = args.arm, args.objects, args.dataset, args.model
    from armaware_ros.evaluation.benchmark import bench_cell, object_requests

    cell = bench_cell(arm, scene, model)
    check = cell.collision.check  # the benchmark's MuJoCo world: its self verdict is grasp_server's
    out = {"arm": arm, "scene": cell.bench.name, "objects": objects}
    for method in ("guided", "rs"):
        counts, branches, pairs = Counter(), Counter(), Counter()
        for req in object_requests(cell.bench, dataset, objects):
            res = cell.sampler.sample(req.cloud, q_cur=cell.q_cur, num_candidates=10, seed=req.seed, method=method)
            feasible = cell.collision.collision_free(res.arm_joints, res.hand_joints) & res.reach_feasible
            for q, h, ok, branch in zip(res.arm_joints, res.hand_joints, feasible, res.ik_branch, strict=True):
                touching = check.self_pairs(q, h)
                counts["grasps"] += 1
                counts["self_colliding"] += int(bool(touching))
                counts["feasible"] += int(ok)
                if ok and touching:
                    counts["feasible_but_self_colliding"] += 1
                    branches[int(branch)] += 1
                    pairs.update(" / ".join(p) for p in touching)
        out[method] = {**counts, "branches": dict(sorted(branches.items())), "pairs": dict(pairs.most_common(6))}
    return out


def main() -> None:
    per_scene.run(per_scene.parser(__doc__, "s1,s2,s3,b,r").parse_args(), "self_collision.py", scene_counts)


if __name__ == "__main__":
    main()
