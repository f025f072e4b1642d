"""Dataset figures: counts per split and object family, success rate, approach diversity.

    python -m armaware_ros.data.report [--dataset data/grasps]

Writes the figures into docs/results/dataset.json (keeping keys others wrote there, such
as bench/bench_grasp_check.py's check_ms) and prints them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from armaware_ros.data.dataset import DEFAULT_ROOT, load_grasps, load_manifest
from armaware_ros.sim.hand_model import load_hand_config

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results" / "dataset.json"


def _approach_dirs(wrist_pose: np.ndarray, palm_normal: np.ndarray) -> np.ndarray:
    """Palm normal of each wrist pose in the table frame (N, 3)."""
    x, y, z, w = wrist_pose[:, 3:7].astype(np.float64).T
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)
    return R @ palm_normal


def dataset_figures(root: str | Path = DEFAULT_ROOT) -> dict:
    manifest = load_manifest(root)
    hand = load_hand_config(manifest.hand)
    figures: dict = {"command": manifest.command, "version": manifest.version, "hand": manifest.hand,
                     "seed": manifest.seed, "manifest_objects": len(manifest.objects)}
    families: dict[str, dict] = {}
    total_ok = total_fail = 0
    for split in ("train", "test"):
        g = load_grasps(root, split)
        objects = np.unique(g.object_index)
        ok_per_object = np.array([int(g.success[g.object_index == k].sum()) for k in objects])
        figures[f"{split}_objects"] = int(len(objects))
        figures[f"{split}_objects_in_manifest"] = len(manifest.split(split))
        figures[f"{split}_successful_grasps"] = int(g.success.sum())
        figures[f"{split}_failed_grasps"] = int((~g.success).sum())
        figures[f"{split}_objects_with_20_successes"] = int((ok_per_object >= 20).sum())
        total_ok += int(g.success.sum())
        total_fail += int((~g.success).sum())
        spreads = []
        for k in objects:
            rows = g.success & (g.object_index == k)
            if rows.sum() >= 2:
                a = _approach_dirs(g.wrist_pose[rows], hand.palm_normal)
                cos = np.clip(a @ a.T, -1, 1)
                iu = np.triu_indices(len(a), 1)
                spreads.append(np.degrees(np.arccos(cos[iu])).mean())
            fam = manifest.objects[int(k)].family
            f = families.setdefault(fam, {"train_objects": 0, "test_objects": 0, "successful_grasps": 0,
                                          "failed_grasps": 0})
            f[f"{split}_objects"] += 1
            f["successful_grasps"] += int((g.success & (g.object_index == k)).sum())
            f["failed_grasps"] += int((~g.success & (g.object_index == k)).sum())
        figures[f"{split}_mean_pairwise_approach_angle_deg"] = round(float(np.mean(spreads)), 1) if spreads else None
    for f in families.values():
        n = f["successful_grasps"] + f["failed_grasps"]
        f["success_rate_pct"] = round(100.0 * f["successful_grasps"] / max(1, n), 1)
    figures.update({
        "successful_grasps": total_ok,
        "failed_grasps": total_fail,
        "synthesis_success_rate_pct": round(100.0 * total_ok / max(1, total_ok + total_fail), 1),
        "families": dict(sorted(families.items())),
    })
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dataset", default=str(DEFAULT_ROOT))
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args(argv)
    figures = dataset_figures(args.dataset)
    print(json.dumps(figures, indent=1))
    if not args.no_write:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        current = json.loads(RESULTS.read_text()) if RESULTS.is_file() else {}
        current.update(figures)
        RESULTS.write_text(json.dumps(current, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
