"""glibc's default malloc against armaware_ros.allocator.keep_freed_memory, request by request.

    python bench/allocator_pair.py --arms ur5,panda --rounds 12 [--guided 'guided[compile_constraints=true]'] \
        --out docs/results/diagnostics/allocator_pair_s30.json

The setting is process-wide and cannot be undone in a process, so two worker processes (one with
glibc's defaults, one with keep_freed_memory) are warmed up on the same 1000-candidate S1 request
as armaware-throughput, then take turns, one request each, the order swapped every round: this
machine's speed drifts by tens of per cent within minutes, and requests a second apart see the same
machine. Prints per arm the best and median grasps/s of each, the median and range of the per-round
speed-up, the minor page faults per request, and whether the feasible counts are the same (they
must be: the allocator changes where tensors live, not what they hold).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

_WORKER = r"""
import json, resource, sys, time
import torch
mode, arm, spec, threads = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
if mode == "keep":
    from armaware_ros.allocator import keep_freed_memory
    if not keep_freed_memory():
        raise SystemExit("keep_freed_memory() was refused (not glibc?)")
from armaware_ros.evaluation.benchmark import parse_method_spec
from armaware_ros.evaluation.throughput import request
from armaware_ros.model.weights import default_weights_path, load_grasp_model
torch.set_num_threads(threads)
options = parse_method_spec(spec)[2] or None
sampler, cloud, q_cur = request(arm, "s1", load_grasp_model(default_weights_path()), 10, 0)
for seed in range(3):  # compilation, caches, the heap's first growth
    sampler.sample(cloud, q_cur=q_cur, num_candidates=1000, seed=seed, options=options)
print("ready", flush=True)
for line in sys.stdin:
    faults, start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.perf_counter()
    res = sampler.sample(cloud, q_cur=q_cur, num_candidates=1000, seed=int(line), options=options)
    print(json.dumps({"seconds": time.perf_counter() - start, "feasible": int(res.feasible.sum()),
                      "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults}), flush=True)
"""
MODES = ("default", "keep")


def pair(arm: str, spec: str, rounds: int, threads: int) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    workers = {mode: subprocess.Popen([sys.executable, "-c", _WORKER, mode, arm, spec, str(threads)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
               for mode in MODES}
    try:
        for mode, worker in workers.items():
            line = worker.stdout.readline()
            if line.strip() != "ready":
                raise RuntimeError(f"the {mode} worker for {arm} stopped before it was ready")
        runs = {mode: [] for mode in MODES}
        for r in range(rounds):
            for mode in (MODES if r % 2 == 0 else MODES[::-1]):
                workers[mode].stdin.write(f"{10 + r}\n")
                workers[mode].stdin.flush()
                runs[mode].append(json.loads(workers[mode].stdout.readline()))
    finally:
        for worker in workers.values():
            worker.stdin.close()
            worker.wait()
    seconds = {mode: sorted(run["seconds"] for run in runs[mode]) for mode in MODES}
    speedup = sorted(a["seconds"] / b["seconds"] for a, b in zip(runs["default"], runs["keep"], strict=True))
    return {
        "arm": arm,
        "guided": spec,
        "best_grasps_per_s": {mode: round(1000 / seconds[mode][0], 1) for mode in MODES},
        "median_grasps_per_s": {mode: round(1000 / seconds[mode][rounds // 2], 1) for mode in MODES},
        "median_speedup": round(speedup[rounds // 2], 3),
        "speedup_range": [round(speedup[0], 3), round(speedup[-1], 3)],
        "mean_minor_faults": {mode: round(sum(run["faults"] for run in runs[mode]) / rounds) for mode in MODES},
        "same_feasible_counts": [a["feasible"] for a in runs["default"]] == [b["feasible"] for b in runs["keep"]],
        "rounds": runs,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arms", default="ur5,panda")
    p.add_argument("--guided", default="guided",
                   help="the guided sampler's spec, e.g. 'guided[compile_constraints=true]'")
    p.add_argument("--rounds", type=int, default=12)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", default=None, help="also write the results as JSON, with the command and the machine")
    args = p.parse_args()
    results = []
    for arm in args.arms.split(","):
        results.append(pair(arm, args.guided, args.rounds, args.threads))
        print(json.dumps({k: v for k, v in results[-1].items() if k != "rounds"}), flush=True)
    if args.out:
        from armaware_ros.evaluation.machine import machine_description

        report = {"command": "python bench/allocator_pair.py " + " ".join(map(shlex.quote, sys.argv[1:])),
                  "machine": machine_description(), "arms": results}
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
