"""Second training stage: the evaluator on the model's own samples, labelled by the check.

    python -m armaware_ros.model.evaluator_training --config config/training/evaluator.yaml

The first stage (train.py) trains the evaluator on the dataset's synthesized candidates.
The evaluator, however, ranks the diffusion model's samples, which fail in other ways
(near misses, table contact, predicted rather than closed joints). This stage draws
samples from the trained model on the training objects, runs every one through the MuJoCo
grasp execution check (the same judge that labelled the dataset), and fine-tunes the
evaluator alone (encoder frozen) on these samples mixed with the dataset grasps. This is
the paper's recipe of labelling grasps by executing them in MuJoCo, applied to the
model's own grasps. Test objects are never used.

Sampling is the slow part and is resumable: each object's labelled samples are written to
`run_dir/samples/<id>.npz` and skipped when present.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml
from tqdm import tqdm

from armaware_ros.geometry.pose_vector import matrix_to_pose7, pose7_to_matrix
from armaware_ros.model.normalization import PoseNormalizer
from armaware_ros.model.sampler import GraspSampler
from armaware_ros.model.train import split_objects
from armaware_ros.model.training_data import render_clouds
from armaware_ros.model.weights import load_grasp_model, save_grasp_model


@dataclass
class EvaluatorTrainConfig:
    data_root: str = "data/grasps"
    weights: str = "models/grasp_model.pt"
    output: str = "models/grasp_model.pt"
    run_dir: str = ".cache/training/evaluator"
    views: int = 8
    cloud_points: int = 512
    camera_resolution: list[int] | None = None
    cloud_seed: int = 0  # the seed the first stage rendered its clouds with (cache hit)
    max_objects: int | None = None
    samples_per_object: int = 32
    val_fraction: float = 0.05
    seed: int = 0
    steps: int = 1500
    batch: int = 512
    sample_fraction: float = 0.7  # share of each batch drawn from the model's samples
    lr: float = 3.0e-4
    weight_decay: float = 1.0e-4
    threads: int = 1

    @classmethod
    def load(cls, path: str | Path) -> EvaluatorTrainConfig:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"evaluator training config not found: {path}")
        raw = yaml.safe_load(path.read_text()) or {}
        unknown = set(raw) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown evaluator training config keys {sorted(unknown)}")
        return cls(**raw)


def label_samples(cfg: EvaluatorTrainConfig, sampler: GraspSampler, manifest, clouds: dict,
                  object_ids: list[str], progress: bool) -> dict[str, dict]:
    """Sample on each object (a view chosen by seed), check every sample; cached per object."""
    from armaware_ros.data.objects import convex_parts
    from armaware_ros.sim.grasp_check import GraspCheck
    from armaware_ros.sim.hand_model import HandModel

    check = None
    entries = {e.id: (k, e) for k, e in enumerate(manifest.objects)}
    folder = Path(cfg.run_dir) / "samples"
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for oid in tqdm(object_ids, desc="sample + check", disable=not progress, dynamic_ncols=True):
        path = folder / f"{oid}.npz"
        if path.is_file():
            with np.load(path) as z:
                out[oid] = {k: z[k] for k in z.files}
            continue
        k, entry = entries[oid]
        rng = np.random.default_rng([cfg.seed, k])
        view = int(rng.integers(0, clouds[oid].shape[0]))
        res = sampler.sample(clouds[oid][view], None, cfg.samples_per_object, seed=int(rng.integers(2**31)))
        if check is None:
            check = GraspCheck(HandModel(manifest.hand))
        world = check.make_world(convex_parts(entry))
        pose7 = matrix_to_pose7(res.wrist_poses.double()).numpy()
        joints = res.joints.double().numpy()
        success = np.array([check.check(world, pose7[b], joints[b]).success for b in range(len(pose7))])
        item = {"view": np.int64(view), "wrist_pose": pose7.astype(np.float32),
                "hand_joints": joints.astype(np.float32), "success": success}
        tmp = folder / f".{oid}.tmp.npz"
        np.savez(tmp, **item)
        tmp.replace(path)
        out[oid] = item
    return out


def train_evaluator(cfg: EvaluatorTrainConfig, command: str | None = None, progress: bool = True) -> dict:
    from armaware_ros.data import dataset

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    model = load_grasp_model(cfg.weights)
    manifest = dataset.load_manifest(cfg.data_root)
    grasps = dataset.load_grasps(cfg.data_root, "train")
    all_ids = [e.id for e in manifest.objects]
    present = sorted(set(np.unique(grasps.object_index).tolist()))
    ids = [all_ids[k] for k in present]
    if cfg.max_objects:
        ids = ids[: cfg.max_objects]
    fit_idx, val_idx = split_objects(ids, cfg.val_fraction)
    res = tuple(cfg.camera_resolution) if cfg.camera_resolution else None
    clouds = render_clouds(manifest, ids, cfg.views, cfg.cloud_points, cfg.cloud_seed, res, progress=progress)
    sampler = GraspSampler(model, fit_to_cloud=False)  # the shipped evaluator saw the networks' raw samples
    t0 = time.perf_counter()
    samples = label_samples(cfg, sampler, manifest, clouds, ids, progress)
    sample_time = time.perf_counter() - t0

    # per-object features of every view (frozen encoder) and the normalizers
    feats, norms = {}, {}
    with torch.no_grad():
        for oid in ids:
            pts = torch.as_tensor(clouds[oid])
            norm = PoseNormalizer(pts.mean(dim=1), model.config.translation_scale)
            feats[oid] = model.encoder(norm.normalize_points(pts))  # (V, F)
            norms[oid] = norm

    def table(oids: list[str], source: str) -> dict[str, torch.Tensor]:
        rows_o, rows_v, T, J, y = [], [], [], [], []
        for j, oid in enumerate(oids):
            if source == "samples":
                s = samples[oid]
                n = len(s["success"])
                pose, joints, label = s["wrist_pose"], s["hand_joints"], s["success"]
                views = np.full(n, int(s["view"]))
            else:
                mask = grasps.object_index == all_ids.index(oid)
                pose, joints, label = grasps.wrist_pose[mask], grasps.hand_joints[mask], grasps.success[mask]
                views = np.arange(mask.sum()) % clouds[oid].shape[0]
            rows_o.append(np.full(len(label), j))
            rows_v.append(views)
            T.append(pose)
            J.append(joints)
            y.append(label)
        o = torch.as_tensor(np.concatenate(rows_o))
        v = torch.as_tensor(np.concatenate(rows_v))
        Tm = pose7_to_matrix(torch.as_tensor(np.concatenate(T)))
        centroid = torch.stack([norms[oids[int(a)]].centroid[int(b)] for a, b in zip(o, v, strict=True)])
        vec = PoseNormalizer(centroid, model.config.translation_scale).to_vector(Tm)
        feature = torch.stack([feats[oids[int(a)]][int(b)] for a, b in zip(o, v, strict=True)])
        return {"v": vec, "joints": torch.as_tensor(np.concatenate(J)), "feature": feature,
                "label": torch.as_tensor(np.concatenate(y)).float()}

    fit_ids = [ids[i] for i in fit_idx]
    val_ids = [ids[i] for i in val_idx]
    fit_s, fit_d = table(fit_ids, "samples"), table(fit_ids, "dataset")
    val_s = table(val_ids, "samples") if val_ids else None

    ev = model.evaluator
    ev.train()
    opt = torch.optim.AdamW(ev.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    gen = torch.Generator().manual_seed(cfg.seed)

    def accuracy(tab) -> dict:
        with torch.no_grad():
            logits = ev(tab["v"], tab["joints"], tab["feature"])
        pred, lab = logits > 0, tab["label"] > 0.5
        return {"accuracy": float((pred == lab).float().mean()), "n": int(lab.numel()),
                "positives": float(lab.float().mean())}

    before = {"fit_samples": accuracy(fit_s), "val_samples": accuracy(val_s) if val_s else None}
    n_s = int(cfg.batch * cfg.sample_fraction)
    bar = tqdm(range(cfg.steps), desc="train evaluator", disable=not progress, dynamic_ncols=True)
    for _ in bar:
        i_s = torch.randint(0, len(fit_s["label"]), (n_s,), generator=gen)
        i_d = torch.randint(0, len(fit_d["label"]), (cfg.batch - n_s,), generator=gen)
        v = torch.cat([fit_s["v"][i_s], fit_d["v"][i_d]])
        jt = torch.cat([fit_s["joints"][i_s], fit_d["joints"][i_d]])
        f = torch.cat([fit_s["feature"][i_s], fit_d["feature"][i_d]])
        y = torch.cat([fit_s["label"][i_s], fit_d["label"][i_d]])
        # plain (unweighted) cross-entropy: the natural class prior of samples and dataset,
        # so that a 0.5 threshold maximizes accuracy; ranking does not depend on the prior
        loss = torch.nn.functional.binary_cross_entropy_with_logits(ev(v, jt, f), y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        bar.set_postfix(loss=f"{float(loss.detach()):.3f}")
    ev.eval()
    after = {"fit_samples": accuracy(fit_s), "val_samples": accuracy(val_s) if val_s else None,
             "fit_dataset": accuracy(fit_d)}
    metadata = dict(model.metadata)
    metadata["evaluator_training"] = {
        "command": command or "python -m armaware_ros.model.evaluator_training " + shlex.join(sys.argv[1:]),
        "objects": len(ids), "samples_per_object": cfg.samples_per_object,
        "sample_success_pct": round(100 * float(np.mean(np.concatenate(
            [samples[o]["success"] for o in ids]))), 2),
        "sample_and_check_s": round(sample_time, 1), "steps": cfg.steps,
        "before": before, "after": after,
    }
    out = save_grasp_model(model, cfg.output, metadata)
    meta_path = out.with_suffix(".json")
    side = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    side["evaluator_training"] = metadata["evaluator_training"]
    meta_path.write_text(json.dumps(side, indent=2) + "\n")
    return metadata["evaluator_training"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", required=True)
    p.add_argument("--data", dest="data_root", help="override the dataset folder")
    p.add_argument("--weights", help="override the input weights")
    p.add_argument("--output", help="override the output weights")
    p.add_argument("--steps", type=int)
    p.add_argument("--max-objects", type=int)
    p.add_argument("--run-dir")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    cfg = EvaluatorTrainConfig.load(args.config)
    for name in ("data_root", "weights", "output", "steps", "max_objects", "run_dir"):
        if getattr(args, name) is not None:
            setattr(cfg, name, getattr(args, name))
    argv_used = sys.argv[1:] if argv is None else argv
    command = "python -m armaware_ros.model.evaluator_training " + shlex.join(argv_used)
    print(json.dumps(train_evaluator(cfg, command, progress=not args.no_progress), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
