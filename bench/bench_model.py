"""Quality bars and speed of the arm-agnostic grasp model on the held-out test objects.

    .venv/bin/python bench/bench_model.py                  # all test objects, 40 samples each
    .venv/bin/python bench/bench_model.py --objects 20     # a quicker look

For every test object (tabletop, no arm): one partial cloud from the dataset's simulated
depth camera, 40 unguided DDIM samples (10 steps), each run through the MuJoCo grasp
execution check (armaware_ros.sim.grasp_check, the same judge that labelled the data), as the
sampling API returns them (fitted to the cloud, armaware_ros.model.cloud_fit) and as the
networks produced them (`*_without_fit` figures).
Reports GSR, the share of samples rejected for table penetration, diversity (mean pairwise
rotation distance and the number of approach-direction clusters per object), the
evaluator's accuracy on the test objects' dataset grasps and on the checked samples, the
GSR of the evaluator's top 10 of the 40 against all 40, and the time to encode a cloud and
denoise 1000 candidates. Writes docs/results/model.json and adds the figures to the
metadata JSON beside the weights.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import squareform
from tqdm import tqdm

from armaware_ros.data import dataset
from armaware_ros.data.objects import convex_parts
from armaware_ros.geometry.pose_vector import matrix_to_pose7, pose7_to_matrix
from armaware_ros.model import GraspSampler, load_grasp_model
from armaware_ros.model.sampler import resample_cloud
from armaware_ros.model.weights import weights_label
from armaware_ros.sim.grasp_check import GraspCheck
from armaware_ros.sim.hand_model import HandModel

REPO = Path(__file__).resolve().parents[1]


def rotation_distances_deg(R: np.ndarray) -> np.ndarray:
    """Pairwise geodesic distances (B, B) between rotations (B, 3, 3), degrees."""
    rel = np.einsum("aij,bik->abjk", R, R)  # R_a^T R_b
    cos = np.clip((np.trace(rel, axis1=2, axis2=3) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def approach_clusters(approach: np.ndarray, threshold_deg: float) -> int:
    """Clusters of unit approach directions (B, 3): average linkage, cut at threshold."""
    if len(approach) < 2:
        return len(approach)
    ang = np.degrees(np.arccos(np.clip(approach @ approach.T, -1.0, 1.0)))
    np.fill_diagonal(ang, 0.0)
    Z = linkage(squareform(ang, checks=False), method="average")
    return int(fcluster(Z, t=threshold_deg, criterion="distance").max())


def time_sampling(sampler: GraspSampler, cloud: torch.Tensor, candidates: int, repeats: int) -> dict:
    """Encoder + 10 DDIM steps + joints + scores (the networks; the cloud fit is timed apart)."""
    sampler.sample(cloud, None, candidates, seed=0)  # warm-up
    total, encode, denoise = [], [], []
    for r in range(repeats):
        t0 = time.perf_counter()
        cond = sampler.prepare(cloud)
        t1 = time.perf_counter()
        x = sampler.initial_noise(candidates, seed=r)
        for t in sampler.timesteps:
            x = sampler.denoise_step(cond, x, t).prev_sample
        t2 = time.perf_counter()
        sampler.finish(cond, x)
        t3 = time.perf_counter()
        total.append(t3 - t0)
        encode.append(t1 - t0)
        denoise.append(t2 - t1)
    return {"total_s": statistics.median(total), "encode_s": statistics.median(encode),
            "denoise_10_steps_s": statistics.median(denoise),
            "joints_and_scores_s": statistics.median(total) - statistics.median(encode)
            - statistics.median(denoise)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--weights", default=None, help="weights file (default: the shipped models/grasp_model.pt)")
    p.add_argument("--data", default=str(REPO / "data" / "grasps"))
    p.add_argument("--objects", type=int, default=None, help="first N test objects (default: all)")
    p.add_argument("--samples", type=int, default=40)
    p.add_argument("--top", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads for the speed figure (1: the other jobs on this 2-core machine "
                        "make 2 threads several times slower)")
    p.add_argument("--cluster-deg", type=float, default=45.0)
    p.add_argument("--out", default=str(REPO / "docs" / "results" / "model.json"))
    p.add_argument("--no-metadata", action="store_true", help="do not add the figures to the weights' JSON")
    args = p.parse_args(argv)
    command = "python bench/bench_model.py " + shlex.join(sys.argv[1:] if argv is None else argv)

    model = load_grasp_model(args.weights)
    sampler = GraspSampler(model)
    raw_sampler = GraspSampler(model, fit_to_cloud=False)
    P = model.config.input_points
    manifest = dataset.load_manifest(args.data)
    entries = manifest.objects
    global_index = {e.id: k for k, e in enumerate(entries)}
    test_entries = [e for e in entries if e.split == "test"]
    grasps = dataset.load_grasps(args.data, "test")
    clouds = dataset.partial_clouds(args.data, "test", views=1, points=P, seed=args.seed + 1000)
    test_entries = [e for e in test_entries if e.id in clouds]
    if args.objects:
        test_entries = test_entries[: args.objects]
    check = GraspCheck(HandModel(manifest.hand))
    approach_axis = np.asarray(check.hand.config.palm_normal, dtype=np.float64)

    torch.set_num_threads(1)
    per_object = []
    succ_all, table_all, score_all, top_succ = [], [], [], []
    raw_succ, raw_table, raw_top, raw_reasons, fit_reasons = [], [], [], {}, {}
    eval_correct, eval_total, eval_pos_correct, eval_pos, eval_neg_correct, eval_neg = 0, 0, 0, 0, 0, 0
    t_start = time.perf_counter()
    for i, entry in enumerate(tqdm(test_entries, desc="test objects", dynamic_ncols=True)):
        cloud = torch.as_tensor(clouds[entry.id][0])
        out = sampler.sample(cloud, None, args.samples, seed=args.seed * 100003 + i)
        world = check.make_world(convex_parts(entry))
        pose7 = matrix_to_pose7(out.wrist_poses.double()).numpy()
        results = [check.check(world, pose7[b], out.joints[b].double().numpy()) for b in range(args.samples)]
        success = np.array([r.success for r in results])
        table = np.array([r.reason == "penetration_table" for r in results])
        scores = out.scores.numpy()
        top = np.argsort(-scores, kind="stable")[: args.top]
        raw = raw_sampler.sample(cloud, None, args.samples, seed=args.seed * 100003 + i)
        raw7 = matrix_to_pose7(raw.wrist_poses.double()).numpy()
        raw_results = [check.check(world, raw7[b], raw.joints[b].double().numpy()) for b in range(args.samples)]
        raw_success = np.array([r.success for r in raw_results])
        raw_succ.append(raw_success)
        raw_table.append(np.array([r.reason == "penetration_table" for r in raw_results]))
        raw_top.append(raw_success[np.argsort(-raw.scores.numpy(), kind="stable")[: args.top]])
        for counter, rs in ((fit_reasons, results), (raw_reasons, raw_results)):
            for r in rs:
                counter[r.reason] = counter.get(r.reason, 0) + 1
        R = out.wrist_poses[:, :3, :3].double().numpy()
        d = rotation_distances_deg(R)
        approach = R @ approach_axis
        per_object.append({
            "id": entry.id, "family": entry.family, "gsr_pct": 100 * success.mean(),
            "table_penetration_pct": 100 * table.mean(), "top_gsr_pct": 100 * success[top].mean(),
            "mean_pairwise_rotation_deg": float(d[np.triu_indices(len(d), 1)].mean()),
            "approach_clusters": approach_clusters(approach, args.cluster_deg),
            "clusters_of_successes": approach_clusters(approach[success], args.cluster_deg),
        })
        succ_all.append(success)
        table_all.append(table)
        score_all.append(scores)
        top_succ.append(success[top])
        # the evaluator on this object's dataset grasps (their target joints, their labels)
        mask = grasps.object_index == global_index[entry.id]
        if mask.any():
            with torch.inference_mode():
                cond = sampler.prepare(cloud)
                T = pose7_to_matrix(torch.as_tensor(grasps.wrist_pose[mask], dtype=torch.float32))
                v = cond.normalizer.to_vector(T)
                prob = model.evaluator.probability(
                    v, torch.as_tensor(grasps.hand_joints[mask]), cond.feature).numpy()
            labels = grasps.success[mask]
            pred = prob > 0.5
            eval_correct += int((pred == labels).sum())
            eval_total += int(mask.sum())
            eval_pos_correct += int((pred & labels).sum())
            eval_pos += int(labels.sum())
            eval_neg_correct += int((~pred & ~labels).sum())
            eval_neg += int((~labels).sum())
    check_time = time.perf_counter() - t_start

    succ = np.concatenate(succ_all)
    table = np.concatenate(table_all)
    scores = np.concatenate(score_all)
    sample_acc = float(((scores > 0.5) == succ).mean())

    torch.set_num_threads(args.threads)
    cloud = torch.as_tensor(clouds[test_entries[0].id][0])
    speed = time_sampling(raw_sampler, cloud, 1000, repeats=7)
    load = round(os.getloadavg()[0], 2)  # other jobs share the 2 cores
    big = resample_cloud(torch.cat([cloud, cloud + 1e-4 * torch.randn_like(cloud)] * 2), 2048)
    speed_2048 = time_sampling(raw_sampler, big, 1000, repeats=5)
    fit_s = {}
    cond = sampler.prepare(cloud)
    for n in (40, 1000):
        raw = raw_sampler.sample(cloud, None, n, seed=0)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            sampler.cloud_fit.fit(raw.wrist_poses, raw.joints, cond.points)
            times.append(time.perf_counter() - t0)
        fit_s[n] = statistics.median(times[1:])  # the first call compiles
    torch.set_num_threads(2 if args.threads == 1 else 1)
    speed_2t = time_sampling(raw_sampler, cloud, 1000, repeats=5)

    rot = [o["mean_pairwise_rotation_deg"] for o in per_object]
    clusters = [o["approach_clusters"] for o in per_object]
    figures = {
        "command": command,
        "weights": weights_label(model.weights_path),
        "dataset_version": manifest.version,
        "hand": manifest.hand,
        "test_objects": len(per_object),
        "samples_per_object": args.samples,
        "gsr_unguided_pct": round(100 * float(succ.mean()), 2),
        "table_penetration_pct": round(100 * float(table.mean()), 2),
        "evaluator_accuracy_pct": round(100 * eval_correct / max(1, eval_total), 2),
        "evaluator_dataset_grasps": eval_total,
        "evaluator_true_positive_rate_pct": round(100 * eval_pos_correct / max(1, eval_pos), 2),
        "evaluator_true_negative_rate_pct": round(100 * eval_neg_correct / max(1, eval_neg), 2),
        "evaluator_accuracy_on_samples_pct": round(100 * sample_acc, 2),
        "gsr_top10_of_40_pct": round(100 * float(np.concatenate(top_succ).mean()), 2),
        "gsr_unranked_pct": round(100 * float(succ.mean()), 2),
        "gsr_unguided_without_fit_pct": round(100 * float(np.concatenate(raw_succ).mean()), 2),
        "table_penetration_without_fit_pct": round(100 * float(np.concatenate(raw_table).mean()), 2),
        "gsr_top10_of_40_without_fit_pct": round(100 * float(np.concatenate(raw_top).mean()), 2),
        "check_verdicts": {"fitted": dict(sorted(fit_reasons.items())),
                           "without_fit": dict(sorted(raw_reasons.items()))},
        "objects_with_a_success_pct": round(100 * float(np.mean([s.any() for s in succ_all])), 2),
        "mean_pairwise_rotation_deg": round(float(np.mean(rot)), 2),
        "approach_clusters_mean": round(float(np.mean(clusters)), 2),
        "approach_clusters_median": float(np.median(clusters)),
        "approach_cluster_threshold_deg": args.cluster_deg,
        "successful_approach_clusters_mean": round(
            float(np.mean([o["clusters_of_successes"] for o in per_object])), 2),
        "sample_1000_s": round(speed["total_s"], 4),
        "speed": {"threads": args.threads, "input_points": P, "load_average_1min": load,
                  **{k: round(v, 4) for k, v in speed.items()},
                  "from_2048_points_s": round(speed_2048["total_s"], 4),
                  "cloud_fit_40_s": round(fit_s[40], 4), "cloud_fit_1000_s": round(fit_s[1000], 4),
                  "other_thread_count_s": round(speed_2t["total_s"], 4)},
        "bench_wall_s": round(check_time, 1),
        "per_family": {},
        "per_object": per_object,
    }
    for fam in sorted({o["family"] for o in per_object}):
        rows = [o for o in per_object if o["family"] == fam]
        figures["per_family"][fam] = {"objects": len(rows),
                                      "gsr_pct": round(float(np.mean([o["gsr_pct"] for o in rows])), 2)}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=2) + "\n")
    summary = {k: v for k, v in figures.items() if k not in ("per_object", "per_family")}
    if not args.no_metadata and model.weights_path is not None:
        meta_path = Path(model.weights_path).with_suffix(".json")
        if meta_path.is_file():
            meta = json.loads(meta_path.read_text())
            meta.setdefault("metrics", {})["bench"] = {k: v for k, v in summary.items() if k != "command"}
            meta["metrics"]["bench_command"] = command
            meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
