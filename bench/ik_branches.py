"""Which IK branch q* comes from, for the guided sampler's grasps (docs/results.md, IK count).

    python bench/ik_branches.py --arm ur5 --scene s1 --objects 40
    python bench/ik_branches.py --scene s1 --objects 40 --branches 2,3
    python bench/ik_branches.py --scene s1 --objects 40 --first-by-q1 2

The benchmark's objects, placements, clouds and seeds (armaware_ros.evaluation.benchmark,
seed 0), sampler defaults, 10 grasps per object. Prints, per branch index, how many grasps
took q* from it, how many of those the sphere / IK model calls feasible and how many are
feasible by MuJoCo's meshes and the reach check. UR5 branch k = 4 * shoulder + 2 * wrist + elbow
(armaware_ros.kinematics.ik_ur): `num_ik_solutions: N` keeps branches 0 .. N-1. --branches
restricts the IK set to the listed branches (in that order) for sampling and judging alike,
to see which pair of UR5 solutions the guidance can live with; FR (MuJoCo and reach) is printed.
--first-by-q1 N keeps, per pose, the N solutions of smallest base angle q1 instead: a solver
whose order varies from pose to pose (the paper's explanation of its IK-count collapse); the
counts are then by position in that order, not by branch.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="ur5")
    p.add_argument("--scene", default="s1")
    p.add_argument("--objects", type=int, default=40)
    p.add_argument("--dataset", default="data/benchmark_objects")
    p.add_argument("--model", default="models/grasp_model.pt")
    p.add_argument("--branches", default=None, help="comma-separated branch indices to keep (default: all)")
    p.add_argument("--first-by-q1", type=int, default=None, metavar="N",
                   help="keep the N solutions of smallest q1 per pose (an order that varies with the pose)")
    args = p.parse_args()

    import torch

    from armaware_ros.evaluation.benchmark import bench_cell, object_requests

    cell = bench_cell(args.arm, args.scene, args.model)
    bench, sampler = cell.bench, cell.sampler
    keep = None if args.branches is None else [int(b) for b in args.branches.split(",")]
    if keep is not None:
        index = torch.tensor(keep, dtype=torch.long)
        _select_ik(sampler.arm, lambda q: index.expand(q.shape[0], -1))
    if args.first_by_q1 is not None:
        n = args.first_by_q1
        _select_ik(sampler.arm, lambda q: torch.argsort(q[..., 0], dim=1, stable=True)[:, :n])
    counts = {"all": Counter(), "sphere_feasible": Counter(), "mujoco_feasible": Counter()}
    for req in object_requests(bench, args.dataset, args.objects):
        res = sampler.sample(req.cloud, q_cur=cell.q_cur, num_candidates=10, seed=req.seed, method="guided")
        mujoco = cell.collision.collision_free(res.arm_joints, res.hand_joints) & res.reach_feasible
        for branch, sphere_ok, mujoco_ok in zip(res.ik_branch, res.feasible, mujoco, strict=True):
            branch = int(branch) if keep is None else keep[int(branch)]  # index into the kept set
            counts["all"][branch] += 1
            counts["sphere_feasible"][branch] += int(sphere_ok)
            counts["mujoco_feasible"][branch] += int(mujoco_ok)
    total = sum(counts["all"].values())
    kept = keep or (f"first {args.first_by_q1} by q1" if args.first_by_q1 else "all")
    print(json.dumps({"arm": args.arm, "scene": bench.name, "objects": args.objects, "branches": kept,
                      "FR_mujoco": round(100.0 * sum(counts["mujoco_feasible"].values()) / total, 1),
                      "FR_spheres": round(100.0 * sum(counts["sphere_feasible"].values()) / total, 1),
                      **{key: dict(sorted(c.items())) for key, c in counts.items()}}))


def _select_ik(arm, choose) -> None:
    """arm.ik returns, per pose, the solutions choose(q) picks: q (B, K, dof) -> indices (B, n)
    (an instance override, for sampling and judging alike)."""
    from armaware_ros.kinematics.ik_solutions import IkSolutions

    solve = arm.ik

    def ik(*args, **kwargs):
        sols = solve(*args, **kwargs)
        order = choose(sols.q)
        q = sols.q.gather(1, order[..., None].expand(-1, -1, sols.q.shape[-1]))
        return IkSolutions(q=q, exact=sols.exact.gather(1, order), within_limits=sols.within_limits.gather(1, order))

    arm.ik = ik


if __name__ == "__main__":
    main()
