"""Two ways of serving the same 1000-candidate request, compared request by request in two processes.

    python bench/request_pair.py --arms ur5,panda --rounds 12 [--guided 'guided[compile_constraints=true]'] \
        --out docs/results/diagnostics/allocator_pair_s30.json
    python bench/request_pair.py --baseline-rev 72d2cc8 --guided 'guided[compile_constraints=true]'

Without --baseline-rev: glibc's default malloc against armaware_ros.allocator.keep_freed_memory,
in this tree. With it: that git revision's code (checked out into a temporary worktree) against
this tree's, each process setting its memory as the revision's entry points do. A process's malloc
settings cannot be undone and two revisions cannot share one, so two worker processes are warmed up
on armaware-throughput's S1 request (box cloud, 10 steps, the scene's reference q_cur), then take
turns, one request each, the order swapped every round: this machine's speed drifts by tens of per
cent within minutes, and requests a second apart see the same machine. Prints per arm the best and
median grasps/s of each side, the median and range of the per-round speed-up (the second side's over
the first's), the minor page faults per request, and whether the feasible counts are the same.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]

_WORKER = r"""
import json, os, resource, sys, time
import torch
mode, arm, spec, threads = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
if mode == "keep":
    from armaware_ros.allocator import keep_freed_memory
    if not keep_freed_memory():
        raise SystemExit("keep_freed_memory() was refused (not glibc?)")
elif mode == "entry" and os.path.exists(os.path.join("armaware_ros", "allocator.py")):
    # as the revision's entry points (armaware-throughput) set it, if it has them; not by import, since
    # the editable install's finder would supply a module the revision lacks from the main tree
    from armaware_ros.allocator import keep_freed_memory
    keep_freed_memory()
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


def pair(arm: str, spec: str, rounds: int, threads: int, sides: dict[str, tuple[str, str]]) -> dict:
    """sides: label -> (tree, worker mode), two of them; the second's speed-up over the first."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    labels = list(sides)
    workers = {label: subprocess.Popen([sys.executable, "-c", _WORKER, mode, arm, spec, str(threads)], cwd=tree,
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                       env={**env, "PYTHONPATH": tree})
               for label, (tree, mode) in sides.items()}
    try:
        for label, worker in workers.items():
            if worker.stdout.readline().strip() != "ready":
                raise RuntimeError(f"the {label} worker for {arm} stopped before it was ready")
        runs = {label: [] for label in labels}
        for r in range(rounds):
            for label in (labels if r % 2 == 0 else labels[::-1]):
                workers[label].stdin.write(f"{10 + r}\n")
                workers[label].stdin.flush()
                runs[label].append(json.loads(workers[label].stdout.readline()))
    finally:
        for worker in workers.values():
            worker.stdin.close()
            worker.wait()
    first, second = labels
    seconds = {label: sorted(run["seconds"] for run in runs[label]) for label in labels}
    speedup = sorted(a["seconds"] / b["seconds"] for a, b in zip(runs[first], runs[second], strict=True))
    return {
        "arm": arm,
        "guided": spec,
        "sides": {label: {"tree": tree, "memory": mode} for label, (tree, mode) in sides.items()},
        "best_grasps_per_s": {label: round(1000 / seconds[label][0], 1) for label in labels},
        "median_grasps_per_s": {label: round(1000 / seconds[label][rounds // 2], 1) for label in labels},
        "median_speedup": round(speedup[rounds // 2], 3),
        "speedup_range": [round(speedup[0], 3), round(speedup[-1], 3)],
        "mean_minor_faults": {label: round(sum(run["faults"] for run in runs[label]) / rounds) for label in labels},
        "same_feasible_counts": [a["feasible"] for a in runs[first]] == [b["feasible"] for b in runs[second]],
        "rounds": runs,
    }


@contextlib.contextmanager
def checkout(rev: str):
    """A temporary git worktree of `rev` (the weights and data are tracked, so it runs as it is)."""
    path = tempfile.mkdtemp(prefix="request_pair_")
    subprocess.run(["git", "-C", str(REPO_ROOT), "worktree", "add", "--detach", path, rev], check=True,
                   capture_output=True)
    try:
        yield path
    finally:
        subprocess.run(["git", "-C", str(REPO_ROOT), "worktree", "remove", "--force", path], check=False)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arms", default="ur5,panda")
    p.add_argument("--guided", default="guided",
                   help="the guided sampler's spec, e.g. 'guided[compile_constraints=true]'")
    p.add_argument("--rounds", type=int, default=12)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--baseline-rev", default=None, help="compare this git revision's code with this tree's")
    p.add_argument("--out", default=None, help="also write the results as JSON, with the command and the machine")
    args = p.parse_args()
    results = []
    with contextlib.ExitStack() as stack:
        here = str(REPO_ROOT)
        if args.baseline_rev:
            sides = {args.baseline_rev: (stack.enter_context(checkout(args.baseline_rev)), "entry"),
                     "this tree": (here, "entry")}
        else:
            sides = {"glibc default": (here, "default"), "keep_freed_memory": (here, "keep")}
        for arm in args.arms.split(","):
            results.append(pair(arm, args.guided, args.rounds, args.threads, sides))
            print(json.dumps({k: v for k, v in results[-1].items() if k != "rounds"}), flush=True)
    if args.out:
        from armaware_ros.evaluation.machine import machine_description

        report = {"command": "python bench/request_pair.py " + " ".join(map(shlex.quote, sys.argv[1:])),
                  "machine": machine_description(), "arms": results}
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
