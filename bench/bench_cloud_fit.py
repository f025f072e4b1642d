"""GSR of unguided samples as the networks give them and after the cloud fit, per fit variant.

    .venv/bin/python bench/bench_cloud_fit.py --split val --objects 30 \\
        --variants '{"shipped": {}, "no_extra": {"max_extra_closing": 0.0}}'

The options of armaware_ros.model.cloud_fit were chosen with this on the validation objects of
the training split (`--split val`: the objects train.py holds out, one fresh camera view each);
`--split test` runs on the held-out test objects with the views bench_model.py uses. Each
variant is a JSON object of CloudFitOptions fields; every sample of every variant goes through
the MuJoCo grasp execution check. Prints GSR and the check's verdicts per variant.
"""

from __future__ import annotations

import argparse
import collections
import json

import numpy as np
import torch

from armaware_ros.data import dataset
from armaware_ros.data.objects import convex_parts
from armaware_ros.geometry.pose_vector import matrix_to_pose7
from armaware_ros.model import GraspSampler, load_grasp_model
from armaware_ros.model.cloud_fit import CloudFitOptions, HandCloudFit
from armaware_ros.model.train import split_objects
from armaware_ros.sim.depth_camera import DepthCamera
from armaware_ros.sim.grasp_check import GraspCheck
from armaware_ros.sim.hand_model import HandModel


def objects_and_clouds(data: str, split: str, count: int, points: int):
    manifest = dataset.load_manifest(data)
    if split == "val":
        train = [e for e in manifest.objects if e.split == "train"]
        _, val = split_objects([e.id for e in train], 0.05)
        entries = [train[i] for i in val][:count]
        camera = DepthCamera()
        clouds = {e.id: camera.random_views(dataset.object_mesh(e), np.random.default_rng([1000, 7, k]), 1, points)
                  for k, e in enumerate(entries)}
        return manifest, entries, clouds
    clouds = dataset.partial_clouds(data, "test", views=1, points=points, seed=1000)
    entries = [e for e in manifest.objects if e.split == "test" and e.id in clouds][:count]
    return manifest, entries, clouds


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default="data/grasps")
    p.add_argument("--split", choices=("val", "test"), default="val")
    p.add_argument("--objects", type=int, default=30)
    p.add_argument("--samples", type=int, default=40)
    p.add_argument("--variants", default='{"shipped": {}}', help="JSON: name -> CloudFitOptions fields")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    variants = json.loads(args.variants)
    model = load_grasp_model()
    sampler = GraspSampler(model, fit_to_cloud=False)
    manifest, entries, clouds = objects_and_clouds(args.data, args.split, args.objects, model.config.input_points)
    check = GraspCheck(HandModel(manifest.hand))
    fits = {name: HandCloudFit(manifest.hand, CloudFitOptions(**opts)) for name, opts in variants.items()}
    success = collections.defaultdict(list)
    verdicts = collections.defaultdict(collections.Counter)
    for i, entry in enumerate(entries):
        cloud = torch.as_tensor(clouds[entry.id][0])
        out = sampler.sample(cloud, None, args.samples, seed=i)
        points = sampler.prepare(cloud).points
        world = check.make_world(convex_parts(entry))
        runs = {"without_fit": (out.wrist_poses, out.joints)}
        for name, fit in fits.items():
            r = fit.fit(out.wrist_poses, out.joints, points)
            runs[name] = (r.wrist_poses, r.joints)
        line = f"[{i + 1}/{len(entries)}] {entry.id}"
        for name, (T, q) in runs.items():
            pose7 = matrix_to_pose7(T.double()).numpy()
            results = [check.check(world, pose7[b], q[b].double().numpy()) for b in range(len(pose7))]
            success[name].extend(r.success for r in results)
            verdicts[name].update(r.reason for r in results)
            line += f"  {name} {np.mean([r.success for r in results]):.2f}"
        print(line, flush=True)
    summary = {name: {"gsr_pct": round(100 * float(np.mean(success[name])), 2),
                      "verdicts": dict(sorted(verdicts[name].items()))} for name in success}
    print(json.dumps({"split": args.split, "objects": len(entries), "samples": args.samples,
                      "variants": variants, "results": summary}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
