"""CPU time of one grasp execution check, measured on dataset grasps.

    python bench/bench_grasp_check.py [--objects 10] [--per-object 10]

Takes grasps (successes and failures, in their dataset proportion) of the first objects of
the train split, runs the check on each with a world built once per object (as synthesis
and evaluation do), and reports CPU milliseconds per check (time.process_time, one
thread). Writes `check_ms` (mean) and `check_ms_success` (mean over grasps that succeed,
the slowest case: all six pulls run) into docs/results/dataset.json, keeping its other keys.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest  # noqa: E402
from armaware_ros.data.objects import convex_parts  # noqa: E402
from armaware_ros.sim.grasp_check import GraspCheck  # noqa: E402

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "dataset.json"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dataset", default=str(DEFAULT_ROOT))
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--per-object", type=int, default=10)
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    manifest = load_manifest(args.dataset)
    grasps = load_grasps(args.dataset, "train")
    check = GraspCheck()
    times, ok_times, agree = [], [], 0
    for k in np.unique(grasps.object_index)[: args.objects]:
        rows = np.flatnonzero(grasps.object_index == k)[: args.per_object]
        world = check.make_world(convex_parts(manifest.objects[int(k)]))
        for i in rows:
            t = time.process_time()
            pose, joints = grasps.wrist_pose[i].astype(np.float64), grasps.hand_joints[i].astype(np.float64)
            result = check.check(world, pose, joints)
            dt = (time.process_time() - t) * 1e3
            times.append(dt)
            if result.success:
                ok_times.append(dt)
            agree += int(result.success == bool(grasps.success[i]))
    figures = {
        "check_ms": round(float(np.mean(times)), 2),
        "check_ms_success": round(float(np.mean(ok_times)), 2) if ok_times else None,
        "check_ms_p95": round(float(np.percentile(times, 95)), 2),
        "check_bench_command": "python bench/bench_grasp_check.py " + " ".join(argv or sys.argv[1:]),
        "check_bench_grasps": len(times),
    }
    print(json.dumps(figures, indent=1))
    print(f"verdicts equal to the dataset labels: {agree}/{len(times)}")
    if not args.no_write:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        current = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
        current.update(figures)
        RESULTS.write_text(json.dumps(current, indent=1) + "\n")
    return 0 if agree == len(times) else 1


if __name__ == "__main__":
    sys.exit(main())
