"""Training entry point for the grasp model (all four networks, one shared encoder).

    python -m armaware_ros.model.train --config config/training/grasp_model.yaml
    python -m armaware_ros.model.train --config ... --resume      # continue the last run

One loop trains the encoder, the noise predictor (epsilon-MSE on successful grasps), the
joint regressor (MSE on standardized target joints of successful grasps) and the
evaluator (binary cross-entropy on balanced successes / failures), with the weighted sum
of the three losses. Weights are exported as an exponential moving average (EMA), the usual
choice for diffusion models. Deterministic for a seed: the batch generator, the noise and
the initialization all come from it, and a checkpoint holds every RNG state, so a resumed
run continues exactly where it stopped. Checkpoints go to `run_dir` (default under .cache/,
not committed); the final weights and a metadata JSON go to `output`.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import math
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import torch
import yaml
from tqdm import tqdm

from armaware_ros.model.grasp_model import GraspModel, GraspModelConfig
from armaware_ros.model.training_data import GraspBatch, GraspTrainingData
from armaware_ros.model.weights import save_grasp_model


@dataclass
class TrainConfig:
    data_root: str = "data/grasps"
    views: int = 8
    cloud_points: int = 512
    camera_resolution: list[int] | None = None  # [width, height]; None: the camera's 640 x 480
    max_objects: int | None = None
    val_fraction: float = 0.05
    seed: int = 0
    steps: int = 6000
    clouds_per_batch: int = 16
    grasps_per_cloud: int = 32
    eval_grasps_per_cloud: int = 32
    lr: float = 1e-3
    min_lr: float = 5e-5
    warmup_steps: int = 200
    weight_decay: float = 1e-4
    grad_clip: float = 1.0
    ema_decay: float = 0.999
    joint_input_noise: float = 0.02
    loss_weights: dict = field(default_factory=lambda: {"diffusion": 1.0, "joints": 0.5, "evaluator": 0.5})
    checkpoint_every: int = 250
    eval_every: int = 500
    threads: int = 1  # 1 thread: with other jobs on the 2 cores, 2 threads run ~5x slower
    run_dir: str = ".cache/training/grasp_model"
    output: str = "models/grasp_model.pt"
    model: dict = field(default_factory=dict)

    @classmethod
    def load(cls, path: str | Path) -> TrainConfig:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"training config not found: {path}")
        raw = yaml.safe_load(path.read_text()) or {}
        unknown = set(raw) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"{path}: unknown training config keys {sorted(unknown)}")
        return cls(**raw)


def lr_at(step: int, cfg: TrainConfig) -> float:
    """Linear warm-up, then cosine decay to min_lr."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    progress = (step - cfg.warmup_steps) / max(1, cfg.steps - cfg.warmup_steps)
    return cfg.min_lr + 0.5 * (cfg.lr - cfg.min_lr) * (1.0 + math.cos(math.pi * min(1.0, progress)))


def compute_losses(
    model: GraspModel, batch: GraspBatch, scheduler, gen: torch.Generator, cfg: TrainConfig
) -> dict[str, torch.Tensor]:
    C, K, D = batch.pose.shape
    feature = model.encoder(batch.points, batch.grouping)  # (C, F)
    feat_k = feature.repeat_interleave(K, dim=0)
    x0 = batch.pose.reshape(C * K, D)
    noise = torch.randn(x0.shape, generator=gen)
    t = scheduler.sample_timesteps(C * K, gen)
    eps = model.denoiser(scheduler.add_noise(x0, noise, t), t, feat_k)
    diffusion = torch.nn.functional.mse_loss(eps, noise)

    jitter = cfg.joint_input_noise * torch.randn(x0.shape, generator=gen)
    pred = model.joint_regressor(x0 + jitter, feat_k)
    target = model.joint_regressor.stats.standardize(batch.joints.reshape(C * K, -1))
    joints = torch.nn.functional.mse_loss(pred, target)

    Ke = batch.eval_pose.shape[1]
    logits = model.evaluator(
        batch.eval_pose.reshape(C * Ke, D),
        batch.eval_joints.reshape(C * Ke, -1),
        feature.repeat_interleave(Ke, dim=0),
    )
    labels = batch.eval_label.reshape(-1)
    evaluator = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels)
    accuracy = ((logits > 0).float() == labels).float().mean()
    w = cfg.loss_weights
    total = w["diffusion"] * diffusion + w["joints"] * joints + w["evaluator"] * evaluator
    return {"total": total, "diffusion": diffusion, "joints": joints, "evaluator": evaluator,
            "evaluator_acc": accuracy}


