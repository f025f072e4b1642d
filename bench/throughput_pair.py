"""Guided sampling throughput of sampler variants, paired in one process (docs/results.md, Throughput).

    python bench/throughput_pair.py --arms ur5,panda --variants 'guided,guided[compile_constraints=true]'

armaware-throughput runs one variant per process, and this machine's speed drifts by up to
30 % within minutes, so two of its runs compare badly. Here every variant is warmed up (its
compilation done), then the variants take turns, --rounds times, on the same 1000-candidate
S1 request as armaware-throughput (box cloud, 10 steps, the scene's reference q_cur, two
threads); each prints its best grasps/s and the feasible count per round (same seeds, so a
variant that only changes how the samples are computed has the same counts).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arms", default="ur5,panda")
    p.add_argument("--scene", default="s1")
    p.add_argument("--variants", default="guided,guided[compile_constraints=true]",
                   help="comma-separated method specs of armaware-bench (guided[...] only)")
    p.add_argument("--candidates", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=None, help="also write the rounds as JSON, with the command and the machine")
    args = p.parse_args()

    import torch

    from armaware_ros.allocator import keep_freed_memory
    from armaware_ros.evaluation.benchmark import parse_method_spec, split_methods
    from armaware_ros.evaluation.throughput import request
    from armaware_ros.model.weights import default_weights_path, load_grasp_model

    torch.set_num_threads(args.threads)
    keep_freed_memory()
    variants = {}
    for spec in split_methods(args.variants):
        label, method, options = parse_method_spec(spec)
        if method != "guided":
            p.error(f"variants must be guided[...] specs, got '{spec}'")
        variants[label] = options or None
    model = load_grasp_model(default_weights_path())
    results = []
    for arm in args.arms.split(","):
        sampler, cloud, q_cur = request(arm, args.scene, model, steps=10, seed=0)

        def run(options, seed, sampler=sampler, cloud=cloud, q_cur=q_cur):
            start = time.perf_counter()
            res = sampler.sample(cloud, q_cur=q_cur, num_candidates=args.candidates, seed=seed, options=options)
            return time.perf_counter() - start, int(res.feasible.sum())

        for options in variants.values():
            run(options, 0)  # warm-up: compilation, caches
        best = {label: float("inf") for label in variants}
        feasible = {label: [] for label in variants}
        for r in range(args.rounds):
            for label, options in variants.items():
                seconds, n = run(options, r)
                best[label] = min(best[label], seconds)
                feasible[label].append(n)
        results.append({"arm": arm, "grasps_per_s": {k: round(args.candidates / v, 1) for k, v in best.items()},
                        "feasible_per_round": feasible})
        print(json.dumps(results[-1]), flush=True)
    if args.out:
        from armaware_ros.evaluation.machine import machine_description

        report = {"command": "python bench/throughput_pair.py " + " ".join(map(shlex.quote, sys.argv[1:])),
                  "candidates": args.candidates, "rounds": args.rounds, "threads": args.threads,
                  "machine": machine_description(), "arms": results}
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