@torch.no_grad()
def validate(model: GraspModel, data: GraspTrainingData, scheduler, cfg: TrainConfig, batches: int = 4) -> dict:
    """Mean losses on held-out training objects, from a fixed generator (same batches every time)."""
    model.eval()
    gen = torch.Generator().manual_seed(12345)
    sums: dict[str, float] = {}
    for _ in range(batches):
        batch = data.batch(cfg.clouds_per_batch, cfg.grasps_per_cloud, cfg.eval_grasps_per_cloud, gen)
        for k, v in compute_losses(model, batch, scheduler, gen, cfg).items():
            sums[k] = sums.get(k, 0.0) + float(v) / batches
    model.train()
    return sums


@torch.no_grad()
def ema_update(ema: GraspModel, model: GraspModel, decay: float) -> None:
    for e, p in zip(ema.state_dict().values(), model.state_dict().values(), strict=True):
        if e.is_floating_point():
            e.mul_(decay).add_(p, alpha=1.0 - decay)
        else:
            e.copy_(p)


def split_objects(object_ids: list[str], val_fraction: float) -> tuple[list[int], list[int]]:
    """Training objects -> (fit, validation) indices, by a hash of each object's id.

    Hashing keeps an object on the same side when the dataset grows (training may start on
    the first shard of a synthesis run and resume on a larger one). No validation objects
    when there are fewer than 10.
    """
    if len(object_ids) < 10 or val_fraction <= 0:
        return list(range(len(object_ids))), []
    bucket = [int(hashlib.sha1(oid.encode()).hexdigest()[:8], 16) / 16**8 for oid in object_ids]
    fit = [i for i, b in enumerate(bucket) if b >= val_fraction]
    val = [i for i, b in enumerate(bucket) if b < val_fraction]
    return (fit, val) if fit and val else (list(range(len(object_ids))), [])


def train(cfg: TrainConfig, resume: bool = False, command: str | None = None, progress: bool = True) -> dict:
    """Run (or resume) training; returns the metadata written beside the weights."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    model_cfg = GraspModelConfig.from_dict(cfg.model)
    from armaware_ros.data import dataset

    manifest = dataset.load_manifest(cfg.data_root)
    data = GraspTrainingData.load(
        cfg.data_root, "train", cfg.views, cfg.cloud_points, model_cfg.input_points,
        model_cfg.translation_scale, seed=cfg.seed, max_objects=cfg.max_objects,
        resolution=tuple(cfg.camera_resolution) if cfg.camera_resolution else None, progress=progress,
    )
    data.compute_grouping(GraspModel(model_cfg).encoder)
    fit_objs, val_objs = split_objects(data.object_ids, cfg.val_fraction)
    fit = data.subset(fit_objs)
    val = data.subset(val_objs) if val_objs else None

    model = GraspModel(model_cfg)
    model.fit_joint_statistics(fit.joints[fit.success])
    ema = copy.deepcopy(model)
    scheduler = model.make_scheduler()
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    gen = torch.Generator().manual_seed(cfg.seed)
    run_dir = Path(cfg.run_dir)
    ckpt_path = run_dir / "checkpoint.pt"
    step, history, elapsed = 0, [], 0.0
    running: dict[str, float] = {}  # exponential moving averages of the losses, for the progress bar
    if resume and ckpt_path.is_file():
        ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        model.load_state_dict(ckpt["model"])
        ema.load_state_dict(ckpt["ema"])
        opt.load_state_dict(ckpt["optimizer"])
        gen.set_state(ckpt["generator"])
        torch.set_rng_state(ckpt["torch_rng"])
        step, history, elapsed = ckpt["step"], ckpt["history"], ckpt.get("elapsed_s", 0.0)
        running = ckpt.get("running", {})
        print(f"resumed from {ckpt_path} at step {step}", file=sys.stderr)
    elif resume:
        print(f"no checkpoint at {ckpt_path}; starting from scratch", file=sys.stderr)

    def save_checkpoint() -> None:
        run_dir.mkdir(parents=True, exist_ok=True)
        tmp = ckpt_path.with_suffix(".tmp")
        torch.save({
            "step": step, "model": model.state_dict(), "ema": ema.state_dict(), "optimizer": opt.state_dict(),
            "generator": gen.get_state(), "torch_rng": torch.get_rng_state(), "history": history,
            "elapsed_s": elapsed, "running": running, "config": cfg.__dict__,
        }, tmp)
        tmp.replace(ckpt_path)

    model.train()
    bar = tqdm(total=cfg.steps, initial=step, desc="train grasp model", disable=not progress, dynamic_ncols=True)
    start = time.perf_counter() - elapsed
    while step < cfg.steps:
        for group in opt.param_groups:
            group["lr"] = lr_at(step, cfg)
        batch = fit.batch(cfg.clouds_per_batch, cfg.grasps_per_cloud, cfg.eval_grasps_per_cloud, gen)
        losses = compute_losses(model, batch, scheduler, gen, cfg)
        opt.zero_grad(set_to_none=True)
        losses["total"].backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
        opt.step()
        ema_update(ema, model, min(cfg.ema_decay, (1 + step) / (10 + step)))
        step += 1
        for k, v in losses.items():
            v = float(v.detach())
            running[k] = 0.95 * running.get(k, v) + 0.05 * v
        bar.update(1)
        bar.set_postfix(diff=f"{running['diffusion']:.3f}", joint=f"{running['joints']:.3f}",
                        eval_acc=f"{running['evaluator_acc']:.2f}")
        elapsed = time.perf_counter() - start
        if val is not None and (step % cfg.eval_every == 0 or step == cfg.steps):
            record = {"step": step, "elapsed_s": round(elapsed, 1), "train": dict(running),
                      "val": validate(ema, val, scheduler, cfg)}
            history.append(record)
            bar.write(json.dumps(record))
        if step % cfg.checkpoint_every == 0 or step == cfg.steps:
            save_checkpoint()
    bar.close()

    final_val = validate(ema, val, scheduler, cfg) if val is not None else None
    metadata = {
        "dataset_version": manifest.version,
        "dataset_root": cfg.data_root,
        "hand": manifest.hand,
        "training_command": command or "python -m armaware_ros.model.train " + shlex.join(sys.argv[1:]),
        "steps": step,
        "train_objects": len(fit.object_ids),
        "val_objects": len(val.object_ids) if val is not None else 0,
        "train_grasps": fit.num_grasps,
        "training_time_s": round(elapsed, 1),
        "metrics": {"train_running": running, "val": final_val},
        "history": history,
    }
    model_cfg.hand = metadata["hand"]
    ema.config = model_cfg
    out = save_grasp_model(ema, cfg.output, metadata)
    out.with_suffix(".json").write_text(json.dumps(
        {k: v for k, v in metadata.items() if k != "history"} | {"weights": out.name}, indent=2) + "\n")
    return metadata


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", required=True, help="YAML file under config/training/")
    parser.add_argument("--resume", action="store_true", help="continue from run_dir/checkpoint.pt")
    parser.add_argument("--steps", type=int, help="override the number of steps")
    parser.add_argument("--output", help="override the weights file")
    parser.add_argument("--run-dir", help="override the checkpoint folder")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    cfg = TrainConfig.load(args.config)
    if args.steps is not None:
        cfg.steps = args.steps
    if args.output:
        cfg.output = args.output
    if args.run_dir:
        cfg.run_dir = args.run_dir
    argv_used = sys.argv[1:] if argv is None else argv
    command = "python -m armaware_ros.model.train " + shlex.join(argv_used)
    meta = train(cfg, resume=args.resume, command=command, progress=not args.no_progress)
    print(json.dumps({"output": cfg.output, "steps": meta["steps"], "val": meta["metrics"]["val"]}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
